#version 450
// Direct volume rendering: the emission-absorption integral along each pixel's chord through the box.
// Midpoint quadrature: the chord is cut into steps of length h (the last one shorter, ending exactly at
// the box exit); each step is classified once at its centre and integrated exactly as a homogeneous
// segment: it transmits f = exp(-kappa h) and emits rgb (1 - f). Exact for a homogeneous medium
// (I = rgb (1 - exp(-kappa L))) and second order in h otherwise. Per sample: one volume fetch, one
// table lookup, a handful of multiply-adds.
//
// With SKIP_EMPTY, the steps centred in bricks the occupancy grid marks empty are not taken at the ends
// of the chord: every one of them would have read an exactly transparent table entry (0, 0, 0, 0), so
// the image is bit for bit the one without skipping (src/render/occupancy.h).
//
// With ADAPTIVE_STEPS the step grows where the transmittance has fallen (step_multiple below); the base
// grid's positions stay, so the steps before the first coarse one are the uniform march's, bit for bit.
//
// With PHONG, each step's emission is lit at its sample point (docs/scene-format.md, "Lighting"), the
// normal from central differences of the field; a step that absorbs nothing is not lit, so air costs
// nothing more.
#extension GL_GOOGLE_include_directive : require

#include "shared/layout.h"
#include "lib/camera.glsl"
#include "lib/box.glsl"

layout(local_size_x_id = VC_SPEC_LOCAL_SIZE_X, local_size_y_id = VC_SPEC_LOCAL_SIZE_Y) in;
layout(constant_id = VC_SPEC_ORTHOGRAPHIC) const bool ORTHOGRAPHIC = false;
layout(constant_id = VC_SPEC_EARLY_TERMINATION) const bool EARLY_TERMINATION = true;
layout(constant_id = VC_SPEC_AOV_DEPTH) const bool AOV_DEPTH = false;
layout(constant_id = VC_SPEC_AOV_TRANSMITTANCE) const bool AOV_TRANSMITTANCE = false;
layout(constant_id = VC_SPEC_SKIP_EMPTY) const bool SKIP_EMPTY = false;
layout(constant_id = VC_SPEC_PHONG) const bool PHONG = false;
layout(constant_id = VC_SPEC_DIRECTIONAL_LIGHT) const bool DIRECTIONAL_LIGHT = false;
layout(constant_id = VC_SPEC_PREINTEGRATED) const bool PREINTEGRATED = false;
layout(constant_id = VC_SPEC_JITTER) const bool JITTER = false;
layout(constant_id = VC_SPEC_EXACT_RECONSTRUCTION) const bool EXACT_RECONSTRUCTION = false;
layout(constant_id = VC_SPEC_SHAPES) const int SHAPES = 0;
layout(constant_id = VC_SPEC_TF_IMAGE) const bool TF_IMAGE = false;
layout(constant_id = VC_SPEC_CROP) const bool CROP = false;
layout(constant_id = VC_SPEC_CLIP_PLANES) const int CLIP_PLANES = 0;
layout(constant_id = VC_SPEC_GRADIENT_TEXTURE) const bool GRADIENT_TEXTURE = false;
layout(constant_id = VC_SPEC_ADAPTIVE_STEPS) const bool ADAPTIVE_STEPS = false;

layout(std140, binding = VC_BINDING_PARAMS) uniform Params { MarchParams p; };
#include "lib/output.glsl"
layout(binding = VC_BINDING_TF_TABLE) uniform samplerBuffer tf_table;
layout(binding = VC_BINDING_OCCUPANCY) uniform usamplerBuffer occupied;
layout(binding = VC_BINDING_VOLUME) uniform sampler3D volume_texture;
layout(binding = VC_BINDING_GRADIENT) uniform sampler3D gradient_texture;
layout(std140, binding = VC_BINDING_ISO) uniform Iso { IsoParams iso; };

#include "lib/classify.glsl"
#include "lib/counters.glsl"
#include "lib/brick_grid.glsl"
#include "lib/shading.glsl"
#include "lib/clip.glsl"
#include "lib/field.glsl"
#include "lib/nan_cells.glsl"
#include "lib/probe_pixel.glsl"

