#pragma once
// A Volume as a 3-D texture with linear filtering. Integer voxels of 8 and 16 bits become R16_UNORM
// (exact, and filtered in float on every driver, unlike 8-bit formats that some drivers filter with
// 8-bit weights); wider and floating types become R32_SFLOAT. `texel_to_value` maps the filtered texel
// back to data units.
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
