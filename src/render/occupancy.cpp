#include "render/occupancy.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace volcast::render {
namespace {

// Voxels [b * 8 - kApron, (b + 1) * 8 + kApron) bound what a sample inside brick b reads: the
// trilinear filter reaches one voxel past the brick on each side, and one more absorbs positions
// rounded across the brick's face.
constexpr std::int64_t kApron = 2;

std::uint32_t bricks_along(std::int64_t n) { return std::uint32_t((n + kBrickSize - 1) / kBrickSize); }

// Calls visit(index) for brick (x, y, z) and each of its up to 26 neighbours in a grid of gx x gy x gz
// bricks, x fastest.
template <typename Visit>
void for_each_neighbourhood_brick(std::int64_t x, std::int64_t y, std::int64_t z, std::int64_t gx, std::int64_t gy,
                                  std::int64_t gz, Visit visit) {
    for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
            for (std::int64_t dx = -1; dx <= 1; ++dx) {
                const std::int64_t nx = x + dx, ny = y + dy, nz = z + dz;
                if (nx < 0 || ny < 0 || nz < 0 || nx >= gx || ny >= gy || nz >= gz) continue;
                visit(std::size_t((nz * gy + ny) * gx + nx));
            }
}

std::pair<std::int64_t, std::int64_t> window(std::uint32_t brick, std::int64_t n) {
    const std::int64_t lo = std::max<std::int64_t>(0, std::int64_t(brick) * kBrickSize - kApron);
    const std::int64_t hi = std::min<std::int64_t>(n, (std::int64_t(brick) + 1) * kBrickSize + kApron);
    return {lo, hi};
}

// Min and max over each brick's window along the middle axis of a (outer, n, inner) array of ranges,
// into an (outer, bricks_along(n), inner) one.
void reduce_middle_axis(const std::vector<float>& lo, const std::vector<float>& hi, std::int64_t inner, std::int64_t n,
                        std::int64_t outer, std::vector<float>& lo_out, std::vector<float>& hi_out) {
    const std::int64_t bricks = bricks_along(n);
    lo_out.assign(std::size_t(outer * bricks * inner), 0.0f);
    hi_out.assign(lo_out.size(), 0.0f);
    for (std::int64_t o = 0; o < outer; ++o)
        for (std::int64_t b = 0; b < bricks; ++b) {
            const auto [first, last] = window(std::uint32_t(b), n);
            for (std::int64_t i = 0; i < inner; ++i) {
                float mn = std::numeric_limits<float>::infinity(), mx = -mn;
                for (std::int64_t m = first; m < last; ++m) {
                    const std::size_t at = std::size_t((o * n + m) * inner + i);
                    mn = std::min(mn, lo[at]);
                    mx = std::max(mx, hi[at]);
                }
                const std::size_t to = std::size_t((o * bricks + b) * inner + i);
                lo_out[to] = mn;
                hi_out[to] = mx;
            }
        }
}

// Min and max over each brick's window, one axis at a time (x, then y, then z), so each voxel is read
// about 1.5 times instead of (12/8)^3.
// `to_texel` maps a stored number to its texel; it must not decrease, so that it takes a window's min and
// max to the min and max of the window's texels.
template <typename Stored, typename ToTexel>
BrickRanges ranges(std::span<const Stored> texels, const std::array<std::int64_t, 3>& dims, ToTexel to_texel) {
    const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
    BrickRanges out;
    out.grid = {bricks_along(nx), bricks_along(ny), bricks_along(nz)};
    const std::int64_t gx = out.grid[0], gy = out.grid[1];

    // Along x, straight from the texels: (nz, ny, gx).
    std::vector<float> lo_x(std::size_t(gx * ny * nz)), hi_x(lo_x.size());
    for (std::int64_t row = 0; row < ny * nz; ++row) {
        const Stored* voxels = texels.data() + row * nx;
        for (std::int64_t bx = 0; bx < gx; ++bx) {
            const auto [a, b] = window(std::uint32_t(bx), nx);
            const auto [mn, mx] = std::minmax_element(voxels + a, voxels + b);
            lo_x[std::size_t(row * gx + bx)] = to_texel(*mn);
            hi_x[std::size_t(row * gx + bx)] = to_texel(*mx);
        }
    }
    std::vector<float> lo_y, hi_y;
    reduce_middle_axis(lo_x, hi_x, gx, ny, nz, lo_y, hi_y);            // (nz, gy, gx)
    reduce_middle_axis(lo_y, hi_y, gx * gy, nz, 1, out.min, out.max);  // (gz, gy, gx)
    return out;
}

}  // namespace

