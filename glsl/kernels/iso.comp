#version 450
// Isosurfaces with exact hits. The ray walks the cells between voxel centres (3-D DDA, including the
// half-voxel clamp margin at the faces); in each cell the trilinear field along the ray is a cubic in
// the ray parameter, built from the cell's 8 corners. The cubic is cut at its extrema into monotone
// pieces, so every crossing of every isovalue is found, even two in one cell (a shell thinner than a
// voxel), and refined by bisection far below the contract's 1e-3 voxel. The rule (docs/scene-format.md,
// "Isosurfaces"): the inside is where value >= isovalue; a hit is where the ray enters or leaves the
// inside; an inside of zero length (a touch) is no hit; the box faces are not part of the surface. Hits
// composite front to back in ray order until the first opaque one.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;
layout(constant_id = VC_SPEC_EARLY_TERMINATION) const bool EARLY_TERMINATION = true;
layout(constant_id = VC_SPEC_ISO_COUNT) const int ISO_COUNT = 1;
layout(constant_id = VC_SPEC_PHONG) const bool PHONG = true;
layout(constant_id = VC_SPEC_DIRECTIONAL_LIGHT) const bool DIRECTIONAL_LIGHT = false;
layout(constant_id = VC_SPEC_AOV_DEPTH) const bool AOV_DEPTH = false;
layout(constant_id = VC_SPEC_AOV_VALUE) const bool AOV_VALUE = false;
layout(constant_id = VC_SPEC_AOV_NORMAL) const bool AOV_NORMAL = false;
layout(constant_id = VC_SPEC_SKIP_EMPTY) const bool SKIP_EMPTY = false;
layout(constant_id = VC_SPEC_CROP) const bool CROP = false;
layout(constant_id = VC_SPEC_CLIP_PLANES) const int CLIP_PLANES = 0;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
#include "lib/output.glsl"
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_BRICK_RANGE) uniform samplerBuffer brick_range;

#include "lib/cells.glsl"
#include "lib/bricks.glsl"
#include "lib/counters.glsl"
#include "lib/shading.glsl"
#include "lib/clip.glsl"
#include "lib/nan_cells.glsl"

const int kBisections = 24;   // a cell piece / 2^24: ~6e-8 voxel

vec3 radiance = vec3(0.0);
float transmittance = 1.0;
float depth = uintBitsToFloat(0x7f800000u);
vec3 first_normal = vec3(0.0);
float first_value = uintBitsToFloat(0x7fc00000u);
bool done = false;

// The gradient of the trilinear field at x (cell coordinates), scaled by its largest component, so that no
// magnitude of data underflows or overflows its squares; (0, 0, 0) where it is at the rounding level of the
// corners and has no direction (a flat saddle or a plateau).
vec3 gradient_direction(Corners k, vec3 x) {
    vec3 grad = cell_gradient(k, x);
    float largest = max(max(abs(grad.x), abs(grad.y)), abs(grad.z));
    float magnitude = max(abs(corner_min(k)), abs(corner_max(k))) * max(max(iso.grid.x, iso.grid.y), iso.grid.z);
    return largest > 1e-12 * magnitude && !isinf(largest) ? grad / largest : vec3(0.0);
}

// The normal of a hit at cell coordinates x (corners k), facing the ray origin; the viewer's direction
// where the gradient vanishes.
vec3 hit_normal(Corners k, vec3 x, vec3 dir) {
    vec3 g = gradient_direction(k, x);
    vec3 n = g == vec3(0.0) ? -dir : normalize(g);
    return dot(n, dir) > 0.0 ? -n : n;
}

// a + w (b - a): exact where a == b, which mix's a (1 - w) + b w is not.
float lerp_exact(float a, float b, float w) { return fma(b - a, w, a); }

// The field where the ray leaves the cell through the face of `axis` (its coordinate exactly 0 or 1 there),
// blended from that face's four corners only, as the field is: a face whose corners are equal gives their
// value exactly, so a rise that ends on the face of a plateau at the isovalue reaches it in this cell
// (and takes its normal from the rise), instead of rounding to just below and hitting the flat plateau.
float exit_value(Corners k, vec3 x, int axis, bool upward) {
    x = clamp(x, 0.0, 1.0);
    x[axis] = upward ? 1.0 : 0.0;
    float y0 = lerp_exact(lerp_exact(k.v000, k.v100, x.x), lerp_exact(k.v010, k.v110, x.x), x.y);
    float y1 = lerp_exact(lerp_exact(k.v001, k.v101, x.x), lerp_exact(k.v011, k.v111, x.x), x.y);
    return lerp_exact(y0, y1, x.z);
}

