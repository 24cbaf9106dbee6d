// The brick grid seen from the cell walk (glsl/lib/cells.glsl): cell c, whose corners are voxels c and
// c + 1 per axis (clamped), belongs to brick c / 8, and the brick's range (src/render/occupancy.h)
// covers all eight corners, so a brick whose range cannot change a ray holds no cell that can.
// Needs, declared before inclusion: MarchParams p (bricks), IsoParams iso (dims), lib/cells.glsl and the
// buffer brick_range.
#ifndef VOLCAST_BRICKS_GLSL
#define VOLCAST_BRICKS_GLSL

#include "lib/brick_grid.glsl"

ivec3 brick_of_cell(ivec3 cell) { return clamp_to_grid(cell >> VC_BRICK_SHIFT); }   // cell -1 -> brick 0

// Moves the walk past brick b in one step: to the cell just beyond the face where the ray leaves it,
// with that face's crossing (the same expression the cell walk uses) as the new entry, never before
// t_in. Returns it. The first brick holds the margin cell -1 and the last one the cells up to dims - 1.
float cell_walk_leave_brick(inout CellWalk w, ivec3 b, float t_in) {
    ivec3 last = ivec3(p.bricks.xyz) - 1;
    ivec3 lo = mix(b * int(VC_BRICK_SIZE), ivec3(-1), equal(b, ivec3(0)));
    ivec3 hi = mix(b * int(VC_BRICK_SIZE) + int(VC_BRICK_SIZE) - 1, iso.dims.xyz - 1, equal(b, last));
    float t_exit = uintBitsToFloat(0x7f800000u);
    int axis = 0;
    for (int a = 0; a < 3; ++a) {
        if (w.gd[a] == 0.0) continue;
        float face = w.gd[a] > 0.0 ? float(hi[a] + 1) : float(lo[a]);
        float t = (face - w.g0[a]) / w.gd[a];
        if (t < t_exit) {
            t_exit = t;
            axis = a;
        }
    }
    for (int a = 0; a < 3; ++a) {
        if (a == axis) {
            w.cell[a] = w.gd[a] > 0.0 ? hi[a] + 1 : lo[a] - 1;
            continue;
        }
        int c = clamp(int(floor(w.g0[a] + t_exit * w.gd[a])), lo[a], hi[a]);
        // Decided by plane crossings, as the walk decides, not by the rounded position: near a tie the
        // position may land a hair on the wrong side of a plane the walk crosses at t_exit.
        if (w.gd[a] > 0.0) {
            if (c < hi[a] && (float(c + 1) - w.g0[a]) / w.gd[a] <= t_exit) ++c;
            else if (c > lo[a] && (float(c) - w.g0[a]) / w.gd[a] > t_exit) --c;
        } else if (w.gd[a] < 0.0) {
            if (c > lo[a] && (float(c) - w.g0[a]) / w.gd[a] <= t_exit) --c;
            else if (c < hi[a] && (float(c + 1) - w.g0[a]) / w.gd[a] > t_exit) ++c;
        }
        w.cell[a] = c;
    }
    for (int a = 0; a < 3; ++a)
        w.t_next[a] = w.gd[a] == 0.0 ? uintBitsToFloat(0x7f800000u) : plane_crossing(w, a);
    return max(t_exit, t_in);
}

#endif
