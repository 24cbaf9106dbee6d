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
};

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& volume);

}  // namespace volcast::render
