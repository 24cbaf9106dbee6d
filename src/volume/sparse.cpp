// Sparse volumes: the brick table's planning, lookups, and the value runs that statistics and range
// checks walk instead of every voxel of the bounding box.
#include <algorithm>
#include <cassert>
#include <limits>

#include "core/error.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

constexpr std::int64_t kEdge = SparseBricks::kEdge;
constexpr std::int64_t kBrickVoxels = kEdge * kEdge * kEdge;

}  // namespace

float SparseBricks::at(std::int64_t gx, std::int64_t gy, std::int64_t gz) const {
    assert(gx >= 0 && gy >= 0 && gz >= 0 && gx < grid[0] * kEdge && gy < grid[1] * kEdge && gz < grid[2] * kEdge);
    const std::size_t cell = cell_index(gx / kEdge, gy / kEdge, gz / kEdge);
    if (brick[cell] == 0) return constant[cell];
    const std::size_t first = std::size_t(brick[cell] - 1) * std::size_t(kBrickVoxels);
    return values[first + std::size_t(gx % kEdge + kEdge * (gy % kEdge + kEdge * (gz % kEdge)))];
}

std::size_t sparse_cell_count(std::array<std::int64_t, 3> dims, std::array<std::int64_t, 3> shift,
                              const std::string& what) {
    std::uint64_t cells = 1;
    for (std::size_t a = 0; a < 3; ++a) {
        if (dims[a] < 1 || dims[a] > (std::int64_t{1} << 40) || shift[a] < 0 || shift[a] >= kEdge)
            throw VolumeError(what, std::nullopt, "a sparse grid of dims " + dims_string(dims) + " is not valid");
        cells *= std::uint64_t((dims[a] + shift[a] + kEdge - 1) / kEdge);
        if (cells > max_volume_bytes / 8)
            throw VolumeError(what, std::nullopt,
                              "its bounding box " + dims_string(dims) + " needs a brick table of more than " +
                                  std::to_string(max_volume_bytes / 8) + " cells (16 GiB)");
    }
    return std::size_t(cells);
}

SparseBricks plan_sparse(std::array<std::int64_t, 3> dims, std::array<std::int64_t, 3> shift,
                         const std::vector<std::uint8_t>& leaf, std::vector<float> constant, const std::string& what) {
    const std::size_t cells = sparse_cell_count(dims, shift, what);
    if (leaf.size() != cells || constant.size() != cells)
        throw std::logic_error(what + ": brick table of the wrong length");
    SparseBricks out;
    out.shift = shift;
    for (std::size_t a = 0; a < 3; ++a) out.grid[a] = (dims[a] + shift[a] + kEdge - 1) / kEdge;
    out.constant = std::move(constant);
    out.brick.assign(cells, 0);
    const auto [gx, gy, gz] = out.grid;
    // A footprint starting in cell c reads cells c + {0, 1}^3 (those within the grid): c needs a brick
    // unless they are all constant cells of c's value.
    std::uint32_t next = 0;
    for (std::int64_t z = 0; z < gz; ++z)
        for (std::int64_t y = 0; y < gy; ++y)
            for (std::int64_t x = 0; x < gx; ++x) {
                const std::size_t c = out.cell_index(x, y, z);
                bool needs = leaf[c] != 0;
                for (int n = 1; n < 8 && !needs; ++n) {
                    const std::int64_t nx = x + (n & 1), ny = y + ((n >> 1) & 1), nz = z + ((n >> 2) & 1);
                    if (nx >= gx || ny >= gy || nz >= gz) continue;
                    const std::size_t d = out.cell_index(nx, ny, nz);
                    // Compared as bits: a NaN tile differs from everything, even itself, and is kept.
                    needs = leaf[d] != 0 || !(out.constant[d] == out.constant[c]);
                }
                if (!needs) continue;
                if (next == std::numeric_limits<std::uint32_t>::max())
                    throw VolumeError(what, std::nullopt, "more bricks than a 32-bit table indexes");
                out.brick[c] = ++next;
                out.leaves += leaf[c] != 0;
            }
    const std::uint64_t bytes = std::uint64_t(next) * kBrickVoxels * sizeof(float);
    if (bytes > max_volume_bytes)
        throw VolumeError(what, std::nullopt,
                          std::to_string(next) + " bricks of 8^3 float32 voxels need " + std::to_string(bytes) +
                              " bytes, more than the limit of " + std::to_string(max_volume_bytes) + " bytes (16 GiB)");
    out.values.resize(std::size_t(next) * std::size_t(kBrickVoxels));
    return out;
}

void for_each_value(const Volume& volume, const std::function<void(double, std::uint64_t)>& f) {
    if (!volume.sparse) {
        for (std::size_t i = 0; i < volume.voxel_count(); ++i) f(volume.scale * volume.stored(i) + volume.offset, 1);
        return;
    }
    const SparseBricks& s = *volume.sparse;
    for (std::int64_t cz = 0; cz < s.grid[2]; ++cz)
        for (std::int64_t cy = 0; cy < s.grid[1]; ++cy)
            for (std::int64_t cx = 0; cx < s.grid[0]; ++cx) {
                // The grid positions of this cell that are voxels of the volume, per axis.
                std::array<std::int64_t, 3> lo{}, hi{};
                const std::array<std::int64_t, 3> cell{cx, cy, cz};
                for (std::size_t a = 0; a < 3; ++a) {
                    lo[a] = std::max(cell[a] * kEdge, s.shift[a]);
                    hi[a] = std::min((cell[a] + 1) * kEdge, volume.dims[a] + s.shift[a]);
                }
                const std::size_t c = s.cell_index(cx, cy, cz);
                if (s.brick[c] == 0) {
                    f(double(s.constant[c]), std::uint64_t((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])));
                    continue;
                }
                for (std::int64_t z = lo[2]; z < hi[2]; ++z)
                    for (std::int64_t y = lo[1]; y < hi[1]; ++y)
                        for (std::int64_t x = lo[0]; x < hi[0]; ++x) f(double(s.at(x, y, z)), 1);
            }
}

}  // namespace volcast::volume
