#include "render/gpu_volume.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include "core/error.h"

namespace volcast::render {

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& v) {
    for (int axis = 0; axis < 3; ++axis)
        if (std::uint64_t(v.dims[axis]) > context.limits().maxImageDimension3D)
            throw DeviceError(DeviceError::Kind::over_limit, v.origin + ": dimension " + std::to_string(v.dims[axis]) +
                                                                 " exceeds this device's 3-D image limit of " +
                                                                 std::to_string(context.limits().maxImageDimension3D));

    // Refused before anything is allocated.
    const VkDeviceSize texture = VkDeviceSize(v.voxel_count()) * sizeof(float);
    gpu::require_memory(context, v.origin + ": the volume, as a float32 texture,", texture, texture);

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
    out.value_scale = v.scale * stored_scale;
    out.value_offset = v.scale * stored_offset + v.offset;
    out.stored_offset = stored_offset;
    out.stored_multiply = multiply;

    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32_SFLOAT;
    desc.width = std::uint32_t(v.dims[0]);
    desc.height = std::uint32_t(v.dims[1]);
    desc.depth = std::uint32_t(v.dims[2]);
    out.image = gpu::Image(context, desc, true);
    out.bricks = brick_ranges(v, stored_offset, multiply);
    // Converted slab by slab into the staging buffer: the host never holds a float copy of the volume.
    const std::size_t slice = std::size_t(v.dims[0]) * std::size_t(v.dims[1]);
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        out.image.upload_slabs(
            context,
            [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
                auto* texels = reinterpret_cast<float*>(staging);
                const auto* from = stored + std::size_t(z0) * slice;
                const std::size_t n = std::size_t(z1 - z0) * slice;
                for (std::size_t i = 0; i < n; ++i) texels[i] = float((double(from[i]) - stored_offset) * multiply);
            },
            VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    });
    return out;
}

VkDeviceSize gradient_texture_bytes(const volume::Volume& volume) {
    return VkDeviceSize(volume.dims[0] + 2) * VkDeviceSize(volume.dims[1] + 2) * VkDeviceSize(volume.dims[2] + 2) * 4 *
           sizeof(float);
}

gpu::Image upload_gradient(gpu::Context& context, const volume::Volume& v, const GpuVolume& texels) {
    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    desc.width = std::uint32_t(v.dims[0] + 2);
    desc.height = std::uint32_t(v.dims[1] + 2);
    desc.depth = std::uint32_t(v.dims[2] + 2);
    gpu::Image image(context, desc, true);
    const std::int64_t nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    const double offset = texels.stored_offset, multiply = texels.stored_multiply;
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        // The difference of two stored numbers in double, then scaled: the texel values' own difference.
        const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
            return double(stored[std::size_t((z * ny + y) * nx + x)]);
        };
        image.upload_slabs(
            context,
            [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
                auto* out = reinterpret_cast<float*>(staging);
                // Padded texel (px, py, pz) is voxel (px - 1, py - 1, pz - 1), clamped; a padding texel's
                // component along its own axis is 0.
                const auto clamp_index = [](std::int64_t i, std::int64_t n) {
                    return std::clamp<std::int64_t>(i, 0, n - 1);
                };
                for (std::int64_t pz = z0; pz < std::int64_t(z1); ++pz) {
                    const std::int64_t z = clamp_index(pz - 1, nz);
                    const bool z_inside = pz >= 1 && pz <= nz;
                    const std::int64_t zm = std::max<std::int64_t>(z - 1, 0), zp = std::min(z + 1, nz - 1);
                    for (std::int64_t py = 0; py < ny + 2; ++py) {
                        const std::int64_t y = clamp_index(py - 1, ny);
                        const bool y_inside = py >= 1 && py <= ny;
                        const std::int64_t ym = std::max<std::int64_t>(y - 1, 0), yp = std::min(y + 1, ny - 1);
                        for (std::int64_t px = 0; px < nx + 2; ++px) {
                            const std::int64_t x = clamp_index(px - 1, nx);
                            const bool x_inside = px >= 1 && px <= nx;
                            const std::int64_t xm = std::max<std::int64_t>(x - 1, 0), xp = std::min(x + 1, nx - 1);
                            out[0] = x_inside ? float((at(xp, y, z) - at(xm, y, z)) * multiply) : 0.0f;
                            out[1] = y_inside ? float((at(x, yp, z) - at(x, ym, z)) * multiply) : 0.0f;
                            out[2] = z_inside ? float((at(x, y, zp) - at(x, y, zm)) * multiply) : 0.0f;
                            out[3] = float((at(x, y, z) - offset) * multiply);
                            out += 4;
                        }
                    }
                }
            },
            VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    });
    return image;
}

}  // namespace volcast::render
