// Where a volume position lies in the volume texture. Normally the texture is the volume. With SPLIT,
// the volume was longer than a 3-D image may be along one or two axes, and the texture holds it in
// chunks: CHUNKS_a of CHUNK_a voxels along each such axis a (1 along the others), side by side along
// STACK_AXIS in x-fastest chunk order, each with a one-texel apron on both sides along its split axes and
// the stacking axis (render/gpu_volume.h, TextureLayout). A sample is read from the chunk that holds the
// lower corner of its trilinear footprint; the apron holds the upper one, so the filter blends the same
// voxels it would in one image. (Within one image the texture unit's clamp is what holds beyond the faces;
// here positions are clamped to the outer voxel centres, which gives the same field.)
//
// With SPARSE, the texture is a sparse volume's brick atlas (render/gpu_volume.h, AtlasLayout): a cell of
// 8^3 grid positions (voxel v at grid position v + SHIFT) either has a slot of 9^3 texels, its voxels and
// the next cells' first ones toward +x, +y, +z, or reads as one constant, and so does every footprint
// starting in it (volume/volume.h, SparseBricks): a sample costs one table read and at most one fetch.
// Needs, declared before inclusion: sampler3D volume_texture.
#ifndef VOLCAST_ATLAS_GLSL
#define VOLCAST_ATLAS_GLSL

layout(constant_id = VC_SPEC_SPARSE) const bool SPARSE = false;
layout(constant_id = VC_SPEC_ATLAS_COLUMNS) const int ATLAS_COLUMNS = 1;
layout(constant_id = VC_SPEC_ATLAS_ROWS) const int ATLAS_ROWS = 1;
layout(constant_id = VC_SPEC_SPARSE_SHIFT_X) const int SPARSE_SHIFT_X = 0;
layout(constant_id = VC_SPEC_SPARSE_SHIFT_Y) const int SPARSE_SHIFT_Y = 0;
layout(constant_id = VC_SPEC_SPARSE_SHIFT_Z) const int SPARSE_SHIFT_Z = 0;
layout(binding = VC_BINDING_BRICK_TABLE) uniform usamplerBuffer brick_table;
// Texels in the volume's own width (8 or 16 bits, UNORM): code * NATIVE_SCALE, rounded, plus NATIVE_LOWEST
// is the stored integer exactly. The host compiles such volumes with exact reconstruction, so they are
// read by texel only.
layout(constant_id = VC_SPEC_NATIVE_SCALE) const float NATIVE_SCALE = 0.0;
layout(constant_id = VC_SPEC_NATIVE_LOWEST) const float NATIVE_LOWEST = 0.0;

const int kAtlasSlot = 9;

// With VOXEL_BUFFER the volume's float32 texels are a texel buffer, x fastest, read by index (the cell
// walks of iso, mip and minip, which never filter): on a CPU device (lavapipe) a texel-buffer fetch costs
// less than a fetch from the 3-D texture through its sampler, and far less than a storage-buffer load,
// which lavapipe makes one lane at a time. The texture is then a placeholder nothing reads.
layout(constant_id = VC_SPEC_VOXEL_BUFFER) const bool VOXEL_BUFFER = false;
layout(binding = VC_BINDING_VOXELS) uniform samplerBuffer voxel_texels;
// With CORNERS_PER_TEXEL (and VOXEL_BUFFER) that buffer holds corner texels instead (render/gpu_volume.h):
// an 8-bit volume's quads, texel (x, y, z) being voxels (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1) of
// plane z as RGBA8 codes (4), or a 16-bit volume's pairs, voxels x and x + 1 of row (y, z) as RG16 (2),
// clamped: a cell's corners are two or four fetches, each one gather per group of lanes on a CPU device,
// where a float32 texel's trilinear filter makes eight.
layout(constant_id = VC_SPEC_CORNERS_PER_TEXEL) const int CORNERS_PER_TEXEL = 0;

