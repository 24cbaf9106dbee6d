// Primary rays, exactly as the scene contract defines them (docs/scene-format.md, "Camera").
#ifndef VOLCAST_CAMERA_GLSL
#define VOLCAST_CAMERA_GLSL

struct Ray {
    vec3 origin;
    vec3 dir;
};

// pixel (px, py), py = 0 the top row, through the pixel centre.
Ray camera_ray(uvec2 pixel, uvec2 size, vec4 eye, vec4 right, vec4 true_up, vec4 forward, bool orthographic) {
    float u = (2.0 * (float(pixel.x) + 0.5) / float(size.x) - 1.0) * right.w;
    float v = (1.0 - 2.0 * (float(pixel.y) + 0.5) / float(size.y)) * true_up.w;
    Ray ray;
    if (orthographic) {
        ray.origin = eye.xyz + u * right.xyz + v * true_up.xyz;
        ray.dir = forward.xyz;
    } else {
        ray.origin = eye.xyz;
        ray.dir = normalize(forward.xyz + u * right.xyz + v * true_up.xyz);
    }
    return ray;
}

#endif
