// Where a volume position lies in the volume texture. Normally the texture is the volume. With SPLIT,
// the volume was longer than a 3-D image may be along SPLIT_AXIS and the texture holds it in CHUNKS
// chunks of CHUNK voxels, side by side along STACK_AXIS, each with a one-texel apron on both sides along
// both axes (render/gpu_volume.h, TextureLayout). A sample is read from the chunk that holds the lower
// corner of its trilinear footprint; the apron holds the upper one, so the filter blends the same
// voxels it would in one image. (Within one image the texture unit's clamp is what holds beyond the faces;
// here positions are clamped to the outer voxel centres, which gives the same field.)
// Needs, declared before inclusion: sampler3D volume_texture.
#ifndef VOLCAST_ATLAS_GLSL
#define VOLCAST_ATLAS_GLSL

layout(constant_id = VC_SPEC_SPLIT) const bool SPLIT = false;
layout(constant_id = VC_SPEC_SPLIT_AXIS) const int SPLIT_AXIS = 0;
layout(constant_id = VC_SPEC_STACK_AXIS) const int STACK_AXIS = 1;
layout(constant_id = VC_SPEC_CHUNK) const int CHUNK = 1;
layout(constant_id = VC_SPEC_CHUNKS) const int CHUNKS = 1;

// The texture coordinate of volume texture coordinate tc ([0, 1] over the volume of `dims` voxels).
vec3 image_coordinate(vec3 tc, vec3 dims) {
    if (!SPLIT) return tc;
    // Beyond the outer voxel centres the clamp-to-edge field is the face's value: clamped to them, a
    // position outside the box (a gradient's neighbour sample) cannot reach into the next chunk's texels.
    vec3 u = clamp(tc * dims, vec3(0.5), dims - 0.5);
    int lower = int(floor(u[SPLIT_AXIS] - 0.5));  // the footprint's lower voxel along the split
    int c = clamp(lower < 0 ? 0 : lower / CHUNK, 0, CHUNKS - 1);
    u[SPLIT_AXIS] += 1.0 - float(c * CHUNK);
    u[STACK_AXIS] += 1.0 + float(c) * (dims[STACK_AXIS] + 2.0);
    return u / vec3(textureSize(volume_texture, 0));
}

// The texel that holds voxel v (within the volume of `dims` voxels).
ivec3 image_texel(ivec3 v, ivec3 dims) {
    if (!SPLIT) return v;
    int c = min(v[SPLIT_AXIS] / CHUNK, CHUNKS - 1);
    v[SPLIT_AXIS] += 1 - c * CHUNK;
    v[STACK_AXIS] += 1 + c * (dims[STACK_AXIS] + 2);
    return v;
}

#endif
