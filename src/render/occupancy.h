#pragma once
// Empty-space skipping. The volume is cut into bricks of 8^3 voxels; each brick knows the range of
// texel values a trilinear sample inside it can take (the min and max over the brick and an apron of
// two voxels: one the filter reaches into, one for the rounding of sample positions). A brick whose
// whole range maps to step-table entries that are exactly transparent, (0, 0, 0, 0), changes no ray
// that crosses it: the march may step over it and the image keeps every bit.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

#include "render/classification.h"
#include "shared/layout.h"
#include "volume/volume.h"

namespace volcast::render {

inline constexpr std::uint32_t kBrickSize = VC_BRICK_SIZE;  // the kernels' bricks (glsl/shared/layout.h)
static_assert((1u << VC_BRICK_SHIFT) == VC_BRICK_SIZE);

struct BrickRanges {
    std::array<std::uint32_t, 3> grid{};  // bricks per axis: ceil(dims / kBrickSize)
    std::vector<float> min, max;          // per brick, x fastest, in texel units (as the kernel filters)
};

// From the texels as uploaded (R32_SFLOAT).
BrickRanges brick_ranges(std::span<const float> texels, const std::array<std::int64_t, 3>& dims);
// The same from a volume's stored numbers, the texels being float((stored - subtract) * multiply)
// (multiply > 0): no float copy of the volume is needed.
BrickRanges brick_ranges(const volume::Volume& volume, double subtract, double multiply);

// Per brick, 1 where a sample may classify as anything but exactly transparent (an entry (0, 0, 0, 0):
// no emission, no opacity), else 0. A texel t reads the entry `lookup` gives it; the range a brick can
// reach is widened by two entries for the float rounding of that map. A table of several step lengths
// (TransferTable::levels) is judged by its longest step's entries.
std::vector<std::uint32_t> brick_occupancy(const BrickRanges& bricks, const TransferTable& table,
                                           const TexelLookup& lookup);

// The same for a pre-integrated table (render/preintegration.h), whose steps read the values at their two
// ends: a step centred in a brick reads points in it or in a neighbour (up to `step_voxels` / 2 voxels from
// its centre, with step_voxels <= 16), so a brick is empty only if the square of (front, back) pairs that
// its and its 26 neighbours' ranges reach, with the bilinear blend's next entry, is exactly transparent.
// All bricks occupied for longer steps.
std::vector<std::uint32_t> preintegrated_occupancy(const BrickRanges& bricks, const TransferTable& table,
                                                   const TexelLookup& lookup, double step_voxels);

// The ranges as the cell walks read them, (min, max) per brick, widened by 2^-16 of the larger end (and
// the smallest normal float): a texel fetch that rounds unlike the host's division, and a cell's cubic
// evaluated a few ulps of its largest corner past its range, stay inside.
std::vector<glm::vec2> widened_brick_ranges(const BrickRanges& bricks);

// Iso's walk resets at a NaN cell (it holds no field, so the side of every surface is new after it): a
// brick that holds one must be walked cell by cell. Its range becomes (-inf, inf), which no walk skips.
// Brick b holds cells 8b .. 8b + 7 per axis, the first also cell -1 and the last those up to dims - 1.
void open_bricks_with_nan_cells(std::vector<glm::vec2>& ranges, const std::array<std::uint32_t, 3>& grid,
                                const volume::NanCells& cells);

// What the DVR kernel's skipping reads per brick (glsl/kernels/dvr.comp): 0 where `occupancy` holds a
// brick occupied, else its Chebyshev distance r >= 1 to the nearest occupied brick (the grid's largest
// side where none is), so that the (2r - 1)^3 bricks around it are all empty and a ray passes them in
// one turn of the walk instead of one turn per brick.
std::vector<std::uint32_t> empty_radii(std::span<const std::uint32_t> occupancy,
                                       const std::array<std::uint32_t, 3>& grid);

// Fraction of bricks that are occupied (1 for an empty grid).
double occupied_fraction(std::span<const std::uint32_t> occupancy);

}  // namespace volcast::render
