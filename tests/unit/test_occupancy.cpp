// The brick grid for empty-space skipping: ranges against a brute-force scan of each brick's window,
// and occupancy against tables whose transparent entries are known.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "render/occupancy.h"

using namespace volcast;
using render::BrickRanges;

namespace {

constexpr std::array<std::int64_t, 3> kDims = {19, 10, 27};  // partial bricks on every axis

template <typename T>
void expect_ranges_match_brute_force(const std::vector<T>& voxels, const BrickRanges& r) {
    ASSERT_EQ(r.grid, (std::array<std::uint32_t, 3>{3, 2, 4}));
    for (std::int64_t bz = 0; bz < r.grid[2]; ++bz)
        for (std::int64_t by = 0; by < r.grid[1]; ++by)
            for (std::int64_t bx = 0; bx < r.grid[0]; ++bx) {
                float lo = INFINITY, hi = -INFINITY;
                // The window: the brick and two voxels on each side, clipped to the volume.
                for (std::int64_t z = std::max<std::int64_t>(0, bz * 8 - 2);
                     z < std::min<std::int64_t>(kDims[2], bz * 8 + 10); ++z)
                    for (std::int64_t y = std::max<std::int64_t>(0, by * 8 - 2);
                         y < std::min<std::int64_t>(kDims[1], by * 8 + 10); ++y)
                        for (std::int64_t x = std::max<std::int64_t>(0, bx * 8 - 2);
                             x < std::min<std::int64_t>(kDims[0], bx * 8 + 10); ++x) {
                            const float v = float(voxels[std::size_t((z * kDims[1] + y) * kDims[0] + x)]);
                            lo = std::min(lo, v);
                            hi = std::max(hi, v);
                        }
                const std::size_t b = (std::size_t(bz) * r.grid[1] + by) * r.grid[0] + bx;
                EXPECT_EQ(r.min[b], lo) << bx << "," << by << "," << bz;
                EXPECT_EQ(r.max[b], hi) << bx << "," << by << "," << bz;
            }
}

TEST(Occupancy, FloatRangesCoverEachBrickAndItsApron) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(-3.0f, 5.0f);
    std::vector<float> voxels(std::size_t(kDims[0] * kDims[1] * kDims[2]));
    for (float& v : voxels) v = value(rng);
    expect_ranges_match_brute_force(voxels, render::brick_ranges(std::span<const float>(voxels), kDims));
}

// A table of 1000 entries, transparent (0, 0, 0, 0) except for entries [600, 700).
render::TransferTable table_visible_from_600_to_700() {
    render::TransferTable t;
    t.entries.assign(1000, glm::vec4(0, 0, 0, 0));
    for (int i = 600; i < 700; ++i) t.entries[std::size_t(i)] = glm::vec4(0.1f, 0.0f, 0.0f, 0.9f);
    // Opacity alone, with no emission, is visible too.
    t.entries[800] = glm::vec4(0.0f, 0.0f, 0.0f, 0.001f);
    return t;
}

BrickRanges one_brick(float lo, float hi) {
    BrickRanges r;
    r.grid = {1, 1, 1};
    r.min = {lo};
    r.max = {hi};
    return r;
}

