// Walking a ray through the cells between voxel centres, where the trilinear field is one cubic.
// Voxel (i, j, k) sits at grid point (i, j, k); cell c spans [c, c + 1] per axis, from -1 (the clamp
// margin before the first centre) to dims - 1 (the margin after the last). Corners outside the volume
// clamp to its edge, which is exactly the contract's clamp-to-edge reconstruction.
// Needs, declared before inclusion: IsoParams iso (grid, dims) and sampler3D volume_texture.
#ifndef VOLCAST_CELLS_GLSL
#define VOLCAST_CELLS_GLSL

#include "lib/atlas.glsl"

struct CellWalk {
    ivec3 cell;
    ivec3 step_dir;
    vec3 t_next;    // ray parameter of the next plane crossing, per axis
    vec3 g0, gd;    // the ray in grid coordinates: g(t) = g0 + t gd
};

// The crossing of the plane that ends the current cell along `axis`, computed afresh from the cell
// index: accumulating t_delta drifts by ~1e-5 of t over hundreds of cells, enough to evaluate a cell's
// cubic a hundredth of a voxel outside it, where it extrapolates past its corners.
float plane_crossing(CellWalk w, int axis) {
    return (float(w.cell[axis] + (w.gd[axis] > 0.0 ? 1 : 0)) - w.g0[axis]) / w.gd[axis];
}

CellWalk cell_walk_start(vec3 origin, vec3 dir, vec3 box_min, float t0, float t1) {
    CellWalk w;
    w.g0 = (origin - box_min) * iso.grid.xyz - 0.5;
    w.gd = dir * iso.grid.xyz;
    // The cell of a point just inside the chord, so an entry on a cell boundary starts in the right one.
    w.cell = clamp(ivec3(floor(w.g0 + (t0 + 1e-6 * (t1 - t0)) * w.gd)), ivec3(-1), iso.dims.xyz - 1);
    w.step_dir = ivec3(sign(w.gd));
    for (int a = 0; a < 3; ++a) {
        w.t_next[a] = w.gd[a] == 0.0 ? uintBitsToFloat(0x7f800000u) : plane_crossing(w, a);
    }
    return w;
}

float cell_exit(CellWalk w, float t1) { return min(min(w.t_next.x, w.t_next.y), min(w.t_next.z, t1)); }

// Moves the walk into the next cell; returns the axis it crossed.
int cell_advance(inout CellWalk w) {
    int axis = (w.t_next.x <= w.t_next.y && w.t_next.x <= w.t_next.z) ? 0 : (w.t_next.y <= w.t_next.z ? 1 : 2);
    w.cell[axis] += w.step_dir[axis];
    w.t_next[axis] = plane_crossing(w, axis);
    return axis;
}

float cell_corner(ivec3 c) {
    return volume_voxel(clamp(c, ivec3(0), iso.dims.xyz - 1), iso.dims.xyz);
}

struct Corners {
    float v000, v100, v010, v110, v001, v101, v011, v111;
};


// The four corners of cell c's face across `axis` on side `side` (0: lower, 1: upper), in the order of the
// other two axes' bits (axis + 1 and axis + 2, mod 3): (0, 0), (1, 0), (0, 1), (1, 1).
vec4 face_corners(ivec3 c, int axis, int side) {
    const ivec3 axes = ivec3(0, 1, 2);
    ivec3 eu = ivec3(equal(axes, ivec3((axis + 1) % 3))), ew = ivec3(equal(axes, ivec3((axis + 2) % 3)));
    ivec3 base = c + side * ivec3(equal(axes, ivec3(axis)));
    return vec4(cell_corner(base), cell_corner(base + eu), cell_corner(base + ew), cell_corner(base + eu + ew));
}

