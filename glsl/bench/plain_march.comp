#version 450
// The yardstick for bench/: a plain march that only takes trilinear samples and sums them, with the
// same rays, chords and steps as dvr.comp, and the same output (a storage buffer). DVR's cost over this is the price of classification and
// compositing.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(std430, binding = VC_BINDING_OUTPUT) writeonly buffer Output { vec4 output_pixels[]; };

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    float sum = 0.0;
    float t0, t1;
    if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, ray.t_min, t0, t1)) {
        vec3 tc_origin = (ray.origin - p.box_min.xyz) * p.inv_extent.xyz;
        vec3 tc_dir = ray.dir * p.inv_extent.xyz;
        uint steps = uint(ceil((t1 - t0) / p.march.x));
        for (uint i = 0u; i < steps; ++i)
            sum += textureLod(volume_texture, tc_origin + min(t0 + (float(i) + 0.5) * p.march.x, t1) * tc_dir, 0.0).r;
    }
    output_pixels[pixel.y * p.image.x + pixel.x] = vec4(sum);
}
