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

// This invocation's place in the pass's grid: pixels image.w, image.w + image.z, ... of each row.
uint grid_index() {
    uint grid_width = (p.image.x - p.image.w + p.image.z - 1u) / p.image.z;
    return gl_GlobalInvocationID.y * grid_width + gl_GlobalInvocationID.x;
}

#endif
