// Where a pass's pixels go: storage buffers, row-major over the pass's pixel grid (the whole frame, or the
// error probe's one pixel per block), which the host maps and reads as they are. Buffers, not storage
// images: on lavapipe an rgba32f image store costs 2.2 ms per 512x512 plane against 0.4 ms for a buffer
// store, and the image would still have to be copied into a buffer to be read (bench Floor/*).
// Needs, declared before inclusion: MarchParams p.
#ifndef VOLCAST_OUTPUT_GLSL
#define VOLCAST_OUTPUT_GLSL

layout(std430, binding = VC_BINDING_OUTPUT) writeonly buffer Output { vec4 output_pixels[]; };
layout(std430, binding = VC_BINDING_AOV) writeonly buffer Aov { vec4 aov_pixels[]; };
layout(std430, binding = VC_BINDING_AOV_NORMAL) writeonly buffer Normal { vec4 normal_pixels[]; };

// The grid this invocation renders, and its place there. A pass renders one grid of pixels: pixel =
// invocation * image.z + image.w (the whole frame, or the error probe's centre of each block). The error
// probe's dispatch also carries the contrast probe's grid, from invocation row contrast.z on: on lavapipe
// every dispatch costs about 2 ms whatever its size, and the two grids march at the same step.
uvec2 grid_id;
uvec2 grid_spacing = uvec2(1u, 0u);   // x: stride, y: offset of the grid's pixels
uint grid_base = 0u;                  // the grid's first pixel in the pass's planes
bool in_contrast_probe = false;
// The grid's step (h, 1 / h) and where its step table and occupancy grid start in their buffers: a
// trial's dispatch marches the probe's pixels at two steps (MarchParams::coarse).
float march_h, march_inv_h;
int table_base = 0, occupancy_base = 0;

// First in main: where this invocation's grid and pixels are; false for a contrast probe's workgroup
// that cannot see the box (its chosen pixel stays all ones, which the host skips).
bool place_invocation() {
    grid_id = gl_GlobalInvocationID.xy;
    grid_spacing = p.image.zw;
    march_h = p.march.x;
    march_inv_h = p.march.w;
    if (p.coarse.x != 0u && gl_GlobalInvocationID.y >= p.coarse.x) {
        grid_id.y -= p.coarse.x;
        grid_base = p.coarse.y;
        table_base = int(p.coarse.z);
        occupancy_base = int(p.coarse.w);
        march_h = p.coarse_march.x;
        march_inv_h = p.coarse_march.y;
        return true;
    }
    if (p.contrast.x == 0u || gl_GlobalInvocationID.y < p.contrast.z) return true;
    in_contrast_probe = true;
    grid_id.y -= p.contrast.z;
    grid_spacing = uvec2(p.contrast.x, p.contrast.x / 2u);
    grid_base = p.contrast.y;
    uvec2 group = grid_id / gl_WorkGroupSize.xy;
    return all(greaterThanEqual(group, p.contrast_groups.xy)) && all(lessThan(group, p.contrast_groups.zw));
}

// The image pixel at this invocation's place in its grid.
uvec2 grid_pixel() { return grid_id * grid_spacing.x + grid_spacing.y; }

// Its index in its grid: pixels spacing.y, spacing.y + spacing.x, ... of each row.
uint grid_local_index() {
    uint grid_width = (p.image.x - grid_spacing.y + grid_spacing.x - 1u) / grid_spacing.x;
    return grid_id.y * grid_width + grid_id.x;
}

// Where its pixel goes in the pass's planes.
uint grid_index() { return grid_base + grid_local_index(); }

#endif
