// Cells that hold no field ("nan": "transparent"; volume::NanCells): cell c, -1 .. dims - 1 per axis as the
// cell walk numbers them (lib/cells.glsl), is empty where one of its corners was NaN. A bit per cell at
// c + 1, x fastest over dims + 1 per axis. Without NAN_CELLS every cell holds the field and nothing is read.
#ifndef VOLCAST_NAN_CELLS_GLSL
#define VOLCAST_NAN_CELLS_GLSL

layout(constant_id = VC_SPEC_NAN_CELLS) const bool NAN_CELLS = false;
layout(binding = VC_BINDING_NAN_CELLS) uniform usamplerBuffer nan_cell_bits;

// Whether cell `cell` of a volume of `dims` voxels is empty; beyond the margin cells, the margin's.
bool is_nan_cell(ivec3 cell, ivec3 dims) {
    if (!NAN_CELLS) return false;
    ivec3 g = dims + 1;
    ivec3 c = clamp(cell, ivec3(-1), dims - 1) + 1;
    uint i = uint(c.x + g.x * (c.y + g.y * c.z));
    return ((texelFetch(nan_cell_bits, int(i >> 5)).r >> (i & 31u)) & 1u) != 0u;
}

// Whether the trilinear sample at volume texture coordinate tc blends a NaN voxel: its footprint's cell.
bool nan_at(vec3 tc, vec3 dims) {
    if (!NAN_CELLS) return false;
    return is_nan_cell(ivec3(floor(tc * dims - 0.5)), ivec3(dims));
}

#endif
