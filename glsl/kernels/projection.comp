#version 450
// Projections of the reconstructed value along each pixel's chord through the box: its maximum (MIP),
// minimum (MinIP) or mean (average, a radiograph), mapped through the TF: rgb * a premultiplied, alpha a,
// the background composited under. These read the whole chord: no early termination.
//   maximum / minimum: samples at every step boundary (so an axis-aligned ray through voxel centres
//     meets every centre when the step divides the spacing); each local extremum is judged by its
//     parabola, and a golden-section refinement around the most promising one finds the extremum
//     between samples.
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

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(std430, binding = VC_BINDING_TF_TABLE) readonly buffer Table { vec4 tf_table[]; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_OUTPUT, rgba32f) uniform writeonly image2D output_image;
layout(binding = VC_BINDING_AOV, rgba32f) uniform writeonly image2D aov_image;

// Golden-section refinement: 14 rounds shrink the bracket to 0.618^14 = 1.2e-3 of its width.
const int kRefineRounds = 14;
const float kGolden = 0.6180340;

vec3 tc_origin;
vec3 tc_dir;

// The value at ray parameter t, signed so that larger is better (minimum: negated), in texel units.
float score(float t) {
    float texel = textureLod(volume_texture, tc_origin + t * tc_dir, 0.0).r;
    return PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -texel : texel;
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy * p.image.z + p.image.w;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;

    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    vec4 color = vec4(0.0);
    float t0, t1;
    bool seen = box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, t0, t1);
    float texel = 0.0;
    if (seen) {
        tc_origin = (ray.origin - p.box_min.xyz) * p.inv_extent.xyz;
        tc_dir = ray.dir * p.inv_extent.xyz;
        float h = p.march.x;
        float chord = t1 - t0;
        uint steps = uint(ceil(chord * p.march.w));
        if (PROJECTION_MODE == VC_PROJECTION_AVERAGE) {
            // Trapezoid rule on the samples at step boundaries; with a value range, each step's value is
            // taken as linear between its ends and only the part of it inside [lo, hi] counts.
            float sum = 0.0, length = 0.0;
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
            // Every local maximum of the samples is judged by the peak of the parabola through it and
            // its neighbours, so a narrow peak between two samples is not lost to a broad one that
            // happens to be sampled higher; the most promising one is then refined.
            float best = score(t0), t_best = t0, promise = best;
            float s_prev2 = best, s_prev = best;
            for (uint i = 1u; i <= steps; ++i) {
                float t = min(t0 + float(i) * h, t1);
                float s = score(t);
                if (s > best) best = s;
                float curvature = 2.0 * s_prev - s_prev2 - s;
                float peak = s_prev + (s - s_prev2) * (s - s_prev2) / (8.0 * max(curvature, 1e-12));
                float candidate = (i >= 2u && s_prev >= s_prev2 && s_prev >= s) ? peak : s_prev;
                if (candidate > promise) {
                    promise = candidate;
                    t_best = t0 + float(i - 1u) * h;
                }
                if (s > promise) {
                    promise = s;
                    t_best = t;
                }
                s_prev2 = s_prev;
                s_prev = s;
            }
            // The extremum lies within a step of the most promising sample; narrow [a, b] around it.
            float a = max(t_best - h, t0), b = min(t_best + h, t1);
            float c = b - kGolden * (b - a), d = a + kGolden * (b - a);
            float sc = score(c), sd = score(d);
            for (int r = 0; r < kRefineRounds; ++r) {
                if (sc > sd) {
                    b = d; d = c; sd = sc;
                    c = b - kGolden * (b - a); sc = score(c);
                } else {
                    a = c; c = d; sc = sd;
                    d = a + kGolden * (b - a); sd = score(d);
                }
            }
            best = max(best, max(sc, sd));
            texel = PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -best : best;
        }
    }
    if (seen) {
        vec4 tf = tf_table[uint(clamp(fma(texel, p.classify.x, p.classify.y), 0.0, p.march.z))];
        color = vec4(tf.rgb * tf.a, tf.a);
    }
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