layout(constant_id = VC_SPEC_SPLIT) const bool SPLIT = false;
layout(constant_id = VC_SPEC_STACK_AXIS) const int STACK_AXIS = 1;
layout(constant_id = VC_SPEC_CHUNK_X) const int CHUNK_X = 1;
layout(constant_id = VC_SPEC_CHUNK_Y) const int CHUNK_Y = 1;
layout(constant_id = VC_SPEC_CHUNK_Z) const int CHUNK_Z = 1;
layout(constant_id = VC_SPEC_CHUNKS_X) const int CHUNKS_X = 1;
layout(constant_id = VC_SPEC_CHUNKS_Y) const int CHUNKS_Y = 1;
layout(constant_id = VC_SPEC_CHUNKS_Z) const int CHUNKS_Z = 1;

// The texture coordinate of volume texture coordinate tc ([0, 1] over the volume of `dims` voxels).
vec3 image_coordinate(vec3 tc, vec3 dims) {
    if (!SPLIT) return tc;
    // Beyond the outer voxel centres the clamp-to-edge field is the face's value: clamped to them, a
    // position outside the box (a gradient's neighbour sample) cannot reach into the next chunk's texels.
    vec3 u = clamp(tc * dims, vec3(0.5), dims - 0.5);
    const ivec3 chunk = ivec3(CHUNK_X, CHUNK_Y, CHUNK_Z), chunks = ivec3(CHUNKS_X, CHUNKS_Y, CHUNKS_Z);
    int index = 0, stride = 1;   // the chunk's place along the stacking axis
    for (int a = 0; a < 3; ++a) {
        if (chunks[a] == 1) continue;   // not split: no apron along it
        int lower = int(floor(u[a] - 0.5));  // the footprint's lower voxel along the split
        int c = clamp(lower < 0 ? 0 : lower / chunk[a], 0, chunks[a] - 1);
        u[a] += 1.0 - float(c * chunk[a]);
        index += c * stride;
        stride *= chunks[a];
    }
    u[STACK_AXIS] += 1.0 + float(index) * (dims[STACK_AXIS] + 2.0);
    return u / vec3(textureSize(volume_texture, 0));
}

// The texel that holds voxel v (within the volume of `dims` voxels).
ivec3 image_texel(ivec3 v, ivec3 dims) {
    if (!SPLIT) return v;
    const ivec3 chunk = ivec3(CHUNK_X, CHUNK_Y, CHUNK_Z), chunks = ivec3(CHUNKS_X, CHUNKS_Y, CHUNKS_Z);
    int index = 0, stride = 1;
    for (int a = 0; a < 3; ++a) {
        if (chunks[a] == 1) continue;
        int c = min(v[a] / chunk[a], chunks[a] - 1);
        v[a] += 1 - c * chunk[a];
        index += c * stride;
        stride *= chunks[a];
    }
    v[STACK_AXIS] += 1 + index * (dims[STACK_AXIS] + 2);
    return v;
}

ivec3 sparse_shift() { return ivec3(SPARSE_SHIFT_X, SPARSE_SHIFT_Y, SPARSE_SHIFT_Z); }

// The table entry of the cell holding grid position g, in a volume of `dims` voxels.
uvec2 sparse_cell(ivec3 g, ivec3 dims) {
    ivec3 grid = (dims + sparse_shift() + 7) >> 3;
    ivec3 cell = g >> 3;
    return texelFetch(brick_table, cell.x + grid.x * (cell.y + grid.y * cell.z)).xy;
}

// The first texel of atlas slot `slot`.
ivec3 slot_origin(uint slot) {
    int s = int(slot);
    return ivec3(s % ATLAS_COLUMNS, (s / ATLAS_COLUMNS) % ATLAS_ROWS, s / (ATLAS_COLUMNS * ATLAS_ROWS)) * kAtlasSlot;
}

// A corner texel's UNORM value to its code.
float corner_code_scale() { return CORNERS_PER_TEXEL == 4 ? 255.0 : 65535.0; }

