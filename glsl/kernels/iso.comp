#version 450
// Isosurfaces with exact hits. The ray walks the cells between voxel centres (3-D DDA, including the
// half-voxel clamp margin at the faces); in each cell the trilinear field along the ray is a cubic in
// the ray parameter, built from the cell's 8 corners. The cubic is cut at its extrema into monotone
// pieces, so every crossing of every isovalue is found, even two in one cell (a shell thinner than a
// voxel), and refined by bisection far below the contract's 1e-3 voxel. A hit is a change of side
// (value >= isovalue or not) along the ray: the box faces are not part of the surface. Hits composite
// front to back in ray order until the first opaque one.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;
layout(constant_id = VC_SPEC_EARLY_TERMINATION) const bool EARLY_TERMINATION = true;
layout(constant_id = VC_SPEC_ISO_COUNT) const int ISO_COUNT = 1;
layout(constant_id = VC_SPEC_PHONG) const bool PHONG = true;
layout(constant_id = VC_SPEC_AOV_DEPTH) const bool AOV_DEPTH = false;
layout(constant_id = VC_SPEC_AOV_VALUE) const bool AOV_VALUE = false;
layout(constant_id = VC_SPEC_AOV_NORMAL) const bool AOV_NORMAL = false;
layout(constant_id = VC_SPEC_SKIP_EMPTY) const bool SKIP_EMPTY = false;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_OUTPUT, rgba32f) uniform writeonly image2D output_image;
layout(binding = VC_BINDING_AOV, rgba32f) uniform writeonly image2D aov_image;
layout(binding = VC_BINDING_AOV_NORMAL, rgba32f) uniform writeonly image2D normal_image;
layout(std430, binding = VC_BINDING_BRICK_RANGE) readonly buffer BrickRange { vec2 brick_range[]; };

#include "lib/cells.glsl"
#include "lib/bricks.glsl"
#include "lib/counters.glsl"

