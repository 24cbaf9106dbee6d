#pragma once
// A Volume as a 3-D R32_SFLOAT texture with linear filtering (in float on every driver, unlike 8-bit
// formats that some drivers filter with 8-bit weights). Integers of 8 and 16 bits are their stored
// numbers, exactly, so thresholds at the data's own values compare exactly (a normalized R16_UNORM code
// put uint8 128 at 127.99999 and hid isosurfaces at powers of two); wider and floating types are stored
// relative to their minimum, scaled into [0, 2) by a power of two. value_scale and value_offset map the
// filtered texel back to data units.
#include "gpu/context.h"
#include "gpu/resources.h"
#include "render/occupancy.h"
#include "volume/volume.h"

namespace volcast::render {

struct GpuVolume {
    gpu::Image image;
    double value_scale = 1.0;  // data value = value_scale * texel + value_offset
    double value_offset = 0.0;
    BrickRanges bricks;  // texel ranges per 8^3 brick, for empty-space skipping
    // texel = (stored number - stored_offset) * stored_multiply
    double stored_offset = 0.0;
    double stored_multiply = 1.0;
};

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& volume);

// Bytes of the gradient texture of `volume` (RGBA32F, one texel of padding on every side).
VkDeviceSize gradient_texture_bytes(const volume::Volume& volume);

// The voxels' central differences in texel units, t[i + 1] - t[i - 1] along each axis with the indices
// clamped to the volume (what central differences of the clamp-to-edge field give at voxel centres), as a
// 3-D RGBA32F texture with linear filtering (w: the texel itself): lit DVR's normals in one fetch, not six.
// Between voxel centres the filtered texture is the field's central difference (along an axis the field is
// linear between centres). In the half-voxel shell outside the outer centres the field is clamped: there
// the difference along the axis falls linearly to half its value at the face, and across it stays as it
// is, so one padding texel on each side holds 0 for the component along its axis and the neighbour's
// value for the others. Texel i of the volume is texel i + 1 here.
gpu::Image upload_gradient(gpu::Context& context, const volume::Volume& volume, const GpuVolume& texels);

}  // namespace volcast::render
