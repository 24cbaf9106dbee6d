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

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_OUTPUT, rgba32f) uniform writeonly image2D output_image;
layout(binding = VC_BINDING_AOV, rgba32f) uniform writeonly image2D aov_image;
layout(binding = VC_BINDING_AOV_NORMAL, rgba32f) uniform writeonly image2D normal_image;

const int kBisections = 24;   // a cell piece / 2^24: ~6e-8 voxel

float corner(ivec3 c) { return texelFetch(volume_texture, clamp(c, ivec3(0), iso.dims.xyz - 1), 0).r; }

float cubic(vec4 c, float s) { return fma(fma(fma(c.w, s, c.z), s, c.y), s, c.x); }

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy * p.image.z + p.image.w;
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);

    vec3 radiance = vec3(0.0);
    float transmittance = 1.0;
    float depth = uintBitsToFloat(0x7f800000u);
    vec3 first_normal = vec3(0.0);
    float first_value = uintBitsToFloat(0x7fc00000u);

    float t0, t1;
    if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, t0, t1)) {
        // Voxel-centre grid: voxel (i, j, k) sits at g = (i, j, k).
        vec3 g0 = (ray.origin - p.box_min.xyz) * iso.grid.xyz - 0.5;
        vec3 gd = ray.dir * iso.grid.xyz;
        ivec3 cell = clamp(ivec3(floor(g0 + (t0 + 1e-6 * (t1 - t0)) * gd)), ivec3(-1), iso.dims.xyz - 1);
        ivec3 step_dir = ivec3(sign(gd));
        vec3 t_next, t_delta;
        for (int a = 0; a < 3; ++a) {
            if (gd[a] == 0.0) {
                t_next[a] = uintBitsToFloat(0x7f800000u);
                t_delta[a] = t_next[a];
            } else {
                t_next[a] = (float(cell[a] + (gd[a] > 0.0 ? 1 : 0)) - g0[a]) / gd[a];
                t_delta[a] = abs(1.0 / gd[a]);
            }
        }
        bool inside[VC_MAX_ISOSURFACES];
        bool started = false;
        bool done = false;
        float t_in = t0;
        int max_cells = iso.dims.x + iso.dims.y + iso.dims.z + 3;
        for (int n = 0; n < max_cells && !done && t_in < t1; ++n) {
            float t_out = min(min(t_next.x, t_next.y), min(t_next.z, t1));
            float L = max(t_out - t_in, 0.0);
            float v000 = corner(cell), v100 = corner(cell + ivec3(1, 0, 0));
            float v010 = corner(cell + ivec3(0, 1, 0)), v110 = corner(cell + ivec3(1, 1, 0));
            float v001 = corner(cell + ivec3(0, 0, 1)), v101 = corner(cell + ivec3(1, 0, 1));
            float v011 = corner(cell + ivec3(0, 1, 1)), v111 = corner(cell + ivec3(1, 1, 1));
            // Local position in the cell: x(s) = a + s d, s in [0, L]. Interpolate along x (linear in s),
            // then y (quadratic), then z (cubic).
            vec3 a = g0 + t_in * gd - vec3(cell);
            vec3 d = gd;
            vec2 e00 = vec2(mix(v000, v100, a.x), (v100 - v000) * d.x);
            vec2 e10 = vec2(mix(v010, v110, a.x), (v110 - v010) * d.x);
            vec2 e01 = vec2(mix(v001, v101, a.x), (v101 - v001) * d.x);
            vec2 e11 = vec2(mix(v011, v111, a.x), (v111 - v011) * d.x);
            vec2 p0 = e10 - e00, p1 = e11 - e01;
            vec3 g_0 = vec3(e00.x + p0.x * a.y, e00.y + p0.x * d.y + p0.y * a.y, p0.y * d.y);
            vec3 g_1 = vec3(e01.x + p1.x * a.y, e01.y + p1.x * d.y + p1.y * a.y, p1.y * d.y);
            vec3 D = g_1 - g_0;
            vec4 f = vec4(g_0.x + D.x * a.z, g_0.y + D.y * a.z + D.x * d.z, g_0.z + D.z * a.z + D.y * d.z, D.z * d.z);
            if (!started) {
                for (int s = 0; s < ISO_COUNT; ++s) inside[s] = f.x >= iso.surface[s].x;
                started = true;
            }
            // Monotone pieces: cut [0, L] at the roots of f' = 3 f.w s^2 + 2 f.z s + f.y.
            float cut0 = L, cut1 = L;
            float qa = 3.0 * f.w, qb = 2.0 * f.z, qc = f.y;
            if (abs(qa) > 1e-12 * (abs(qb) + abs(qc))) {
                float disc = qb * qb - 4.0 * qa * qc;
                if (disc > 0.0) {
                    float root = sqrt(disc);
                    float r0 = (-qb - root) / (2.0 * qa), r1 = (-qb + root) / (2.0 * qa);
                    cut0 = clamp(min(r0, r1), 0.0, L);
                    cut1 = clamp(max(r0, r1), 0.0, L);
                }
            } else if (qb != 0.0) {
                cut0 = clamp(-qc / qb, 0.0, L);
            }
            float piece_end[3] = float[3](cut0, cut1, L);
            float piece_start = 0.0;
            for (int k = 0; k < 3 && !done; ++k) {
                float r = piece_end[k];
                if (r <= piece_start && k < 2) continue;
                // Crossings in (piece_start, r], one per surface at most (the piece is monotone), taken in
                // ray order by repeatedly choosing the nearest.
                float hit_s[VC_MAX_ISOSURFACES];
                bool pending[VC_MAX_ISOSURFACES];
                for (int s = 0; s < ISO_COUNT; ++s) {
                    bool side = cubic(f, r) >= iso.surface[s].x;
                    pending[s] = side != inside[s];
                    hit_s[s] = r;
                    if (pending[s]) {
                        float lo = piece_start, hi = r;
                        for (int b = 0; b < kBisections; ++b) {
                            float mid = 0.5 * (lo + hi);
                            if ((cubic(f, mid) >= iso.surface[s].x) == side) hi = mid; else lo = mid;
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
                        mix(mix(v100 - v000, v110 - v010, x.y), mix(v101 - v001, v111 - v011, x.y), x.z),
                        mix(mix(v010 - v000, v110 - v100, x.x), mix(v011 - v001, v111 - v101, x.x), x.z),
                        mix(mix(v001 - v000, v101 - v100, x.x), mix(v011 - v010, v111 - v110, x.x), x.y)) *
                        iso.grid.xyz;
                    float len = length(grad);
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
            // Next cell: across the nearest of the three planes.
            if (t_next.x <= t_next.y && t_next.x <= t_next.z) {
                cell.x += step_dir.x; t_next.x += t_delta.x;
            } else if (t_next.y <= t_next.z) {
                cell.y += step_dir.y; t_next.y += t_delta.y;
            } else {
                cell.z += step_dir.z; t_next.z += t_delta.z;
            }
            t_in = t_out;
        }
    }
    imageStore(output_image, ivec2(gl_GlobalInvocationID.xy),
               vec4(radiance + transmittance * p.background.rgb, 1.0 - transmittance + transmittance * p.background.a));
    if (AOV_DEPTH || AOV_VALUE)
        imageStore(aov_image, ivec2(gl_GlobalInvocationID.xy), vec4(depth, 0.0, first_value, 0.0));
    if (AOV_NORMAL) imageStore(normal_image, ivec2(gl_GlobalInvocationID.xy), vec4(first_normal, 0.0));
}
