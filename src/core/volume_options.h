#pragma once
// What a scene says about its volume beyond naming it: the layout a headerless file needs, the grid of a
// generated volume. The scene reads these as they are written; the volume room's format (or generator)
// judges which apply, so neither room needs to know the other's list of formats.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "core/voxel_type.h"

namespace volcast {

// A box of voxels by index, begin inclusive, end exclusive, on each axis.
struct VoxelRegion {
    std::array<std::int64_t, 3> begin{};
    std::array<std::int64_t, 3> end{};
};

struct VolumeOptions {
    std::optional<std::array<std::int64_t, 3>> dims;
    std::optional<VoxelType> type;
    std::optional<Endian> endian;
    std::optional<std::uint64_t> offset;  // bytes to skip before the voxels
    std::optional<glm::dvec3> spacing;
    std::optional<std::int64_t> index;  // which 3-D volume of a 4-D file (NIfTI dim[4]), from 0
    // What NaN voxels become (data units); none: they are an error. NaN itself ("nan": "transparent",
    // keeps_nan): they stay NaN through loading, and the cells they touch hold no field (mark_nan_cells).
    std::optional<double> nan;
    std::optional<std::string> grid;  // which grid of an OpenVDB file, by name
    // What every source takes, applied to what it gives: the voxels kept, then averaged in blocks of
    // downsample^3 (a volume too large for the device made smaller before it goes there).
    std::optional<VoxelRegion> region;
    std::optional<std::int64_t> downsample;

    // The scene keys of the options given, in the scene format's order.
    std::vector<std::string_view> given() const {
        std::vector<std::string_view> keys;
        if (dims) keys.emplace_back("dims");
        if (type) keys.emplace_back("type");
        if (endian) keys.emplace_back("endian");
        if (offset) keys.emplace_back("offset");
        if (spacing) keys.emplace_back("spacing");
        if (index) keys.emplace_back("index");
        if (nan) keys.emplace_back("nan");
        if (grid) keys.emplace_back("grid");
        if (region) keys.emplace_back("region");
        if (downsample) keys.emplace_back("downsample");
        return keys;
    }
};

// "nan": "transparent": the NaN voxels are kept (VolumeOptions::nan).
inline bool keeps_nan(const std::optional<double>& nan) { return nan && *nan != *nan; }

}  // namespace volcast
