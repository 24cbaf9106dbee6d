// The one description of what the host hands the kernels: binding ids, specialization-constant ids and
// the parameter block. Included by C++ (src/render) and by GLSL (glsl/kernels). Every member is a
// vec4/uvec4 so std140 and the C++ ABI agree without hidden padding; tests/unit/test_layout.cpp checks
// the offsets against the compiled SPIR-V. Layout only: no math lives here.
#ifndef VOLCAST_LAYOUT_H
#define VOLCAST_LAYOUT_H

// Descriptor bindings (set 0).
#define VC_BINDING_PARAMS 0     // uniform DvrParams
#define VC_BINDING_VOLUME 1     // sampler3D: the volume, one channel
#define VC_BINDING_TF_TABLE 2      // storage buffer vec4[]: (rgb, optical depth per world unit / ln 2)
#define VC_BINDING_OUTPUT 3        // image2D rgba32f: premultiplied RGBA
#define VC_BINDING_TF_SEGMENTS 4   // uniform TfSegments: the TF's linear pieces, for exact evaluation

// A TF with at most this many linear pieces is evaluated exactly in the kernel (cheap uniform data);
// a longer one is sampled into the table.
#define VC_MAX_TF_SEGMENTS 32

// Specialization constants: features a scene does not use are compiled out, never branched over.
#define VC_SPEC_LOCAL_SIZE_X 0
#define VC_SPEC_LOCAL_SIZE_Y 1
#define VC_SPEC_ORTHOGRAPHIC 2        // bool: orthographic instead of perspective rays
#define VC_SPEC_EARLY_TERMINATION 3   // bool: stop a ray once transmittance < march.y
#define VC_SPEC_TF_SEGMENTS 4         // int: n > 0 evaluates the TF from n pieces; 0 reads the table

#ifdef __cplusplus
#include <glm/vec4.hpp>
namespace volcast::gpu_layout {
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
#endif

struct DvrParams {
    vec4 eye;          // xyz: ray origin of a perspective camera (world)
    vec4 right;        // xyz: camera right; w: u scale (aspect * tan(fov_y/2), or aspect * ortho_height/2)
    vec4 true_up;      // xyz: camera up; w: v scale (tan(fov_y/2), or ortho_height/2)
    vec4 forward;      // xyz: view direction
    vec4 box_min;      // xyz: -extent/2 (world)
    vec4 box_max;      // xyz: +extent/2 (world)
    vec4 inv_extent;   // xyz: 1/extent, world offset from box_min -> texture coordinate
    vec4 classify;     // xy: texel -> fractional TF table index (x * texel + y); zw: texel -> data value
    vec4 background;   // premultiplied RGBA composited under the volume
    vec4 march;        // x: step (world units); y: early-termination transmittance; z: last table index;
                       // w: 1 / opacity_unit
    uvec4 image;       // xy: output width, height
};

// The TF as a sum of clamped ramps in texel space: rgba(texel) = base + sum_i clamp(texel * ramp[i].x +
// ramp[i].y, 0, 1) * delta[i], exactly the piecewise-linear TF with its end clamps.
struct TfSegments {
    vec4 base;                          // rgba of the first control point
    vec4 ramp[VC_MAX_TF_SEGMENTS];      // xy: texel -> position within piece i (0 at its start, 1 at its end)
    vec4 delta[VC_MAX_TF_SEGMENTS];     // rgba change over piece i
};

#ifdef __cplusplus
static_assert(sizeof(DvrParams) == 11 * 16, "DvrParams must stay a whole number of vec4s");
static_assert(sizeof(TfSegments) == (1 + 2 * VC_MAX_TF_SEGMENTS) * 16, "TfSegments must stay std140");
}  // namespace volcast::gpu_layout
#endif

#endif