// The contract's gradient (per world length): central differences of the reconstructed field one voxel
// apart along each axis, the texture's clamp-to-edge holding outside the box. Along an axis the trilinear
// field is linear between voxel centres, so this is the trilinear blend of the voxels' own central
// differences: continuous, where the field's exact gradient jumps at every cell face (which shows as
// facets, stripes along the voxel planes, on lit skin).
//
// With GRADIENT_TEXTURE that blend is one fetch of a texture of the voxels' central differences, padded
// by one texel on every side so that it holds in the outer half-voxel shell too (render/gpu_volume.h):
// the same to float rounding everywhere, with no branch.
vec3 central_gradient(vec3 tc) {
    if (GRADIENT_TEXTURE) {
        vec3 padded = (tc * p.texels.xyz + 1.0) / (p.texels.xyz + 2.0);
        return textureLod(gradient_texture, padded, 0.0).xyz * (0.5 * iso.grid.xyz);
    }
    // An axis at a time in a loop, for the reason field_sample gives.
    vec3 d = 1.0 / p.texels.xyz, difference;
    for (int a = 0; a < 3; ++a) {
        vec3 offset = mix(vec3(0.0), d, equal(ivec3(a), ivec3(0, 1, 2)));
        difference[a] = field_sample(tc + offset) - field_sample(tc - offset);
    }
    return difference * (0.5 * iso.grid.xyz);
}

// A step's emission lit with gradient grad: rgb (1 - s + s (ka + kd |n.l|)) + s ks |n.h|^shininess times
// the step's opacity, where s = smoothstep(0, threshold, |gradient|) fades the lighting in over the
// gradients too small to have a meaningful direction (0 where the field is flat: no NaN).
vec4 lit_with(vec4 step, vec3 grad, vec3 dir) {
    float opacity = step_opacity(step.w);
    if (!(opacity > 0.0)) return step;
    float largest = max(max(abs(grad.x), abs(grad.y)), abs(grad.z));
    if (!(largest > 0.0)) return step;
    vec3 scaled = grad / largest;   // no square under- or overflows
    float scaled_length = length(scaled);
    float x = clamp(largest * scaled_length * iso.shading.x, 0.0, 1.0);
    float fade = x * x * (3.0 - 2.0 * x);
    Reflection r = blinn_phong(scaled / scaled_length, dir);
    return vec4(step.rgb * (1.0 + fade * (r.diffuse - 1.0)) + (fade * r.specular * opacity), step.w);
}

// The same at texture coordinate tc; a step that absorbs nothing is not lit (and fetches nothing more).
vec4 lit_step(vec4 step, vec3 tc, vec3 dir) {
    // An if, not a ?: select: the select would fetch the gradient of every sample, air included.
    if (!(step_opacity(step.w) > 0.0)) return step;
    return lit_with(step, central_gradient(tc), dir);
}

// The 2-D TF (docs/scene-format.md): shape k's alpha at a texel value and a gradient magnitude (texel
// units per world length).
float shape_alpha(int k, float texel, float g) {
    vec4 v = iso.shape_value[k], gr = iso.shape_gradient[k];
    if (v.w == 0.0) return texel >= v.x && texel <= v.y && g >= gr.x && g <= gr.y ? iso.shape_color[k].w : 0.0;
    float dv = (texel - v.x) * v.y, dg = (g - gr.x) * gr.y;
    return abs(dv) <= 6.0 && abs(dg) <= 6.0 ? iso.shape_color[k].w * exp(-0.5 * (dv * dv + dg * dg)) : 0.0;
}

// The step of a medium whose log(1 - alpha) is log_keep and colour rgb, 2^level base steps long, in
// classify_step's form: alpha held to 1 - 1e-6 like the 1-D TF's.
vec4 step_of(float log_keep, vec3 rgb, int level) {
    float tau = -max(log_keep, -13.815510557964274) * iso.shading.y * march_h * float(1 << level);   // ln(1e-6)
    float opacity = one_minus_exp(-tau);
    return vec4(rgb * opacity, opacity <= 0.5 ? opacity : -exp(-tau));
}

float gradient_magnitude(vec3 grad) {
    float largest = max(max(abs(grad.x), abs(grad.y)), abs(grad.z));
    return largest > 0.0 ? largest * length(grad / largest) : 0.0;
}

// A 2-D TF picture at a texel value and gradient magnitude: bilinear between pixel centres, clamped at
// the edges; colour and alpha interpolated apart (straight alpha).
vec4 classify_image(float texel, vec3 grad, int level) {
    vec2 x = clamp(vec2(fma(texel, iso.image_value.x, iso.image_value.y),
                        fma(gradient_magnitude(grad), iso.image_gradient.x, iso.image_gradient.y)),
                   vec2(0.0), vec2(iso.image_value.z, iso.image_gradient.z));
    ivec2 i0 = ivec2(x);
    ivec2 i1 = min(i0 + 1, ivec2(int(iso.image_value.z), int(iso.image_gradient.z)));
    vec2 f = x - vec2(i0);
    int w = int(iso.image_value.w), b = table_base;
    vec4 c = mix(mix(texelFetch(tf_table, b + i0.y * w + i0.x), texelFetch(tf_table, b + i0.y * w + i1.x), f.x),
                 mix(texelFetch(tf_table, b + i1.y * w + i0.x), texelFetch(tf_table, b + i1.y * w + i1.x), f.x), f.y);
    return step_of(log_one_minus(c.a), c.rgb, level);
}