// One hit of surface s at distance `t` from the eye, composited behind what came before it.
void composite_hit(int s, float t, vec3 n, vec3 dir) {
    vec3 color = iso.color[s].rgb;
    if (PHONG) {
        Reflection r = blinn_phong(n, dir);
        color = color * r.diffuse + r.specular;
    }
    float opacity = iso.surface[s].y;
    if (isinf(depth)) {
        depth = t;
        first_normal = n;
        first_value = iso.surface[s].z;
    }
    radiance += transmittance * opacity * color;
    transmittance *= 1.0 - opacity;
    done = transmittance <= 0.0 || (EARLY_TERMINATION && transmittance < p.march.y);
}

void main() {
    if (!place_invocation()) return;
    uvec2 pixel = grid_pixel();
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    uint taken = 0u;

    float t0, t1;
    if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, ray.t_min, t0, t1) &&
        clip_chord(ray.origin, ray.dir, t0, t1)) {
        CellWalk walk = cell_walk_start(ray.origin, ray.dir, p.box_min.xyz, t0, t1);
        bool inside[VC_MAX_ISOSURFACES];
        // Entered the inside at a point whose length the next piece decides: where, and its normal.
        uint pending = 0u;   // bit s: surface s
        float pending_t[VC_MAX_ISOSURFACES];
        vec3 pending_n[VC_MAX_ISOSURFACES];
        bool started = false;
        float t_in = t0;
        CarriedCorners corners = carried_corners_start();
        // A cell a turn, and a turn more per brick jumped.
        int max_cells = iso.dims.x + iso.dims.y + iso.dims.z + int(p.bricks.x + p.bricks.y + p.bricks.z) + 4;
        for (int n = 0; n < max_cells && !done && t_in < t1; ++n) {
            // The walk to the next cell the ray may cross a surface in, as a loop of its own: on a SIMD
            // machine (lavapipe's 8 lanes run an if's both sides, masked) the crossing work below then runs
            // once for the lanes together, not on every cell some lane walks.
            bool found = false;
            float t_out = t_in, L = 0.0, lowest = 0.0, highest = 0.0;
            Corners k;
            vec3 a = vec3(0.0);
            vec4 f = vec4(0.0);
            for (; n < max_cells && t_in < t1; ++n) {
                t_out = cell_exit(walk, t1);
                // A cell without field (NAN_CELLS) holds no surface, and after it the sides are new, as
                // where the ray enters the box: its faces are no surface either. (Bricks with such cells
                // are never skipped: render/occupancy.h.)
                if (NAN_CELLS && is_nan_cell(walk.cell, iso.dims.xyz)) {
                    pending = 0u;
                    started = false;
                    cell_advance(walk);
                    carried_corners_jumped(corners);   // its corners were not fetched
                    t_in = t_out;
                    continue;
                }
                // A brick wholly on the side the ray is on holds no crossable cell: walk through it without
                // fetching corners. (Only once the sides are known, from the first cell; a brick found
                // crossable stays so even after a hit flips a side, which only costs the fetches.)
                if (SKIP_EMPTY && started) {
                    ivec3 brick = brick_of_cell(walk.cell);
                    vec2 range = texelFetch(brick_range, brick_index(brick)).xy;
                    bool uncrossable_brick = true;
                    for (int s = 0; s < ISO_COUNT; ++s)
                        uncrossable_brick = uncrossable_brick &&
                                            (inside[s] ? range.x >= iso.surface[s].x : range.y < iso.surface[s].x);
                    if (uncrossable_brick && pending == 0u) {
                        t_in = cell_walk_leave_brick(walk, brick, t_in);
                        carried_corners_jumped(corners);
                        continue;
                    }
                }
                // The cell's corners: one face, or a fresh cell's two (lib/cells.glsl).
                for (int f = 0; f < 2 && !carried_corners_fetch(corners, walk.cell); ++f) {}
                L = max(t_out - t_in, 0.0);
                ++taken;
                k = corners.k;
                a = walk.g0 + t_in * walk.gd - vec3(walk.cell);
                f = cell_cubic(k, a, walk.gd);
                // The trilinear field stays within its corners' range, and so do the values used here.
                lowest = corner_min(k);
                highest = corner_max(k);
                if (!started) {
                    for (int s = 0; s < ISO_COUNT; ++s) inside[s] = field_at(f, 0.0, lowest, highest) >= iso.surface[s].x;
                    started = true;
                }
                // A cell wholly on the side the ray is already on cannot be crossed, so most cells end here.
                bool crossable = pending != 0u;
                for (int s = 0; s < ISO_COUNT; ++s)
                    crossable = crossable || (inside[s] ? lowest < iso.surface[s].x : highest >= iso.surface[s].x);
                if (crossable && L > 0.0) {
                    found = true;
                    break;
                }
                carried_corners_advanced(corners, cell_advance(walk), walk.step_dir);
                t_in = t_out;
            }
            if (!found) break;
            vec3 d = walk.gd;
            // The value where the ray leaves the cell: on the face it crosses, from that face alone (the
            // chord's end is no face: there the cubic).
            int exit_axis = (walk.t_next.x <= walk.t_next.y && walk.t_next.x <= walk.t_next.z) ? 0
                            : (walk.t_next.y <= walk.t_next.z ? 1 : 2);
            float leaving = t_out < t1 ? clamp(exit_value(k, a + L * d, exit_axis, walk.step_dir[exit_axis] > 0), lowest, highest)
                                       : field_at(f, L, lowest, highest);
            // Monotone pieces: cut [0, L] at the turns of the cubic.
            vec2 turns = cubic_turns(f, L);
            float piece_end[3] = float[3](turns.x, turns.y, L);
            float piece_start = 0.0;
            for (int piece = 0; piece < 3 && !done; ++piece) {
                float r = piece_end[piece];
                if (r <= piece_start) continue;
                // An entry pending since the last piece had length if this piece ends inside; else the
                // field fell straight back (a touch) and nothing happened. Pending entries all sit where
                // this piece starts, before any crossing in it.
                for (int s = 0; s < ISO_COUNT && !done && pending != 0u; ++s) {
                    if ((pending & (1u << s)) == 0u) continue;
                    pending &= ~(1u << s);
                    inside[s] = (r == L ? leaving : field_at(f, r, lowest, highest)) >= iso.surface[s].x;
                    if (inside[s]) composite_hit(s, pending_t[s], pending_n[s], ray.dir);
                }
                // Crossings in (piece_start, r], one per surface at most (the piece is monotone), taken in
                // ray order by repeatedly choosing the nearest.
                float hit_s[VC_MAX_ISOSURFACES];
                bool crossed[VC_MAX_ISOSURFACES];
                float start_value = field_at(f, piece_start, lowest, highest);
                float end_value = r == L ? leaving : field_at(f, r, lowest, highest);
                for (int s = 0; s < ISO_COUNT; ++s) {
                    float value = iso.surface[s].x;
                    bool side = end_value >= value;
                    crossed[s] = side != inside[s];
                    hit_s[s] = r;
                    if (crossed[s]) {
                        float lo = piece_start, hi = r;
                        for (int b = 0; b < kBisections; ++b) {
                            float mid = 0.5 * (lo + hi);
                            if ((cubic_at(f, mid) >= value) == side) hi = mid; else lo = mid;
                        }
                        hit_s[s] = hi;
                        inside[s] = side;
                        // Reaching the value only at the piece's end, from below: inside at a point so far.
                        if (side && end_value == value && start_value < value) {
                            crossed[s] = false;
                            pending |= 1u << s;
                            pending_t[s] = t_in + r - ray.t_min;
                            pending_n[s] = hit_normal(k, a + r * d, ray.dir);
                        }
                    }
                }
                for (int picked = 0; picked < ISO_COUNT && !done; ++picked) {
                    int best = -1;
                    for (int s = 0; s < ISO_COUNT; ++s)
                        if (crossed[s] && (best < 0 || hit_s[s] < hit_s[best])) best = s;
                    if (best < 0) break;
                    crossed[best] = false;
                    composite_hit(best, t_in + hit_s[best] - ray.t_min, hit_normal(k, a + hit_s[best] * d, ray.dir), ray.dir);
                }
                piece_start = max(piece_start, r);
            }
            carried_corners_advanced(corners, cell_advance(walk), walk.step_dir);
            t_in = t_out;
        }
    }
    count_samples(taken);
    output_pixels[grid_index()] =
        vec4(radiance + transmittance * p.background.rgb, 1.0 - transmittance + transmittance * p.background.a);
    if (AOV_DEPTH || AOV_VALUE)
        aov_pixels[grid_index()] = vec4(depth, 0.0, first_value, 0.0);
    if (AOV_NORMAL) normal_pixels[grid_index()] = vec4(first_normal, 0.0);
}
