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

// 8/16-bit integers: shift to unsigned and widen to 16 bits so that texel * 65535 is the shifted value.
template <typename T>
std::vector<std::uint16_t> to_unorm16(const volume::Volume& v, std::uint32_t shift, std::uint32_t widen) {
    const std::size_t n = v.voxel_count();
    std::vector<std::uint16_t> out(n);
    const T* in = typed<T>(v);
    for (std::size_t i = 0; i < n; ++i) out[i] = std::uint16_t((std::int32_t(in[i]) + std::int32_t(shift)) * widen);
    return out;
}

template <typename T>
std::vector<float> to_float(const volume::Volume& v, double subtract) {
    const std::size_t n = v.voxel_count();
    std::vector<float> out(n);
    const T* in = typed<T>(v);
    for (std::size_t i = 0; i < n; ++i) out[i] = float(double(in[i]) - subtract);
    return out;
}

}  // namespace

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& v) {
    for (int axis = 0; axis < 3; ++axis)
        if (std::uint64_t(v.dims[axis]) > context.limits().maxImageDimension3D)
            throw DeviceError(DeviceError::Kind::over_limit, v.origin + ": dimension " + std::to_string(v.dims[axis]) +
                                                                 " exceeds this device's 3-D image limit of " +
                                                                 std::to_string(context.limits().maxImageDimension3D));

    std::vector<std::uint16_t> unorm;
    std::vector<float> floats;
    GpuVolume out;
    double stored_scale = 1.0, stored_offset = 0.0;  // stored = stored_scale * texel + stored_offset
    switch (v.type) {
        case VoxelType::uint8:
            unorm = to_unorm16<std::uint8_t>(v, 0, 257);
            stored_scale = 255.0;
            break;
        case VoxelType::int8:
            unorm = to_unorm16<std::int8_t>(v, 128, 257);
            stored_scale = 255.0;
            stored_offset = -128.0;
            break;
        case VoxelType::uint16:
            unorm = to_unorm16<std::uint16_t>(v, 0, 1);
            stored_scale = 65535.0;
            break;
        case VoxelType::int16:
            unorm = to_unorm16<std::int16_t>(v, 32768, 1);
            stored_scale = 65535.0;
            stored_offset = -32768.0;
            break;
        // Wider types are stored relative to their minimum so float32 keeps the detail, not the offset.
        case VoxelType::uint32:
        case VoxelType::int32:
        case VoxelType::float32:
        case VoxelType::float64: {
            const double lo = (v.min_value - v.offset) / v.scale;  // minimum stored number
            stored_offset = std::isfinite(lo) ? lo : 0.0;
            switch (v.type) {
                case VoxelType::uint32:
                    floats = to_float<std::uint32_t>(v, stored_offset);
                    break;
                case VoxelType::int32:
                    floats = to_float<std::int32_t>(v, stored_offset);
                    break;
                case VoxelType::float32:
                    floats = to_float<float>(v, stored_offset);
                    break;
                default:
                    floats = to_float<double>(v, stored_offset);
                    break;
            }
            break;
        }
    }
    out.value_scale = v.scale * stored_scale;
    out.value_offset = v.scale * stored_offset + v.offset;

    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = unorm.empty() ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R16_UNORM;
    desc.width = std::uint32_t(v.dims[0]);
    desc.height = std::uint32_t(v.dims[1]);
    desc.depth = std::uint32_t(v.dims[2]);
    out.image = gpu::Image(context, desc, true);
    out.bricks = unorm.empty() ? brick_ranges(std::span<const float>(floats), v.dims)
                               : brick_ranges(std::span<const std::uint16_t>(unorm), v.dims);
    const auto bytes = unorm.empty() ? std::as_bytes(std::span(floats)) : std::as_bytes(std::span(unorm));
    out.image.upload(context, bytes, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    return out;
}

}  // namespace volcast::render
