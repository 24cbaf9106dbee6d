// Two-sided Blinn-Phong (docs/scene-format.md, "Lighting"): c = color (ka + kd |n.l|) + ks |n.h|^shininess,
// under the headlight (l = v = h = -dir, per ray) or the scene's directional light (p.light, toward it).
// Needs, declared before inclusion: MarchParams p, IsoParams iso (phong) and the constant
// DIRECTIONAL_LIGHT.
#ifndef VOLCAST_SHADING_GLSL
#define VOLCAST_SHADING_GLSL

struct Reflection {
    float diffuse;    // ka + kd |n.l|: multiplies the colour
    float specular;   // ks |n.h|^shininess: white, added
};

// |n.h|^shininess with 0^0 = 1 (GLSL's pow(0, 0) is undefined, exp2(0 * -inf) a NaN).
float specular_power(float ndh) { return iso.phong.w == 0.0 ? 1.0 : (ndh > 0.0 ? pow(ndh, iso.phong.w) : 0.0); }

// n and dir unit length.
Reflection blinn_phong(vec3 n, vec3 dir) {
    float ndl, ndh;
    if (DIRECTIONAL_LIGHT) {
        vec3 half_way = p.light.xyz - dir;
        float len = length(half_way);
        ndl = abs(dot(n, p.light.xyz));
        // The light straight behind the volume (l = -v) has no half-way vector: no highlight.
        ndh = len > 1e-6 ? abs(dot(n, half_way)) / len : 0.0;
    } else {
        ndl = abs(dot(n, -dir));
        ndh = ndl;
    }
    return Reflection(iso.phong.x + iso.phong.y * ndl, iso.phong.z * specular_power(ndh));
}

#endif