// One step of the 2-D TF, in classify_step's form: alpha 1 - prod(1 - a_k) (held to 1 - 1e-6, as the
// 1-D TF), summed as log transmittance so a thin medium keeps its opacity; colour the alpha-weighted mean.
vec4 classify_shapes(float texel, vec3 grad, int level) {
    float g = gradient_magnitude(grad);
    float log_keep = 0.0, total = 0.0;
    vec3 weighted = vec3(0.0);
    for (int k = 0; k < SHAPES; ++k) {
        float a = shape_alpha(k, texel, g);
        log_keep += log_one_minus(a);
        weighted += a * iso.shape_color[k].rgb;
        total += a;
    }
    return step_of(log_keep, total > 0.0 ? weighted / total : vec3(0.0), level);
}

// A post-classified step at its centre, 2^level base steps long, lit when the scene asks: the 1-D
// table, or the 2-D TF (which needs the gradient whether lit or not). `partial`, a constant at each call,
// shortens a base step to len. A centre in a cell without field (NAN_CELLS) emits and absorbs nothing.
vec4 centre_step(vec3 centre, vec3 dir, bool partial, float len, int level) {
    if (NAN_CELLS && nan_at(centre, p.texels.xyz)) return vec4(0.0);
    vec4 step;
    if (SHAPES > 0 || TF_IMAGE) {
        vec3 grad = central_gradient(centre);
        step = TF_IMAGE ? classify_image(field_sample(centre), grad, level)
                        : classify_shapes(field_sample(centre), grad, level);
        if (partial) step = shorten_step(step, len);
        if (PHONG) step = lit_with(step, grad, dir);
    } else {
        step = classify_step(field_sample(centre), level);
        if (partial) step = shorten_step(step, len);
        if (PHONG) step = lit_step(step, centre, dir);
    }
    return step;
}

// Z: where the accumulated opacity first reaches p.aov.x, as a distance along the ray from its start.
// Within the step that crosses it the medium is homogeneous: the opacity after s of the step is
// alpha_a + T_a (1 - (1 - a)^(s / h_step)), which gives the crossing in closed form.
float depth = uintBitsToFloat(0x7f800000u);   // +inf: not reached
void note_depth(float t_a, float h_step, float alpha_before, float t_before, float w) {
    float a = step_opacity(w);
    // a > 0: a transparent step never sets Z (and skipped steps, all transparent, must not move it).
    if (AOV_DEPTH && isinf(depth) && a > 0.0 && alpha_before + t_before * a >= p.aov.x) {
        float needed = (p.aov.x - alpha_before) / t_before;   // of the step's opacity, in (.., a]
        float s = clamp(log_one_minus(clamp(needed, 0.0, 1.0)) / step_log_transmittance(w), 0.0, 1.0);
        depth = t_a + s * h_step;
    }
}

// One step of the front-to-back composite.
vec3 radiance = vec3(0.0);
float alpha = 0.0;
float transmittance = 1.0;
void composite_step(vec4 step) {
    radiance += transmittance * step.rgb;
    alpha = fma(transmittance, step_opacity(step.w), alpha);
    transmittance *= step_transmittance(step.w);
}

// Empty-space skipping, at the ends of the chord only: the steps before the first occupied brick and
// after the last one are dropped, and those between are all taken. A check per step, or a loop per
// brick, cost lavapipe's 8-wide SIMD more in divergence than the skipped steps saved; the air in front
// of and behind a subject is where most empty steps are.
ivec3 brick_of_step(uint i, vec3 u_origin, vec3 u_dir, float t0) {
    vec3 u = u_origin + (t0 + (float(i) + 0.5) * march_h) * u_dir;
    return clamp_to_grid(ivec3(u) >> VC_BRICK_SHIFT);
}

// Where the ray u(t) = u_origin + t * u_dir enters (x) and leaves (y) the cube of bricks within r - 1 of
// `brick`; an axis the ray does not move along bounds nothing.
vec2 cube_span(ivec3 brick, uint r, vec3 u_origin, vec3 u_dir) {
    vec3 lo = vec3((brick - int(r - 1u)) * int(VC_BRICK_SIZE)), hi = vec3((brick + int(r)) * int(VC_BRICK_SIZE));
    vec3 ta = (lo - u_origin) / u_dir, tb = (hi - u_origin) / u_dir;
    vec3 t_near = mix(min(ta, tb), vec3(-1e30), equal(u_dir, vec3(0.0)));
    vec3 t_far = mix(max(ta, tb), vec3(1e30), equal(u_dir, vec3(0.0)));
    return vec2(max(max(t_near.x, t_near.y), t_near.z), min(min(t_far.x, t_far.y), t_far.z));
}

