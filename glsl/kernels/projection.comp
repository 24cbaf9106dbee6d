#version 450
// Projections of the reconstructed value along each pixel's chord through the box: its maximum (MIP),
// minimum (MinIP) or mean (average, a radiograph), mapped through the TF: rgb * a premultiplied, alpha a,
// the background composited under. These read the whole chord: no early termination.
//   maximum / minimum: exact, whatever the step: the ray walks the cells between voxel centres, where
//     the trilinear field is a cubic, and takes each cubic's extremum over its segment (ends and turns),
//     held to the cell's corner range (where the exact extremum lies), so that rounding never returns a
//     value the data does not reach.
// The TF is evaluated exactly at the projected value, from its control points (not a table): narrow TFs
// keep their shape at any magnitude of the data.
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
layout(constant_id = VC_SPEC_CELL_REACH) const bool CELL_REACH = false;
layout(constant_id = VC_SPEC_EXACT_RECONSTRUCTION) const bool EXACT_RECONSTRUCTION = false;
layout(constant_id = VC_SPEC_CROP) const bool CROP = false;
layout(constant_id = VC_SPEC_CLIP_PLANES) const int CLIP_PLANES = 0;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
#include "lib/output.glsl"
// The TF's control points in texel order (src/render/classification.h, make_point_table): per point,
// (position hi, position lo, 1 / distance to the next point, 0) in sign-adjusted texel units, then rgba.
layout(binding = VC_BINDING_TF_TABLE) uniform samplerBuffer tf_table;
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };   // grid and dims for the cell walk
layout(binding = VC_BINDING_BRICK_RANGE) uniform samplerBuffer brick_range;

#include "lib/cells.glsl"
#include "lib/bricks.glsl"
#include "lib/counters.glsl"
#include "lib/clip.glsl"
#include "lib/field.glsl"
#include "lib/nan_cells.glsl"
#include "lib/probe_pixel.glsl"

// The largest corner of each cell (mip), or minus the smallest (minip), in the extremum's sign: a cell whose
// reach is at most the extremum so far cannot change it (what a cell adds is at most its reach), so the
// walk passes it without fetching its corners, and the image is the one without, bit for bit.
layout(binding = VC_BINDING_CELL_REACH) uniform samplerBuffer cell_reach;
float reach_of(ivec3 cell) {
    ivec3 n = iso.dims.xyz + 1;
    ivec3 c = cell + 1;
    return texelFetch(cell_reach, (c.z * n.y + c.y) * n.x + c.x).r;
}

// x >= point k, exactly: x - hi is exact where they are close (Sterbenz), and where they are not, the
// difference dwarfs lo.
bool at_or_past(float x, int k) {
    vec4 point = texelFetch(tf_table, table_base + 2 * k);
    return x - point.x >= point.y;
}

// The TF at a texel: piecewise linear between the points, clamped outside them, right-continuous at a
// step (the later of two equal points wins at the step).
vec4 transfer_function_at(float texel) {
    float x = texel * p.lookup.y;
    int n = int(p.lookup.z);
    if (!at_or_past(x, 0)) return texelFetch(tf_table, table_base + 1);
    // The last point at or before x: lo is, hi is not (or is the end).
    int lo = 0, hi = n;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (at_or_past(x, mid)) lo = mid; else hi = mid;
    }
    if (lo == n - 1) return texelFetch(tf_table, table_base + 2 * lo + 1);
    vec4 point = texelFetch(tf_table, table_base + 2 * lo);
    float past = (x - point.x) - point.y;
    float w = past > 0.0 ? min(past * point.z, 1.0) : 0.0;
    return mix(texelFetch(tf_table, table_base + 2 * lo + 1), texelFetch(tf_table, table_base + 2 * lo + 3), w);
}

