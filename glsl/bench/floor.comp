#version 450
// The per-pixel floor of a frame, for bench/ (Floor/*): the rays and the box test of every kernel, then
// the pixel written one of three ways (WRITE: 0 an rgba32f image store, 1 a vec4 storage-buffer store,
// 2 nothing but a sum kept alive). With a camera that sees nothing, what is left is lavapipe's dispatch,
// ray set-up and output costs.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;
layout(constant_id = 20) const int WRITE = 0;
layout(constant_id = 21) const bool RAYS = true;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(binding = VC_BINDING_OUTPUT, rgba32f) uniform writeonly image2D output_image;
layout(std430, binding = VC_BINDING_TF_TABLE) buffer Pixels { vec4 pixels[]; };

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    vec4 color = p.background;
    if (RAYS) {
        Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
        float t0, t1;
        if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, ray.t_min, t0, t1)) color = vec4(t1 - t0);
    }
    if (WRITE == 0) imageStore(output_image, ivec2(pixel), color);
    if (WRITE == 1) pixels[pixel.y * p.image.x + pixel.x] = color;
    if (WRITE == 2 && color.x == 12345.0) pixels[0] = color;
}