// The corners of a cell whose face across `axis` on side `far` is `face` and whose opposite face is k's
// face on side `far` (the cell the walk came from across that face, whose far face it shares): a walk's
// next cell for four texel fetches, not eight (on lavapipe the fetches are most of a cell's cost).
Corners with_face(Corners k, vec4 face, int axis, int far) {
    Corners n;
    n.v000 = axis == 0 ? (far == 1 ? k.v100 : face.x) : (axis == 1 ? (far == 1 ? k.v010 : face.x) : (far == 1 ? k.v001 : face.x));
    n.v100 = axis == 0 ? (far == 1 ? face.x : k.v000) : (axis == 1 ? (far == 1 ? k.v110 : face.z) : (far == 1 ? k.v101 : face.y));
    n.v010 = axis == 0 ? (far == 1 ? k.v110 : face.y) : (axis == 1 ? (far == 1 ? face.x : k.v000) : (far == 1 ? k.v011 : face.z));
    n.v110 = axis == 0 ? (far == 1 ? face.y : k.v010) : (axis == 1 ? (far == 1 ? face.z : k.v100) : (far == 1 ? k.v111 : face.w));
    n.v001 = axis == 0 ? (far == 1 ? k.v101 : face.z) : (axis == 1 ? (far == 1 ? k.v011 : face.y) : (far == 1 ? face.x : k.v000));
    n.v101 = axis == 0 ? (far == 1 ? face.z : k.v001) : (axis == 1 ? (far == 1 ? k.v111 : face.w) : (far == 1 ? face.y : k.v100));
    n.v011 = axis == 0 ? (far == 1 ? k.v111 : face.w) : (axis == 1 ? (far == 1 ? face.y : k.v001) : (far == 1 ? face.z : k.v010));
    n.v111 = axis == 0 ? (far == 1 ? face.w : k.v011) : (axis == 1 ? (far == 1 ? face.w : k.v101) : (far == 1 ? face.w : k.v110));
    return n;
}

// A cell walk's corners, carried from cell to cell: each turn of the walk fetches one face, four texels.
// Entering a cell across a face, the face it shares with the cell before is carried over and the other
// one fetched. The first cell, and one a jump lands in, share nothing: they fetch their lower face across
// z first, then the upper one. The kernels take the two in a loop of at most two fetches (a loop is paid
// while some lane needs it; a second fetch under an if would be paid by every lane on every turn of
// lavapipe's 8-wide SIMD), not in a turn of the walk each: on the head, MIP passes most cells by their
// reach and lands in a fresh cell after each pass, and a turn of its own cost it about 6% of the frame.
struct CarriedCorners {
    Corners k;
    int axis, far;   // the face to fetch next: across `axis`, on side `far`
    bool lower;      // the next fetch is a fresh cell's lower face across z: no corners yet
};

void carried_corners_jumped(inout CarriedCorners c);