const int kBisections = 24;   // a cell piece / 2^24: ~6e-8 voxel

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy * p.image.z + p.image.w;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);

    vec3 radiance = vec3(0.0);
    float transmittance = 1.0;
    float depth = uintBitsToFloat(0x7f800000u);
    vec3 first_normal = vec3(0.0);
    float first_value = uintBitsToFloat(0x7fc00000u);
    uint taken = 0u;

    float t0, t1;
    if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, t0, t1)) {
        CellWalk walk = cell_walk_start(ray.origin, ray.dir, p.box_min.xyz, t0, t1);
        bool inside[VC_MAX_ISOSURFACES];
        bool started = false;
        bool done = false;
        float t_in = t0;
        int max_cells = iso.dims.x + iso.dims.y + iso.dims.z + 3;
        for (int n = 0; n < max_cells && !done && t_in < t1; ++n) {
            float t_out = cell_exit(walk, t1);
            // A brick wholly on the side the ray is on holds no crossable cell: walk through it without
            // fetching corners. (Only once the sides are known, from the first cell; a brick found
            // crossable stays so even after a hit flips a side, which only costs the fetches.)
            if (SKIP_EMPTY && started) {
                ivec3 brick = brick_of_cell(walk.cell);
                vec2 range = brick_range[brick_index(brick)];
                bool uncrossable_brick = true;
                for (int s = 0; s < ISO_COUNT; ++s)
                    uncrossable_brick = uncrossable_brick &&
                                        (inside[s] ? range.x >= iso.surface[s].x : range.y < iso.surface[s].x);
                if (uncrossable_brick) {
                    t_in = cell_walk_leave_brick(walk, brick, t_in);
                    continue;
                }
            }
            float L = max(t_out - t_in, 0.0);
            ++taken;
            Corners k = cell_corners(walk.cell);
            vec3 a = walk.g0 + t_in * walk.gd - vec3(walk.cell);
            vec3 d = walk.gd;
            vec4 f = cell_cubic(k, a, d);
            if (!started) {
                for (int s = 0; s < ISO_COUNT; ++s) inside[s] = f.x >= iso.surface[s].x;
                started = true;
            }
            // The trilinear field stays within its corners' range: a cell wholly on the side the ray is
            // already on cannot be crossed, so most cells end here.
            float lowest = min(min(min(k.v000, k.v100), min(k.v010, k.v110)), min(min(k.v001, k.v101), min(k.v011, k.v111)));
            float highest = max(max(max(k.v000, k.v100), max(k.v010, k.v110)), max(max(k.v001, k.v101), max(k.v011, k.v111)));
            bool crossable = false;
            for (int s = 0; s < ISO_COUNT; ++s)
                crossable = crossable || (inside[s] ? lowest < iso.surface[s].x : highest >= iso.surface[s].x);
            if (!crossable) {
                cell_advance(walk);
                t_in = t_out;
                continue;
            }
            // Monotone pieces: cut [0, L] at the turns of the cubic.
            vec2 turns = cubic_turns(f, L);
            float piece_end[3] = float[3](turns.x, turns.y, L);
            float piece_start = 0.0;
            for (int piece = 0; piece < 3 && !done; ++piece) {
                float r = piece_end[piece];
                if (r <= piece_start && piece < 2) continue;
                // Crossings in (piece_start, r], one per surface at most (the piece is monotone), taken in
                // ray order by repeatedly choosing the nearest.
                float hit_s[VC_MAX_ISOSURFACES];
                bool pending[VC_MAX_ISOSURFACES];
                for (int s = 0; s < ISO_COUNT; ++s) {
                    bool side = cubic_at(f, r) >= iso.surface[s].x;
                    pending[s] = side != inside[s];
                    hit_s[s] = r;
                    if (pending[s]) {
                        float lo = piece_start, hi = r;
                        for (int b = 0; b < kBisections; ++b) {
                            float mid = 0.5 * (lo + hi);
                            if ((cubic_at(f, mid) >= iso.surface[s].x) == side) hi = mid; else lo = mid;
                        }
                        hit_s[s] = hi;
                        inside[s] = side;
                    }
                }
                for (int picked = 0; picked < ISO_COUNT && !done; ++picked) {
                    int best = -1;
                    for (int s = 0; s < ISO_COUNT; ++s)
                        if (pending[s] && (best < 0 || hit_s[s] < hit_s[best])) best = s;
                    if (best < 0) break;
                    pending[best] = false;
                    // Normal: the gradient of the trilinear field at the hit, facing the ray origin.
                    vec3 x = clamp(a + hit_s[best] * d, 0.0, 1.0);
                    vec3 grad = vec3(
                        mix(mix(k.v100 - k.v000, k.v110 - k.v010, x.y), mix(k.v101 - k.v001, k.v111 - k.v011, x.y), x.z),
                        mix(mix(k.v010 - k.v000, k.v110 - k.v100, x.x), mix(k.v011 - k.v001, k.v111 - k.v101, x.x), x.z),
                        mix(mix(k.v001 - k.v000, k.v101 - k.v100, x.x), mix(k.v011 - k.v010, k.v111 - k.v110, x.x), x.y)) *
                        iso.grid.xyz;
                    float len = length(grad);
                    // A vanishing gradient (a flat saddle exactly at the isovalue) has no direction: face
                    // the viewer. 1e-20 is far below any gradient of data in float32 texels, far above 0.
                    vec3 n = len > 1e-20 ? grad / len : -ray.dir;
                    if (dot(n, ray.dir) > 0.0) n = -n;
                    vec3 color = iso.color[best].rgb;
                    if (PHONG) {
                        float ndl = abs(dot(n, -ray.dir));   // headlight: l = v = h = -dir
                        color = color * (iso.phong.x + iso.phong.y * ndl) + iso.phong.z * pow(ndl, iso.phong.w);
                    }
                    float opacity = iso.surface[best].y;
                    if (isinf(depth)) {
                        depth = t_in + hit_s[best];
                        first_normal = n;
                        first_value = iso.surface[best].z;
                    }
                    radiance += transmittance * opacity * color;
                    transmittance *= 1.0 - opacity;
                    done = transmittance <= 0.0 || (EARLY_TERMINATION && transmittance < p.march.y);
                }
                piece_start = max(piece_start, r);
            }
            cell_advance(walk);
            t_in = t_out;
        }
    }
    count_samples(taken);
    imageStore(output_image, ivec2(gl_GlobalInvocationID.xy),
               vec4(radiance + transmittance * p.background.rgb, 1.0 - transmittance + transmittance * p.background.a));
    if (AOV_DEPTH || AOV_VALUE)
        imageStore(aov_image, ivec2(gl_GlobalInvocationID.xy), vec4(depth, 0.0, first_value, 0.0));
    if (AOV_NORMAL) imageStore(normal_image, ivec2(gl_GlobalInvocationID.xy), vec4(first_normal, 0.0));
}
