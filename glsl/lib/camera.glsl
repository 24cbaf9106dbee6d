// Primary rays, exactly as the scene contract defines them (docs/scene-format.md, "Camera").
#ifndef VOLCAST_CAMERA_GLSL
#define VOLCAST_CAMERA_GLSL

// The ray x(t) = origin + t dir for t >= t_min; t_min is where the eye is, so a distance from the eye is
// t - t_min. The origin is an anchor near the volume, not the eye: a float eye 1e8 units away holds its
// position to 8 units and every ray's box entry with it, while the anchor, the point of the ray on the
// plane at distance eye.w in front of the eye (taken in double on the host, src/render/march_params.cpp),
// stays within a few box sizes of the volume and keeps the box entry exact to float resolution of the box.
struct Ray {
    vec3 origin;
    vec3 dir;
    float t_min;
};

// pixel (px, py), py = 0 the top row, through the pixel centre. eye.xyz: the eye moved eye.w along
// forward (the anchor of the centre ray), in the volume's frame.
Ray camera_ray(uvec2 pixel, uvec2 size, vec4 eye, vec4 right, vec4 true_up, vec4 forward, bool orthographic) {
    float u = (2.0 * (float(pixel.x) + 0.5) / float(size.x) - 1.0) * right.w;
    float v = (1.0 - 2.0 * (float(pixel.y) + 0.5) / float(size.y)) * true_up.w;
    Ray ray;
    if (orthographic) {
        ray.origin = eye.xyz + u * right.xyz + v * true_up.xyz;
        ray.dir = forward.xyz;
        ray.t_min = -eye.w;
    } else {
        vec3 through = forward.xyz + u * right.xyz + v * true_up.xyz;   // the pixel at distance 1
        ray.origin = eye.xyz + eye.w * (u * right.xyz + v * true_up.xyz);
        ray.dir = normalize(through);
        ray.t_min = -eye.w * length(through);
    }
    return ray;
}

#endif
