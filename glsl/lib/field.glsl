// The reconstructed field at a texture coordinate: trilinear between voxel centres, clamp-to-edge.
// "fast" is the texture unit's filter (lavapipe blends in float; many GPUs with 8-bit sub-texel
// weights, a 1/256-voxel staircase); "exact" (EXACT_RECONSTRUCTION) fetches the 8 texels and blends them
// with float weights on any device.
// Needs, declared before inclusion: MarchParams p (texels), sampler3D volume_texture and the constant
// EXACT_RECONSTRUCTION.
#ifndef VOLCAST_FIELD_GLSL
#define VOLCAST_FIELD_GLSL

#include "lib/atlas.glsl"

float field_sample(vec3 tc) {
    if (!EXACT_RECONSTRUCTION) return volume_sample(tc, p.texels.xyz);
    vec3 g = tc * p.texels.xyz - 0.5;
    vec3 c = floor(g);
    vec3 f = g - c;
    ivec3 last = ivec3(p.texels.xyz) - 1;
    ivec3 a = clamp(ivec3(c), ivec3(0), last), b = clamp(ivec3(c) + 1, ivec3(0), last);
    float v000 = volume_voxel(a, last + 1);
    float v100 = volume_voxel(ivec3(b.x, a.y, a.z), last + 1);
    float v010 = volume_voxel(ivec3(a.x, b.y, a.z), last + 1);
    float v110 = volume_voxel(ivec3(b.x, b.y, a.z), last + 1);
    float v001 = volume_voxel(ivec3(a.x, a.y, b.z), last + 1);
    float v101 = volume_voxel(ivec3(b.x, a.y, b.z), last + 1);
    float v011 = volume_voxel(ivec3(a.x, b.y, b.z), last + 1);
    float v111 = volume_voxel(b, last + 1);
    // a + w (b - a): exact where the corners are equal.
    float y0 = fma(fma(v110 - v010, f.x, v010) - fma(v100 - v000, f.x, v000), f.y, fma(v100 - v000, f.x, v000));
    float y1 = fma(fma(v111 - v011, f.x, v011) - fma(v101 - v001, f.x, v001), f.y, fma(v101 - v001, f.x, v001));
    return fma(y1 - y0, f.z, y0);
}

#endif
