// Ray against the closed, axis-aligned volume box.
#ifndef VOLCAST_BOX_GLSL
#define VOLCAST_BOX_GLSL

// The ray's chord [t_enter, t_exit] inside the closed box, clipped to t >= t_start (where the eye is).
// False for a miss and for a chord of length 0 (a ray touching only an edge or a corner, an eye on a face
// looking away): such a chord contributes nothing in any mode. An axis the ray does not move along is
// handled explicitly, so a ray lying in a face plane is inside (the box is closed) instead of producing
// 0 * inf = NaN.
bool box_chord(vec3 origin, vec3 dir, vec3 lo, vec3 hi, float t_start, out float t_enter, out float t_exit) {
    t_enter = t_start;
    t_exit = uintBitsToFloat(0x7f800000u);  // +inf
    for (int axis = 0; axis < 3; ++axis) {
        if (dir[axis] == 0.0) {
            if (origin[axis] < lo[axis] || origin[axis] > hi[axis]) return false;
        } else {
            float inv = 1.0 / dir[axis];
            float ta = (lo[axis] - origin[axis]) * inv;
            float tb = (hi[axis] - origin[axis]) * inv;
            t_enter = max(t_enter, min(ta, tb));
            t_exit = min(t_exit, max(ta, tb));
        }
    }
    return t_enter < t_exit;
}

#endif
