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
    // Exact whichever reconstruction the scene asks for: corner texels are blended as the eight fetches below.
    if (CORNERS_PER_TEXEL > 0) return corner_sample(tc, p.texels.xyz);
    if (!EXACT_RECONSTRUCTION) return volume_sample(tc, p.texels.xyz);
    vec3 g = tc * p.texels.xyz - 0.5;
    vec3 c = floor(g);
    vec3 f = g - c;
    ivec3 last = ivec3(p.texels.xyz) - 1;
    ivec3 a = clamp(ivec3(c), ivec3(0), last), b = clamp(ivec3(c) + 1, ivec3(0), last);
    // The corners in a loop, not eight calls: the driver inlines every call before it drops the paths
    // the specialization constants rule out, and eight copies of volume_voxel at each of the DVR
    // kernel's sample sites made its pipeline take a second to create on lavapipe (0.2 s so). Corner k
    // takes b along x, y, z where bit 0, 1, 2 of k is set.
    float v[8];
    for (int k = 0; k < 8; ++k)
        v[k] = volume_voxel(mix(a, b, notEqual(ivec3(k) & ivec3(1, 2, 4), ivec3(0))), last + 1);
    float v000 = v[0], v100 = v[1], v010 = v[2], v110 = v[3], v001 = v[4], v101 = v[5], v011 = v[6], v111 = v[7];
    // a + w (b - a): exact where the corners are equal.
    float y0 = fma(fma(v110 - v010, f.x, v010) - fma(v100 - v000, f.x, v000), f.y, fma(v100 - v000, f.x, v000));
    float y1 = fma(fma(v111 - v011, f.x, v011) - fma(v101 - v001, f.x, v001), f.y, fma(v101 - v001, f.x, v001));
    return fma(y1 - y0, f.z, y0);
}

#endif
