// "region" and "downsample": what every source takes, so that a volume too large for the device (or of
// which only a part matters) is made smaller on the host, before anything goes to the device.
#include <algorithm>
#include <cstring>
#include <string>

#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

std::string region_string(const VoxelRegion& region) {
    auto corner = [](const std::array<std::int64_t, 3>& c) {
        return "[" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) + "]";
    };
    return "[" + corner(region.begin) + ", " + corner(region.end) + "]";
}

// The type of an average of `type` numbers: float32 holds every mean of 8- and 16-bit integers and of
// float32 values to its own rounding; wider sources keep float64.
VoxelType mean_type(VoxelType type) {
    const bool wide = type == VoxelType::uint32 || type == VoxelType::int32 || type == VoxelType::float64;
    return wide ? VoxelType::float64 : VoxelType::float32;
}

std::array<std::int64_t, 3> downsampled_dims(std::array<std::int64_t, 3> dims, std::int64_t factor) {
    for (std::int64_t& d : dims) d = (d + factor - 1) / factor;
    return dims;
}

Volume crop(Volume volume, const VoxelRegion& region) {
    const std::size_t width = voxel_size(volume.type);
    std::array<std::int64_t, 3> dims{};
    for (std::size_t a = 0; a < 3; ++a) dims[a] = region.end[a] - region.begin[a];
    if (dims == volume.dims) return volume;
    std::vector<std::byte> voxels(std::size_t(dims[0] * dims[1] * dims[2]) * width);
    const std::size_t row = std::size_t(dims[0]) * width;
    std::byte* to = voxels.data();
    for (std::int64_t k = 0; k < dims[2]; ++k)
        for (std::int64_t j = 0; j < dims[1]; ++j, to += row) {
            const std::int64_t from =
                region.begin[0] + volume.dims[0] * ((region.begin[1] + j) + volume.dims[1] * (region.begin[2] + k));
            std::memcpy(to, volume.voxels.data() + std::size_t(from) * width, row);
        }
    volume.voxels = std::move(voxels);
    volume.dims = dims;
    return volume;
}

template <class Stored, class Mean>
std::vector<std::byte> block_means(const Volume& volume, std::array<std::int64_t, 3> dims, std::int64_t f) {
    std::vector<std::byte> out(std::size_t(dims[0] * dims[1] * dims[2]) * sizeof(Mean));
    auto* means = reinterpret_cast<Mean*>(out.data());
    const auto* stored = reinterpret_cast<const Stored*>(volume.voxels.data());
    const std::int64_t nx = volume.dims[0], ny = volume.dims[1], nz = volume.dims[2];
    // Sums in double, block by block: exact for every 8- to 32-bit integer block up to 64^3 voxels.
    for (std::int64_t k = 0; k < dims[2]; ++k)
        for (std::int64_t j = 0; j < dims[1]; ++j)
            for (std::int64_t i = 0; i < dims[0]; ++i) {
                double sum = 0.0;
                std::int64_t n = 0;
                for (std::int64_t z = k * f; z < std::min(nz, (k + 1) * f); ++z)
                    for (std::int64_t y = j * f; y < std::min(ny, (j + 1) * f); ++y)
                        for (std::int64_t x = i * f; x < std::min(nx, (i + 1) * f); ++x, ++n)
                            sum += double(stored[std::size_t(x + nx * (y + ny * z))]);
                *means++ = Mean(sum / double(n));
            }
    return out;
}

}  // namespace

VolumeShape reduced_shape(const VolumeShape& shape, const VolumeOptions& options) {
    VolumeShape reduced = shape;
    // A sparse volume's memory follows its active voxels already; cropping or averaging its bricks would
    // give a dense one.
    if (shape.bricks > 0 && (options.region || (options.downsample && *options.downsample > 1)))
        throw OptionError(OptionError::Kind::refused, options.region ? "region" : "downsample",
                          std::string("\"") + (options.region ? "region" : "downsample") +
                              "\" is not applied to a sparse grid: it is rendered over its active voxels' "
                              "bounding box, with device memory for its occupied bricks only");
    if (options.region) {
        const VoxelRegion& region = *options.region;
        for (std::size_t a = 0; a < 3; ++a) {
            if (region.end[a] > shape.dims[a])
                throw OptionError(OptionError::Kind::invalid, "region",
                                  "region " + region_string(region) + " reaches past the volume's dims " +
                                      dims_string(shape.dims) + " (voxel indices from 0; the end is exclusive)");
            reduced.dims[a] = region.end[a] - region.begin[a];
        }
    }
    if (options.downsample && *options.downsample > 1) {
        reduced.dims = downsampled_dims(reduced.dims, *options.downsample);
        reduced.type = mean_type(shape.type);
    }
    return reduced;
}

Volume reduce_volume(Volume volume, const VolumeOptions& options) {
    if (!options.region && !(options.downsample && *options.downsample > 1)) return volume;
    const VolumeShape shape = reduced_shape({volume.dims, volume.type}, options);
    std::string note;
    // The file's frame keeps each voxel where it was: voxel (0, 0, 0) is now the region's first one, then
    // the mean of the first block, centred (f - 1) / 2 voxels in.
    auto move_origin = [&](glm::dvec3 voxels) {
        if (volume.frame && volume.frame_origin)
            for (int a = 0; a < 3; ++a) *volume.frame_origin += (*volume.frame)[a] * (volume.spacing[a] * voxels[a]);
    };
    if (options.region) {
        move_origin(glm::dvec3(double(options.region->begin[0]), double(options.region->begin[1]),
                               double(options.region->begin[2])));
        volume = crop(std::move(volume), *options.region);
        note += "region " + region_string(*options.region);
    }
    if (options.downsample && *options.downsample > 1) {
        const std::int64_t f = *options.downsample;
        move_origin(glm::dvec3(0.5 * double(f - 1)));
        volume.voxels = with_stored_type(volume.type, [&](auto tag) {
            using Stored = decltype(tag);
            return shape.type == VoxelType::float64 ? block_means<Stored, double>(volume, shape.dims, f)
                                                    : block_means<Stored, float>(volume, shape.dims, f);
        });
        volume.dims = shape.dims;
        volume.type = shape.type;
        volume.spacing *= double(f);
        note += std::string(note.empty() ? "" : ", ") + "downsample " + std::to_string(f);
    }
    volume.origin += " (" + note + ")";
    finish_volume(volume, options.nan);  // the new min and max (a block with a kept NaN voxel is NaN)
    return volume;
}

}  // namespace volcast::volume