void main() {
    if (!place_invocation()) return;
    uvec2 pixel = grid_pixel();
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    pixel = probe_pixel(pixel);

    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    vec4 color = vec4(0.0);
    float t0, t1;
    bool seen = box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, ray.t_min, t0, t1) &&
                clip_chord(ray.origin, ray.dir, t0, t1);
    float texel = 0.0;
    uint taken = 0u;
    if (seen) {
        vec3 tc_origin = (ray.origin - p.box_min.xyz) * p.inv_extent.xyz;
        vec3 tc_dir = ray.dir * p.inv_extent.xyz;
        float h = march_h;
        float chord = t1 - t0;
        uint steps = uint(ceil(chord * march_inv_h));
        if (PROJECTION_MODE == VC_PROJECTION_AVERAGE) {
            // Trapezoid rule on the samples at step boundaries; with a value range, each step's value is
            // taken as linear between its ends and only the part of it inside [lo, hi] counts.
            // The mean lies within the values it averages: held to them, a constant reads back exactly.
            float sum = 0.0, length = 0.0, lowest = uintBitsToFloat(0x7f800000u), highest = -lowest;
            taken = steps + 1u;
            float t_a = t0;
            float a = fma(field_sample(tc_origin + t0 * tc_dir), p.classify.z, p.classify.w);
            // A step with an end in a cell without field (NAN_CELLS) does not count.
            bool a_absent = nan_at(tc_origin + t0 * tc_dir, p.texels.xyz);
            for (uint i = 1u; i <= steps; ++i) {
                float t_b = min(t0 + float(i) * h, t1);
                float b = fma(field_sample(tc_origin + t_b * tc_dir), p.classify.z, p.classify.w);
                bool b_absent = nan_at(tc_origin + t_b * tc_dir, p.texels.xyz);
                float w = NAN_CELLS && (a_absent || b_absent) ? 0.0 : t_b - t_a;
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
                if (w > 0.0) {
                    float part_lo = VALUE_RANGE ? max(min(a, b), p.value_range.x) : min(a, b);
                    float part_hi = VALUE_RANGE ? min(max(a, b), p.value_range.y) : max(a, b);
                    lowest = min(lowest, part_lo);
                    highest = max(highest, part_hi);
                }
                a = b;
                a_absent = b_absent;
                t_a = t_b;
            }
            seen = length > 0.0;
            // Back to texel units, which the TF lookup below expects.
            texel = seen ? (clamp(sum / length, lowest, highest) - p.classify.w) / p.classify.z : 0.0;
        } else {
            // Exact: walk the cells; in each, the field along the ray is a cubic whose extremum over the
            // segment lies at an end or at one of its turns.
            CellWalk walk = cell_walk_start(ray.origin, ray.dir, p.box_min.xyz, t0, t1);
            float sign_ = PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -1.0 : 1.0;
            float best = -uintBitsToFloat(0x7f800000u);
            float t_in = t0;
            int max_cells = iso.dims.x + iso.dims.y + iso.dims.z + 3;
            // Each cell's corners: the previous cell's shared face carried over, the other one fetched.
            CarriedCorners corners = carried_corners_start();
            max_cells += int(p.bricks.x + p.bricks.y + p.bricks.z) + 1;   // a turn more per brick jumped
            for (int n = 0; n < max_cells; ++n) {
                float t_out = cell_exit(walk, t1);
                // A brick whose range cannot beat the extremum so far: walk through without fetching.
                if (SKIP_EMPTY) {
                    ivec3 brick = brick_of_cell(walk.cell);
                    vec2 range = texelFetch(brick_range, brick_index(brick)).xy;
                    if ((PROJECTION_MODE == VC_PROJECTION_MINIMUM ? -range.x : range.y) < best) {
                        t_in = cell_walk_leave_brick(walk, brick, t_in);
                        carried_corners_jumped(corners);
                        if (t_in >= t1) break;
                        continue;
                    }
                }
                if (CELL_REACH) {
                    // Through the cells that cannot beat the extremum, in a loop of their own: on lavapipe an
                    // if's body is paid by every lane, a loop's only while some lane needs it.
                    // Its own count: the cells it passes are turns the outer loop does not take.
                    bool passed = false, done = false;
                    for (int m = 0; reach_of(walk.cell) <= best && m < max_cells; ++m) {
                        if (t_out >= t1) {
                            done = true;
                            break;
                        }
                        cell_advance(walk);
                        t_in = t_out;
                        t_out = cell_exit(walk, t1);
                        passed = true;
                    }
                    if (done) break;
                    // The cell the walk stopped in shares no fetched face.
                    if (passed) carried_corners_jumped(corners);
                }
                // The cell's corners: one face, or a fresh cell's two (lib/cells.glsl).
                for (int f = 0; f < 2 && !carried_corners_fetch(corners, walk.cell); ++f) {}
                Corners k = corners.k;
                // A cell without field (NAN_CELLS) holds no value to project.
                if (!(NAN_CELLS && is_nan_cell(walk.cell, iso.dims.xyz))) {
                    float L = max(t_out - t_in, 0.0);
                    ++taken;
                    vec4 f = sign_ * cell_cubic(k, walk.g0 + t_in * walk.gd - vec3(walk.cell), walk.gd);
                    vec2 turns = cubic_turns(f, L);
                    float extremum = max(max(f.x, cubic_at(f, L)), max(cubic_at(f, turns.x), cubic_at(f, turns.y)));
                    best = max(best, min(extremum, sign_ * (PROJECTION_MODE == VC_PROJECTION_MINIMUM ? corner_min(k) : corner_max(k))));
                }
                if (t_out >= t1) break;
                carried_corners_advanced(corners, cell_advance(walk), walk.step_dir);
                t_in = t_out;
            }
            texel = sign_ * best;
            if (NAN_CELLS) seen = best > -uintBitsToFloat(0x7f800000u);
        }
    }
    if (seen) {
        vec4 tf = transfer_function_at(texel);
        color = vec4(tf.rgb * tf.a, tf.a);
    }
    count_samples(taken);
    output_pixels[grid_index()] = color + (1.0 - color.a) * p.background;
    note_probe_pixel(pixel);
    if (AOV_VALUE) {
        // Where no value is seen: -inf for MIP, +inf for MinIP, NaN for the average.
        float none = PROJECTION_MODE == VC_PROJECTION_MAXIMUM   ? uintBitsToFloat(0xff800000u)
                     : PROJECTION_MODE == VC_PROJECTION_MINIMUM ? uintBitsToFloat(0x7f800000u)
                                                                : uintBitsToFloat(0x7fc00000u);
        float value = seen ? fma(texel, p.classify.z, p.classify.w) : none;
        aov_pixels[grid_index()] = vec4(0.0, 0.0, value, 0.0);
    }
}