BrickRanges brick_ranges(std::span<const float> texels, const std::array<std::int64_t, 3>& dims) {
    return ranges(texels, dims, [](float t) { return t; });
}

namespace {

// A sparse volume's ranges, from its cells' (a brick's min and max, or the constant), each kernel brick
// taking every cell its window overlaps: as wide or wider than its voxels' own, which skips no less
// safely, and never walks the voxels of the bounding box.
BrickRanges sparse_ranges(const volume::Volume& volume, double subtract, double multiply) {
    const volume::SparseBricks& s = *volume.sparse;
    constexpr std::int64_t kEdge = volume::SparseBricks::kEdge;
    std::vector<float> cell_lo(s.brick.size()), cell_hi(s.brick.size());
    for (std::size_t c = 0; c < s.brick.size(); ++c) {
        float lo = s.constant[c], hi = s.constant[c];
        if (s.brick[c]) {
            const auto first = s.values.begin() + std::ptrdiff_t(s.brick[c] - 1) * kEdge * kEdge * kEdge;
            const auto [mn, mx] = std::minmax_element(first, first + kEdge * kEdge * kEdge);
            lo = *mn;
            hi = *mx;
        }
        cell_lo[c] = float((double(lo) - subtract) * multiply);
        cell_hi[c] = float((double(hi) - subtract) * multiply);
    }
    BrickRanges out;
    out.grid = {bricks_along(volume.dims[0]), bricks_along(volume.dims[1]), bricks_along(volume.dims[2])};
    const std::size_t n = std::size_t(out.grid[0]) * out.grid[1] * out.grid[2];
    out.min.assign(n, std::numeric_limits<float>::infinity());
    out.max.assign(n, -std::numeric_limits<float>::infinity());
    // The cells brick b's window [b * 8 - kApron, (b + 1) * 8 + kApron) of voxels reaches, per axis.
    const auto cells = [&](std::uint32_t b, std::size_t a) {
        const auto [lo, hi] = window(b, volume.dims[a]);
        return std::pair{(lo + s.shift[a]) / kEdge, (hi - 1 + s.shift[a]) / kEdge};
    };
    std::size_t at = 0;
    for (std::uint32_t bz = 0; bz < out.grid[2]; ++bz) {
        const auto [z0, z1] = cells(bz, 2);
        for (std::uint32_t by = 0; by < out.grid[1]; ++by) {
            const auto [y0, y1] = cells(by, 1);
            for (std::uint32_t bx = 0; bx < out.grid[0]; ++bx, ++at) {
                const auto [x0, x1] = cells(bx, 0);
                for (std::int64_t z = z0; z <= z1; ++z)
                    for (std::int64_t y = y0; y <= y1; ++y)
                        for (std::int64_t x = x0; x <= x1; ++x) {
                            const std::size_t c = s.cell_index(x, y, z);
                            out.min[at] = std::min(out.min[at], cell_lo[c]);
                            out.max[at] = std::max(out.max[at], cell_hi[c]);
                        }
            }
        }
    }
    return out;
}

}  // namespace

BrickRanges brick_ranges(const volume::Volume& volume, double subtract, double multiply) {
    if (volume.sparse) return sparse_ranges(volume, subtract, multiply);
    BrickRanges out;
    volume::with_stored_type(volume.type, [&](auto tag) {
        using Stored = decltype(tag);
        const auto* stored = reinterpret_cast<const Stored*>(volume.voxels.data());
        out = ranges(std::span<const Stored>(stored, volume.voxel_count()), volume.dims,
                     [&](Stored v) { return float((double(v) - subtract) * multiply); });
    });
    return out;
}