TEST(Occupancy, ABrickIsEmptyOnlyWhenEveryEntryItCanReachIsTransparent) {
    const auto table = table_visible_from_600_to_700();
    auto occupied = [&](float lo, float hi, double scale = 1000.0, double offset = 0.5) {
        return render::brick_occupancy(one_brick(lo, hi), table, render::TexelLookup{0.0f, scale, offset})[0] == 1u;
    };
    // Texel t reads entry trunc(t * 1000 + 0.5).
    EXPECT_FALSE(occupied(0.0f, 0.5f));
    EXPECT_FALSE(occupied(0.71f, 0.79f));
    EXPECT_TRUE(occupied(0.0f, 0.6f));  // reaches entry 600
    EXPECT_TRUE(occupied(0.65f, 0.65f));
    EXPECT_TRUE(occupied(0.5966f, 0.5966f));  // entry 597: within the rounding margin of 600
    EXPECT_TRUE(occupied(0.79f, 0.81f));      // entry 800
    EXPECT_TRUE(occupied(0.0f, 1.0f));
    EXPECT_FALSE(occupied(2.0f, 3.0f));  // clamps to the last entry, transparent
    EXPECT_TRUE(occupied(-5.0f, 0.7f));  // clamps to entry 0 and runs into 600
    // A decreasing map (negative slope): texel 0.35 reads entry 650.
    EXPECT_TRUE(occupied(0.35f, 0.35f, -1000.0, 1000.5));
    EXPECT_FALSE(occupied(0.5f, 0.55f, -1000.0, 1000.5));
}

TEST(Occupancy, TheRoundingMarginGrowsWhenTheMapsTermsCancel) {
    const auto table = table_visible_from_600_to_700();
    // Texels near 1e6 mapped back to entries near 0..1000: float rounding of the terms (~1e9) is
    // worth many entries, so a brick reaching entry 590 in exact arithmetic must count as occupied.
    const double scale = 1000.0, offset = -1e9 + 0.5;
    const float texel = 1e6f + 0.59f;  // as float: the nearest representable, 1000000.5625
    EXPECT_TRUE(render::brick_occupancy(one_brick(texel, texel), table, render::TexelLookup{0.0f, scale, offset})[0] ==
                1u);
}

// Every brick's radius against a brute-force search for its nearest occupied brick (Chebyshev distance),
// on a random grid with partial rows, on a grid with one occupied brick, and on an empty one.
TEST(Occupancy, EmptyRadiiAreTheChebyshevDistanceToTheNearestOccupiedBrick) {
    const std::array<std::uint32_t, 3> grid = {7, 5, 9};
    const std::size_t count = std::size_t(grid[0]) * grid[1] * grid[2];
    auto brute_force = [&](const std::vector<std::uint32_t>& occupancy) {
        std::vector<std::uint32_t> radius(count, std::max({grid[0], grid[1], grid[2]}));
        for (std::size_t a = 0; a < count; ++a)
            for (std::size_t b = 0; b < count; ++b) {
                if (occupancy[b] == 0) continue;
                const std::int64_t dx = std::int64_t(a % grid[0]) - std::int64_t(b % grid[0]);
                const std::int64_t dy = std::int64_t(a / grid[0] % grid[1]) - std::int64_t(b / grid[0] % grid[1]);
                const std::int64_t dz = std::int64_t(a / (grid[0] * grid[1])) - std::int64_t(b / (grid[0] * grid[1]));
                radius[a] = std::min(radius[a], std::uint32_t(std::max({std::abs(dx), std::abs(dy), std::abs(dz)})));
            }
        return radius;
    };
    std::mt19937 rng(7);
    std::vector<std::uint32_t> sparse(count, 0);
    for (auto& o : sparse) o = rng() % 23 == 0 ? 1u : 0u;
    EXPECT_EQ(render::empty_radii(sparse, grid), brute_force(sparse));
    std::vector<std::uint32_t> lone(count, 0);
    lone[(4 * grid[1] + 1) * grid[0] + 6] = 1;
    const auto radii = render::empty_radii(lone, grid);
    EXPECT_EQ(radii, brute_force(lone));
    EXPECT_EQ(radii[0], 6u);  // x: 6 away, y: 1, z: 4
    EXPECT_EQ(render::empty_radii(std::vector<std::uint32_t>(count, 0), grid),
              std::vector<std::uint32_t>(count, 9u));  // nothing occupied: the grid's largest side
}

TEST(Occupancy, OccupiedFraction) {
    EXPECT_EQ(render::occupied_fraction(std::vector<std::uint32_t>{1, 0, 0, 1}), 0.5);
    EXPECT_EQ(render::occupied_fraction({}), 1.0);
}

}  // namespace
