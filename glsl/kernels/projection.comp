#version 450
// Projections of the reconstructed value along each pixel's chord through the box: its maximum (MIP),
// minimum (MinIP) or mean (average, a radiograph), mapped through the TF: rgb * a premultiplied, alpha a,
// the background composited under. These read the whole chord: no early termination.
//   maximum / minimum: exact, whatever the step: the ray walks the cells between voxel centres, where
//     the trilinear field is a cubic, and takes each cubic's extremum over its segment (ends and turns).
//   average: trapezoid rule for the integral of the value over the chord, divided by its length; with
//     a value range, only the parts of each step whose (linearly interpolated) value lies inside count,
//     in both.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;
layout(constant_id = VC_SPEC_PROJECTION_MODE) const int PROJECTION_MODE = VC_PROJECTION_MAXIMUM;
layout(constant_id = VC_SPEC_VALUE_RANGE) const bool VALUE_RANGE = false;
layout(constant_id = VC_SPEC_AOV_VALUE) const bool AOV_VALUE = false;
layout(constant_id = VC_SPEC_SKIP_EMPTY) const bool SKIP_EMPTY = false;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(std430, binding = VC_BINDING_TF_TABLE) readonly buffer Table { vec4 tf_table[]; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_OUTPUT, rgba32f) uniform writeonly image2D output_image;
layout(binding = VC_BINDING_AOV, rgba32f) uniform writeonly image2D aov_image;
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };   // grid and dims for the cell walk
layout(std430, binding = VC_BINDING_BRICK_RANGE) readonly buffer BrickRange { vec2 brick_range[]; };

#include "lib/cells.glsl"
#include "lib/bricks.glsl"
#include "lib/counters.glsl"


void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy * p.image.z + p.image.w;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;

    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    vec4 color = vec4(0.0);
    float t0, t1;
    bool seen = box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, t0, t1);
    float texel = 0.0;
    uint taken = 0u;
    if (seen) {
        vec3 tc_origin = (ray.origin - p.box_min.xyz) * p.inv_extent.xyz;
        vec3 tc_dir = ray.dir * p.inv_extent.xyz;
        float h = p.march.x;
        float chord = t1 - t0;
        uint steps = uint(ceil(chord * p.march.w));
        if (PROJECTION_MODE == VC_PROJECTION_AVERAGE) {
            // Trapezoid rule on the samples at step boundaries; with a value range, each step's value is
            // taken as linear between its ends and only the part of it inside [lo, hi] counts.
            float sum = 0.0, length = 0.0;
            taken = steps + 1u;
            float t_a = t0;
            float a = fma(textureLod(volume_texture, tc_origin + t0 * tc_dir, 0.0).r, p.classify.z, p.classify.w);
            for (uint i = 1u; i <= steps; ++i) {
                float t_b = min(t0 + float(i) * h, t1);
                float b = fma(textureLod(volume_texture, tc_origin + t_b * tc_dir, 0.0).r, p.classify.z, p.classify.w);
                float w = t_b - t_a;
                float mean = 0.5 * (a + b);
                if (VALUE_RANGE) {
                    float s0 = 0.0, s1 = 1.0;   // the part of the step inside the range, as fractions
                    if (a != b) {
                        float s_lo = (p.value_range.x - a) / (b - a), s_hi = (p.value_range.y - a) / (b - a);
                        s0 = max(0.0, min(s_lo, s_hi));
                        s1 = min(1.0, max(s_lo, s_hi));
                    } else if (a < p.value_range.x || a > p.value_range.y) {
                        s1 = 0.0;
                    }
                    float inside = max(s1 - s0, 0.0);
                    mean = a + (b - a) * 0.5 * (s0 + s1);
                    w *= inside;
                }
                sum += mean * w;
                length += w;
                a = b;
                t_a = t_b;
            }
            seen = length > 0.0;
            // Back to texel units, which the TF lookup below expects.
            texel = seen ? (sum / length - p.classify.w) / p.classify.z : 0.0;
        } else {
            // Exact: walk the cells; in each, the field along the ray is a cubic whose extremum over the
            // segment lies at an end or at one of its turns.
            CellWalk walk = cell_walk_start(ray.origin, ray.dir, p.box_min.xyz, t0, t1);
            float sign_ = PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -1.0 : 1.0;
            float best = -uintBitsToFloat(0x7f800000u);
            float t_in = t0;
            int max_cells = iso.dims.x + iso.dims.y + iso.dims.z + 3;
            for (int n = 0; n < max_cells; ++n) {
                float t_out = cell_exit(walk, t1);
                // A brick whose range cannot beat the extremum so far: walk through without fetching.
                if (SKIP_EMPTY) {
                    ivec3 brick = brick_of_cell(walk.cell);
                    vec2 range = brick_range[brick_index(brick)];
                    if ((PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -range.x : range.y) < best) {
                        t_in = cell_walk_leave_brick(walk, brick, t_in);
                        if (t_in >= t1) break;
                        continue;
                    }
                }
                float L = max(t_out - t_in, 0.0);
                ++taken;
                vec4 f = sign_ * cell_cubic(cell_corners(walk.cell), walk.g0 + t_in * walk.gd - vec3(walk.cell), walk.gd);
                vec2 turns = cubic_turns(f, L);
                best = max(best, max(max(f.x, cubic_at(f, L)), max(cubic_at(f, turns.x), cubic_at(f, turns.y))));
                if (t_out >= t1) break;
                cell_advance(walk);
                t_in = t_out;
            }
            texel = sign_ * best;
        }
    }
    if (seen) {
        vec4 tf = tf_table[uint(clamp(fma(texel, p.classify.x, p.classify.y), 0.0, p.march.z))];
        color = vec4(tf.rgb * tf.a, tf.a);
    }
    count_samples(taken);
    imageStore(output_image, ivec2(gl_GlobalInvocationID.xy), color + (1.0 - color.a) * p.background);
    if (AOV_VALUE) {
        // Where no value is seen: -inf for MIP, +inf for MinIP, NaN for the average.
        float none = PROJECTION_MODE == VC_PROJECTION_MAXIMUM   ? uintBitsToFloat(0xff800000u)
                     : PROJECTION_MODE == VC_PROJECTION_MINIMUM ? uintBitsToFloat(0x7f800000u)
                                                                : uintBitsToFloat(0x7fc00000u);
        float value = seen ? fma(texel, p.classify.z, p.classify.w) : none;
        imageStore(aov_image, ivec2(gl_GlobalInvocationID.xy), vec4(0.0, 0.0, value, 0.0));
    }
}