std::vector<std::uint32_t> brick_occupancy(const BrickRanges& bricks, const TransferTable& table,
                                           const TexelLookup& lookup) {
    // With several step lengths (adaptive steps), the longest step's entries: a medium transparent over
    // it is transparent over every shorter one.
    const std::size_t n = table.entries.size() / table.levels;
    const glm::vec4* longest = table.entries.data() + (table.levels - 1) * n;
    // visible_before[i]: entries before i that are not exactly transparent.
    std::vector<std::uint32_t> visible_before(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::vec4& e = longest[i];
        // -0.0 in a: a step whose transmittance is below float's range (glsl/lib/classify.glsl), opaque.
        const bool transparent = e.r == 0.0f && e.g == 0.0f && e.b == 0.0f && e.a == 0.0f && !std::signbit(e.a);
        visible_before[i + 1] = visible_before[i] + (transparent ? 0u : 1u);
    }
    const double origin = double(lookup.origin);
    auto entry_of = [&](double texel) {
        const double x = std::clamp((texel - origin) * lookup.scale + lookup.offset, 0.0, double(n) - 0.5);
        return std::int64_t(x);
    };
    std::vector<std::uint32_t> occupancy(bricks.min.size());
    for (std::size_t b = 0; b < occupancy.size(); ++b) {
        std::int64_t lo = 0, hi = 0;
        if (table.single_step) {
            // The switch is a comparison with an exact float: only the filtered texel's own few ulps count.
            const double min = bricks.min[b], max = bricks.max[b];
            const double margin = std::max(std::abs(min), std::abs(max)) * 0x1p-20 + 0x1p-126;
            const std::int64_t first = entry_of(min - margin), last = entry_of(max + margin);
            lo = std::min(first, last);
            hi = std::max(first, last);
        } else {
            const std::int64_t a = entry_of(bricks.min[b]), c = entry_of(bricks.max[b]);
            // The kernel evaluates the map in float, with the scale and offset rounded to float, on a
            // filtered texel a few ulps from the exact blend: a few ulps of the terms it adds (large when
            // they cancel), plus two entries.
            const double largest = std::max(std::abs(double(bricks.min[b])), std::abs(double(bricks.max[b])));
            const double terms = (largest + std::abs(origin)) * std::abs(lookup.scale) + std::abs(lookup.offset);
            const std::int64_t pad = 2 + std::int64_t(std::min(std::ceil(terms * 0x1p-20), double(n)));
            // The map may decrease (a negative NIfTI slope): take both ends.
            lo = std::max<std::int64_t>(0, std::min(a, c) - pad);
            hi = std::min<std::int64_t>(std::int64_t(n) - 1, std::max(a, c) + pad);
        }
        occupancy[b] = visible_before[std::size_t(hi) + 1] - visible_before[std::size_t(lo)] > 0 ? 1u : 0u;
    }
    return occupancy;
}

std::vector<std::uint32_t> preintegrated_occupancy(const BrickRanges& bricks, const TransferTable& table,
                                                   const TexelLookup& lookup, double step_voxels) {
    const std::size_t n = table.preintegrated_resolution;
    std::vector<std::uint32_t> occupancy(bricks.min.size(), 1u);
    if (n == 0 || !(step_voxels <= 16.0)) return occupancy;
    // visible[(j + 1) * (n + 1) + i + 1]: entries (i' <= i, j' <= j) that are not exactly transparent.
    std::vector<std::uint32_t> visible((n + 1) * (n + 1), 0u);
    for (std::size_t j = 0; j < n; ++j)
        for (std::size_t i = 0; i < n; ++i) {
            const glm::vec4& e = table.entries[j * n + i];
            const bool transparent = e.r == 0.0f && e.g == 0.0f && e.b == 0.0f && e.a == 0.0f;
            visible[(j + 1) * (n + 1) + i + 1] = visible[j * (n + 1) + i + 1] + visible[(j + 1) * (n + 1) + i] -
                                                 visible[j * (n + 1) + i] + (transparent ? 0u : 1u);
        }
    auto visible_in = [&](std::int64_t lo, std::int64_t hi) {  // the square [lo, hi]^2
        const std::size_t a = std::size_t(lo), b = std::size_t(hi) + 1;
        return visible[b * (n + 1) + b] - visible[a * (n + 1) + b] - visible[b * (n + 1) + a] +
               visible[a * (n + 1) + a];
    };
    // Per brick, the entries a blend can read: the kernel's fractional index (the lookup's offset less
    // the 1-D tables' 0.5), padded for float rounding as brick_occupancy does, and the next entry.
    const double origin = double(lookup.origin);
    const double last = double(n - 1);
    auto index_of = [&](double texel) {
        return std::clamp((texel - origin) * lookup.scale + lookup.offset - 0.5, 0.0, last);
    };
    const std::size_t count = bricks.min.size();
    std::vector<std::int64_t> lo(count), hi(count);
    for (std::size_t b = 0; b < count; ++b) {
        const double a = index_of(bricks.min[b]), c = index_of(bricks.max[b]);
        const double largest = std::max(std::abs(double(bricks.min[b])), std::abs(double(bricks.max[b])));
        const double terms = (largest + std::abs(origin)) * std::abs(lookup.scale) + std::abs(lookup.offset);
        const double pad = 2.0 + std::min(std::ceil(terms * 0x1p-20), last);
        lo[b] = std::int64_t(std::max(0.0, std::floor(std::min(a, c) - pad)));
        hi[b] = std::int64_t(std::min(last, std::floor(std::max(a, c) + pad) + 1.0));
    }
    const auto [gx, gy, gz] = bricks.grid;
    for (std::int64_t z = 0; z < gz; ++z)
        for (std::int64_t y = 0; y < gy; ++y)
            for (std::int64_t x = 0; x < gx; ++x) {
                std::int64_t l = std::int64_t(n), h = -1;
                for_each_neighbourhood_brick(x, y, z, gx, gy, gz, [&](std::size_t b) {
                    l = std::min(l, lo[b]);
                    h = std::max(h, hi[b]);
                });
                occupancy[std::size_t((z * gy + y) * gx + x)] = visible_in(l, h) > 0 ? 1u : 0u;
            }
    return occupancy;
}

