// Cropping and clip planes (docs/scene-format.md, "Cropping and clip planes"): the chord is cut
// analytically to the crop box and to each plane's kept half-space, so a cut face is exact at any step.
// Needs, declared before inclusion: MarchParams p and the constants CROP and CLIP_PLANES.
#ifndef VOLCAST_CLIP_GLSL
#define VOLCAST_CLIP_GLSL

// Narrows [t0, t1] of the ray origin + t dir; false when nothing of positive length is left.
bool clip_chord(vec3 origin, vec3 dir, inout float t0, inout float t1) {
    if (CROP) {
        for (int axis = 0; axis < 3; ++axis) {
            if (dir[axis] == 0.0) {
                // Along the face planes: inside when between them (the crop box is closed).
                if (origin[axis] < p.crop_min[axis] || origin[axis] > p.crop_max[axis]) return false;
            } else {
                float inv = 1.0 / dir[axis];
                float ta = (p.crop_min[axis] - origin[axis]) * inv;
                float tb = (p.crop_max[axis] - origin[axis]) * inv;
                t0 = max(t0, min(ta, tb));
                t1 = min(t1, max(ta, tb));
            }
        }
    }
    for (int k = 0; k < CLIP_PLANES; ++k) {
        // Kept: dot(x, n) + w >= 0, with n unit and w = -dot(point, n).
        vec4 plane = p.clip[k];
        float s = dot(plane.xyz, origin) + plane.w;
        float d = dot(plane.xyz, dir);
        if (d > 0.0) {
            t0 = max(t0, -s / d);
        } else if (d < 0.0) {
            t1 = min(t1, -s / d);
        } else if (s < 0.0) {
            return false;
        }
    }
    return t0 < t1;
}

#endif
