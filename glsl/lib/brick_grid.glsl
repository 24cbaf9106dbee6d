// The brick grid (src/render/occupancy.h): p.bricks.xyz bricks of VC_BRICK_SIZE^3 voxels, x fastest.
// Needs, declared before inclusion: MarchParams p.
#ifndef VOLCAST_BRICK_GRID_GLSL
#define VOLCAST_BRICK_GRID_GLSL

// Positions just outside the box (a chord's rounded ends, the walk's margin cells) belong to the
// nearest brick.
ivec3 clamp_to_grid(ivec3 brick) { return clamp(brick, ivec3(0), ivec3(p.bricks.xyz) - 1); }

int brick_index(ivec3 brick) { return (brick.z * int(p.bricks.y) + brick.y) * int(p.bricks.x) + brick.x; }

#endif