std::vector<glm::vec2> widened_brick_ranges(const BrickRanges& bricks) {
    std::vector<glm::vec2> ranges(bricks.min.size());
    for (std::size_t b = 0; b < ranges.size(); ++b) {
        const float lo = bricks.min[b], hi = bricks.max[b];
        const float margin = std::max(std::abs(lo), std::abs(hi)) * 0x1p-16f + 0x1p-126f;
        ranges[b] = {lo - margin, hi + margin};
    }
    return ranges;
}

void open_bricks_with_nan_cells(std::vector<glm::vec2>& ranges, const std::array<std::uint32_t, 3>& grid,
                                const volume::NanCells& cells) {
    const float inf = std::numeric_limits<float>::infinity();
    const auto brick_of = [&](std::int64_t c, int a) {
        return std::size_t(std::clamp<std::int64_t>(c >> VC_BRICK_SHIFT, 0, std::int64_t(grid[std::size_t(a)]) - 1));
    };
    for (std::int64_t z = -1; z < cells.grid[2] - 1; ++z)
        for (std::int64_t y = -1; y < cells.grid[1] - 1; ++y)
            for (std::int64_t x = -1; x < cells.grid[0] - 1; ++x)
                if (cells.at(x, y, z))
                    ranges[brick_of(x, 0) + grid[0] * (brick_of(y, 1) + grid[1] * brick_of(z, 2))] = {-inf, inf};
}

std::vector<std::uint32_t> empty_radii(std::span<const std::uint32_t> occupancy,
                                       const std::array<std::uint32_t, 3>& grid) {
    const std::int64_t gx = grid[0], gy = grid[1], gz = grid[2];
    const std::uint32_t none = std::max({grid[0], grid[1], grid[2]});
    std::vector<std::uint32_t> radius(occupancy.size(), none);
    // Breadth first from the occupied bricks over the 26 neighbours: ring k of the search is the bricks
    // at Chebyshev distance k.
    std::vector<std::size_t> ring, next;
    for (std::size_t b = 0; b < occupancy.size(); ++b)
        if (occupancy[b] != 0) {
            radius[b] = 0;
            ring.push_back(b);
        }
    for (std::uint32_t k = 1; !ring.empty() && k < none; ++k, ring.swap(next)) {
        next.clear();
        for (const std::size_t b : ring) {
            const std::int64_t x = std::int64_t(b) % gx, y = std::int64_t(b) / gx % gy, z = std::int64_t(b) / (gx * gy);
            for_each_neighbourhood_brick(x, y, z, gx, gy, gz, [&](std::size_t n) {
                if (radius[n] > k) {
                    radius[n] = k;
                    next.push_back(n);
                }
            });
        }
    }
    return radius;
}

double occupied_fraction(std::span<const std::uint32_t> occupancy) {
    if (occupancy.empty()) return 1.0;
    std::size_t occupied = 0;
    for (std::uint32_t o : occupancy) occupied += o != 0;
    return double(occupied) / double(occupancy.size());
}

}  // namespace volcast::render