// Narrows the steps [first, end) to those from the first occupied brick to the last. Step j is centred
// at t0 + (j + 0.5) h. The grid holds, per brick, 0 where occupied, else r such that every brick within
// r - 1 of it is empty too (render/occupancy.h, empty_radii): a turn passes that whole cube.
void skip_empty_ends(vec3 tc_origin, vec3 tc_dir, float t0, inout uint first, inout uint end) {
    vec3 u_origin = tc_origin * p.texels.xyz;
    vec3 u_dir = tc_dir * p.texels.xyz;
    while (first < end) {
        ivec3 brick = brick_of_step(first, u_origin, u_dir, t0);
        uint r = texelFetch(occupied, occupancy_base + brick_index(brick)).r;
        if (r == 0u) break;
        // The first step centred past the cube's far side.
        float past = floor((cube_span(brick, r, u_origin, u_dir).y - t0) * march_inv_h - 0.5) + 1.0;
        first = max(first + 1u, uint(clamp(past, 0.0, float(end))));
    }
    while (end > first) {
        ivec3 brick = brick_of_step(end - 1u, u_origin, u_dir, t0);
        uint r = texelFetch(occupied, occupancy_base + brick_index(brick)).r;
        if (r == 0u) break;
        // One past the last step centred before the cube's near side.
        float before = ceil((cube_span(brick, r, u_origin, u_dir).x - t0) * march_inv_h - 0.5);
        end = min(end - 1u, uint(clamp(before, float(first), float(end))));
    }
}

// A step of length len < h from t_a (the lead step of a jittered ray, the last one of every ray): the
// full step's classification, its optical depth scaled exactly to the length, its emission by its opacity
// over the full step's (exact for a homogeneous step and for a thin one; for a pre-integrated line of
// values, the full step's colour weighting).
void partial_step(vec3 tc_origin, vec3 tc_dir, float t_a, float len, vec3 dir, float t_min) {
    vec3 centre = tc_origin + (t_a + 0.5 * len) * tc_dir;
    vec4 step;
    if (PREINTEGRATED) {
        step = shorten_step(preintegrated_step(field_sample(tc_origin + t_a * tc_dir),
                                               field_sample(tc_origin + (t_a + len) * tc_dir)),
                            len);
        if (PHONG) step = lit_step(step, centre, dir);
        if (NAN_CELLS && (nan_at(tc_origin + t_a * tc_dir, p.texels.xyz) ||
                          nan_at(tc_origin + (t_a + len) * tc_dir, p.texels.xyz)))
            step = vec4(0.0);
    } else {
        step = centre_step(centre, dir, true, len, 0);
    }
    note_depth(t_a - t_min, len, alpha, transmittance, step.w);
    composite_step(step);
}

// Adaptive steps: whatever a step gets wrong reaches the pixel weighted by the transmittance in front of
// it, so where that has fallen the step may grow. A midpoint step of length H errs by about H^3 and a
// chord of length L takes L / H of them, so a step of H at transmittance T costs T H^2 per unit length:
// for a given number of steps the error is least with H proportional to T^(-1/3), the step doubling each
// time T falls eightfold. Steps of 2, 4 and 8 base steps below T = 1/8, 1/64 and 1/512; a coarse step of
// m starts at a multiple of m (the base grid's positions stay) and ends by the last full step (never by
// the end skipping sets, so that skipping leaves every step as it was).
uint step_multiple(uint i, uint full_steps) {
    uint m = transmittance < 0.125 ? (transmittance < 0.015625 ? (transmittance < 0.001953125 ? 8u : 4u) : 2u) : 1u;
    if (i != 0u) m = min(m, i & (~i + 1u));   // the largest power of two dividing i
    return i + m <= full_steps ? m : 1u;
}

// The jittered fraction of a step, in [0, 1): a hash of the image pixel, the frame and the seed (the
// probe, which renders a subset of the pixels, gives each the frame's fraction). lowbias32 by Chris
// Wellons: full avalanche, so neighbouring pixels and seeds are uncorrelated.
uint lowbias32(uint x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}
float jitter_fraction(uvec2 pixel) {
    uint h = lowbias32(pixel.x + lowbias32(pixel.y + lowbias32(p.jitter.y + lowbias32(p.jitter.x))));
    return float(h >> 8) * (1.0 / 16777216.0);
}