CarriedCorners carried_corners_start() {
    CarriedCorners c;
    c.k = Corners(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    carried_corners_jumped(c);   // nothing to share yet
    return c;
}

// Fetches the next face of the walk's current cell; true when the cell's corners (c.k) are then whole.
bool carried_corners_fetch(inout CarriedCorners c, ivec3 cell) {
    vec4 face = face_corners(cell, c.axis, c.far);
    if (c.lower) {
        // Held where with_face takes the shared face from, as if the walk had come up across z.
        c.k.v001 = face.x;
        c.k.v101 = face.y;
        c.k.v011 = face.z;
        c.k.v111 = face.w;
        c.far = 1;
        c.lower = false;
        return false;
    }
    c.k = with_face(c.k, face, c.axis, c.far);
    return true;
}

// After cell_advance crossed `axis`; after a jump to a cell that shares nothing.
void carried_corners_advanced(inout CarriedCorners c, int axis, ivec3 step_dir) {
    c.axis = axis;
    c.far = step_dir[axis] > 0 ? 1 : 0;
}
void carried_corners_jumped(inout CarriedCorners c) {
    c.axis = 2;
    c.far = 0;
    c.lower = true;
}

float corner_min(Corners k) {
    return min(min(min(k.v000, k.v100), min(k.v010, k.v110)), min(min(k.v001, k.v101), min(k.v011, k.v111)));
}
float corner_max(Corners k) {
    return max(max(max(k.v000, k.v100), max(k.v010, k.v110)), max(max(k.v001, k.v101), max(k.v011, k.v111)));
}

// The gradient of the trilinear field at x (cell coordinates, clamped to the cell), per world length: the
// derivative along each cell axis times 1 / spacing. The clamp margin's corners are equal across it, so the
// derivative there is 0, as the contract's clamp-to-edge makes it.
vec3 cell_gradient(Corners k, vec3 x) {
    x = clamp(x, 0.0, 1.0);
    return vec3(mix(mix(k.v100 - k.v000, k.v110 - k.v010, x.y), mix(k.v101 - k.v001, k.v111 - k.v011, x.y), x.z),
                mix(mix(k.v010 - k.v000, k.v110 - k.v100, x.x), mix(k.v011 - k.v001, k.v111 - k.v101, x.x), x.z),
                mix(mix(k.v001 - k.v000, k.v101 - k.v100, x.x), mix(k.v011 - k.v010, k.v111 - k.v110, x.x), x.y)) *
           iso.grid.xyz;
}

// The trilinear field along x(s) = a + s d inside the cell, as c.x + c.y s + c.z s^2 + c.w s^3:
// interpolate along x (linear in s), then y (quadratic), then z (cubic).
vec4 cell_cubic(Corners k, vec3 a, vec3 d) {
    vec2 e00 = vec2(mix(k.v000, k.v100, a.x), (k.v100 - k.v000) * d.x);
    vec2 e10 = vec2(mix(k.v010, k.v110, a.x), (k.v110 - k.v010) * d.x);
    vec2 e01 = vec2(mix(k.v001, k.v101, a.x), (k.v101 - k.v001) * d.x);
    vec2 e11 = vec2(mix(k.v011, k.v111, a.x), (k.v111 - k.v011) * d.x);
    vec2 p0 = e10 - e00, p1 = e11 - e01;
    vec3 g_0 = vec3(e00.x + p0.x * a.y, e00.y + p0.x * d.y + p0.y * a.y, p0.y * d.y);
    vec3 g_1 = vec3(e01.x + p1.x * a.y, e01.y + p1.x * d.y + p1.y * a.y, p1.y * d.y);
    vec3 D = g_1 - g_0;
    return vec4(g_0.x + D.x * a.z, g_0.y + D.y * a.z + D.x * d.z, g_0.z + D.z * a.z + D.y * d.z, D.z * d.z);
}

float cubic_at(vec4 c, float s) { return fma(fma(fma(c.w, s, c.z), s, c.y), s, c.x); }

// The cubic at s held to [lo, hi], the corners' range, where the trilinear field lies: the power basis
// rounds a few ulps past it, which would put a field that only reaches a corner's value past it.
float field_at(vec4 c, float s, float lo, float hi) { return clamp(cubic_at(c, s), lo, hi); }

// The roots of the cubic's derivative clamped to [0, L], in order (L where there is none): the ends of
// its monotone pieces.
vec2 cubic_turns(vec4 f, float L) {
    float cut0 = L, cut1 = L;
    float qa = 3.0 * f.w, qb = 2.0 * f.z, qc = f.y;
    if (qa != 0.0) {
        float disc = qb * qb - 4.0 * qa * qc;
        if (disc > 0.0) {
            // The cancellation-free form: q = -(b + sign(b) sqrt(disc)) / 2, roots q / a and c / q.
            float q = -0.5 * (qb + (qb >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
            float r0 = q / qa, r1 = q != 0.0 ? qc / q : r0;
            cut0 = clamp(min(r0, r1), 0.0, L);
            cut1 = clamp(max(r0, r1), 0.0, L);
        }
    } else if (qb != 0.0) {
        cut0 = clamp(-qc / qb, 0.0, L);
    }
    return vec2(cut0, cut1);
}

#endif