// Voxel v of the volume of `dims` voxels.
float volume_voxel(ivec3 v, ivec3 dims) {
    if (VOXEL_BUFFER) {
        float t = texelFetch(voxel_texels, v.x + dims.x * (v.y + dims.y * v.z)).r;
        return CORNERS_PER_TEXEL > 0 ? round(t * corner_code_scale()) + NATIVE_LOWEST : t;
    }
    if (SPARSE) {
        ivec3 g = v + sparse_shift();
        uvec2 entry = sparse_cell(g, dims);
        if (entry.x == 0u) return uintBitsToFloat(entry.y);
        return texelFetch(volume_texture, slot_origin(entry.x - 1u) + (g & 7), 0).r;
    }
    float t = texelFetch(volume_texture, image_texel(v, dims), 0).r;
    return NATIVE_SCALE > 0.0 ? round(t * NATIVE_SCALE) + NATIVE_LOWEST : t;
}

// The stored numbers of corner texel `index`: x, x + 1 along x (and, in a quad, the same in the next row).
vec4 corner_texel(int index) { return round(texelFetch(voxel_texels, index) * corner_code_scale()) + NATIVE_LOWEST; }

// The trilinear field at volume texture coordinate tc from the corner texels, blended as exact
// reconstruction blends its eight fetches (lib/field.glsl), in the same operations: the same value bit for
// bit. Past the outer voxel centres the lower corner clamps and its weight is 0 (or its clamped neighbour
// equals it), which is the clamp-to-edge field.
float corner_sample(vec3 tc, vec3 dims) {
    vec3 g = tc * dims - 0.5;
    ivec3 n = ivec3(dims), a = clamp(ivec3(floor(g)), ivec3(0), n - 1);
    vec3 f = clamp(g - vec3(a), 0.0, 1.0);
    int index = a.x + n.x * (a.y + n.y * a.z);
    int next_plane = a.z < n.z - 1 ? n.x * n.y : 0;
    vec4 lower, upper;   // the cell's corners in planes z and z + 1: (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)
    if (CORNERS_PER_TEXEL == 4) {
        lower = corner_texel(index);
        upper = corner_texel(index + next_plane);
    } else {
        int next_row = a.y < n.y - 1 ? n.x : 0;
        lower = vec4(corner_texel(index).xy, corner_texel(index + next_row).xy);
        upper = vec4(corner_texel(index + next_plane).xy, corner_texel(index + next_plane + next_row).xy);
    }
    // a + w (b - a): exact where the corners are equal.
    float y0 = fma(fma(lower.w - lower.z, f.x, lower.z) - fma(lower.y - lower.x, f.x, lower.x), f.y,
                   fma(lower.y - lower.x, f.x, lower.x));
    float y1 = fma(fma(upper.w - upper.z, f.x, upper.z) - fma(upper.y - upper.x, f.x, upper.x), f.y,
                   fma(upper.y - upper.x, f.x, upper.x));
    return fma(y1 - y0, f.z, y0);
}

// The trilinear field at volume texture coordinate tc, through the texture unit's filter.
float volume_sample(vec3 tc, vec3 dims) {
    if (SPARSE) {
        // The footprint's lower corner, as a grid position: clamped to the outer voxel centres, as within
        // one image the clamp to its edge holds.
        vec3 g = clamp(tc * dims, vec3(0.5), dims - 0.5) - 0.5 + vec3(sparse_shift());
        ivec3 cell = ivec3(floor(g)) >> 3;
        uvec2 entry = sparse_cell(ivec3(floor(g)), ivec3(dims));
        if (entry.x == 0u) return uintBitsToFloat(entry.y);
        vec3 a = vec3(slot_origin(entry.x - 1u)) + (g - vec3(cell * 8)) + 0.5;
        return textureLod(volume_texture, a / vec3(textureSize(volume_texture, 0)), 0.0).r;
    }
    // textureLod, not texture: with an explicit level lavapipe skips its level-of-detail work (measured
    // 10-15% of a frame).
    float t = textureLod(volume_texture, image_coordinate(tc, dims), 0.0).r;
    return NATIVE_SCALE > 0.0 ? t * NATIVE_SCALE + NATIVE_LOWEST : t;
}

#endif