void main() {
    // Its grid's pixel (lib/output.glsl); the contrast probe's search then picks its block's own.
    if (!place_invocation()) return;
    uvec2 pixel = grid_pixel();
    if (pixel.x >= p.image.x || pixel.y >= p.image.y) return;
    pixel = probe_pixel(pixel);

    Ray ray = camera_ray(pixel, p.image.xy, p.eye, p.right, p.true_up, p.forward, ORTHOGRAPHIC);
    // Front to back: the radiance and the opacity reached so far, and the transmittance that weighs the
    // next step. Opacity is summed from the steps' own opacities (alpha += T a), never taken as 1 - T:
    // a thin medium's 1 - T is below float's resolution at 1, its opacities are not.
    uint taken = 0u;

    float t0, t1;
    if (box_chord(ray.origin, ray.dir, p.box_min.xyz, p.box_max.xyz, ray.t_min, t0, t1) &&
        clip_chord(ray.origin, ray.dir, t0, t1)) {
        // March in texture space: tc(t) = tc_origin + t * tc_dir.
        vec3 tc_origin = (ray.origin - p.box_min.xyz) * p.inv_extent.xyz;
        vec3 tc_dir = ray.dir * p.inv_extent.xyz;
        float h = march_h;
        // Jittered, the full steps start a fraction of a step in, after a lead step of that length.
        float lead = JITTER ? min(jitter_fraction(pixel) * h, t1 - t0) : 0.0;
        if (JITTER && lead > 0.0) {
            ++taken;
            partial_step(tc_origin, tc_dir, t0, lead, ray.dir, ray.t_min);
        }
        float start = t0 + lead;   // where the full steps begin
        float chord = t1 - start;
        uint full_steps = uint(chord * march_inv_h);
        uint first = 0u, end = full_steps;
        if (SKIP_EMPTY) skip_empty_ends(tc_origin, tc_dir, start, first, end);
        if (EARLY_TERMINATION && transmittance < p.march.y) end = first;
        // Pre-integrated steps read the value at both ends (the back one carried to the next step),
        // post-classified ones at the centre.
        float front = PREINTEGRATED ? field_sample(tc_origin + (start + float(first) * h) * tc_dir)
                                    : 0.0;
        for (uint i = first; i < end;) {
            ++taken;
            uint m = ADAPTIVE_STEPS ? step_multiple(i, full_steps) : 1u;
            float t_a = start + float(i) * h;
            float h_i = ADAPTIVE_STEPS ? float(m) * h : h;
            vec3 centre = tc_origin + (t_a + 0.5 * h_i) * tc_dir;
            vec4 step;
            if (PREINTEGRATED) {
                float back = field_sample(tc_origin + (start + float(i + 1u) * h) * tc_dir);
                step = preintegrated_step(front, back);
                front = back;
                if (PHONG) step = lit_step(step, centre, ray.dir);
                // A step with an end in a cell without field emits and absorbs nothing.
                if (NAN_CELLS && (nan_at(tc_origin + t_a * tc_dir, p.texels.xyz) ||
                                  nan_at(tc_origin + (t_a + h) * tc_dir, p.texels.xyz)))
                    step = vec4(0.0);
            } else {
                step = centre_step(centre, ray.dir, false, h_i, ADAPTIVE_STEPS ? findLSB(m) : 0);
            }
            note_depth(t_a - ray.t_min, h_i, alpha, transmittance, step.w);
            composite_step(step);
            i += m;
            if (EARLY_TERMINATION && transmittance < p.march.y) break;
        }
        // The last, shorter step ends at the box exit.
        float rest = chord - float(full_steps) * h;
        if (rest > 0.0 && !(EARLY_TERMINATION && transmittance < p.march.y)) {
            ++taken;
            partial_step(tc_origin, tc_dir, start + float(full_steps) * h, rest, ray.dir, ray.t_min);
        }
    }
    count_samples(taken);
    output_pixels[grid_index()] =
        vec4(radiance + transmittance * p.background.rgb, alpha + transmittance * p.background.a);
    note_probe_pixel(pixel);
    // T: the product where it is small (its relative precision), 1 - alpha where it is near 1 (there the
    // product has rounded each (1 - a) to float, 1 - alpha keeps what float can hold).
    if (AOV_DEPTH || AOV_TRANSMITTANCE)
        aov_pixels[grid_index()] = vec4(depth, transmittance < 0.5 ? transmittance : 1.0 - alpha, 0.0, 0.0);
}
