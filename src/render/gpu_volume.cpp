#include "render/gpu_volume.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include "core/error.h"

namespace volcast::render {
namespace {

template <typename T>
const T* typed(const volume::Volume& v) {
    return reinterpret_cast<const T*>(v.voxels.data());
}

template <typename T>
std::vector<float> to_float(const volume::Volume& v, double subtract, double multiply) {
    const std::size_t n = v.voxel_count();
    std::vector<float> out(n);
    const T* in = typed<T>(v);
    for (std::size_t i = 0; i < n; ++i) out[i] = float((double(in[i]) - subtract) * multiply);
    return out;
}

}  // namespace

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& v) {
    for (int axis = 0; axis < 3; ++axis)
        if (std::uint64_t(v.dims[axis]) > context.limits().maxImageDimension3D)
            throw DeviceError(DeviceError::Kind::over_limit, v.origin + ": dimension " + std::to_string(v.dims[axis]) +
                                                                 " exceeds this device's 3-D image limit of " +
                                                                 std::to_string(context.limits().maxImageDimension3D));

    // Refused before the conversion to float32 allocates it on the host, let alone on the device.
    const VkDeviceSize texture = VkDeviceSize(v.voxel_count()) * sizeof(float);
    gpu::require_memory(context, v.origin + ": the volume, as a float32 texture,", texture, texture);

    std::vector<float> floats;
    GpuVolume out;
    double stored_offset = 0.0;  // stored = texel * stored_scale + stored_offset
    double stored_scale = 1.0;
    // 8- and 16-bit integers are exact in float32 as they are: the texel is the stored number, so a
    // threshold at one of the data's own values (an isovalue, a TF step, a value range) compares exactly
    // with it, and MIP returns the voxel's value unchanged. Wider types are stored relative to their
    // minimum so float32 keeps the detail, not the offset, and scaled by a power of two (exact) into
    // [0, 2): the kernels then never square a 1e29 into infinity nor a 1e-37 into zero, and a GPU that
    // flushes subnormals loses no data.
    if (voxel_size(v.type) > 2) {
        const double lo = (v.min_value - v.offset) / v.scale;  // the stored numbers' range
        const double hi = (v.max_value - v.offset) / v.scale;
        stored_offset = std::isfinite(lo) ? lo : 0.0;
        const double range = std::abs(hi - lo);
        if (std::isfinite(range) && range > 0.0) stored_scale = std::ldexp(1.0, std::ilogb(range));
    }
    const double multiply = 1.0 / stored_scale;  // a power of two: exact
    switch (v.type) {
        case VoxelType::uint8:
            floats = to_float<std::uint8_t>(v, stored_offset, multiply);
            break;
        case VoxelType::int8:
            floats = to_float<std::int8_t>(v, stored_offset, multiply);
            break;
        case VoxelType::uint16:
            floats = to_float<std::uint16_t>(v, stored_offset, multiply);
            break;
        case VoxelType::int16:
            floats = to_float<std::int16_t>(v, stored_offset, multiply);
            break;
        case VoxelType::uint32:
            floats = to_float<std::uint32_t>(v, stored_offset, multiply);
            break;
        case VoxelType::int32:
            floats = to_float<std::int32_t>(v, stored_offset, multiply);
            break;
        case VoxelType::float32:
            floats = to_float<float>(v, stored_offset, multiply);
            break;
        case VoxelType::float64:
            floats = to_float<double>(v, stored_offset, multiply);
            break;
    }
    out.value_scale = v.scale * stored_scale;
    out.value_offset = v.scale * stored_offset + v.offset;

    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32_SFLOAT;
    desc.width = std::uint32_t(v.dims[0]);
    desc.height = std::uint32_t(v.dims[1]);
    desc.depth = std::uint32_t(v.dims[2]);
    out.image = gpu::Image(context, desc, true);
    out.bricks = brick_ranges(std::span<const float>(floats), v.dims);
    const auto bytes = std::as_bytes(std::span(floats));
    out.image.upload(context, bytes, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    return out;
}

}  // namespace volcast::render
