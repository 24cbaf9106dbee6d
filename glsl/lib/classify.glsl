// Classification of one march step from a filtered volume texel, through the step table the host
// builds (src/render/classification.h): entry i holds, for the data value v_i, the step's emission
// rgb(v_i) (1 - f) and transmittance f = exp(-kappa(v_i) h). The table is fine enough (65536 entries
// across the TF's range) that the nearest entry is as good as interpolating, and one lookup replaces
// the TF evaluation, a log and an exp per sample.
// Needs, declared before inclusion: MarchParams p and the buffer tf_table.
#ifndef VOLCAST_CLASSIFY_GLSL
#define VOLCAST_CLASSIFY_GLSL

vec4 classify_step(float texel) {
    return tf_table[uint(clamp(fma(texel, p.classify.x, p.classify.y), 0.0, p.march.z))];
}

// The same medium over a shorter step of length `rest` (the last one of a chord): f_rest = f^(rest/h),
// emission scaled by (1 - f_rest) / (1 - f). A fully transparent entry (f = 1) emits nothing.
vec4 shorten_step(vec4 step, float rest) {
    float f = step.w;
    float f_rest = exp2(log2(f) * (rest * p.march.w));
    float opacity = 1.0 - f;
    vec3 emitted = opacity > 0.0 ? step.rgb * ((1.0 - f_rest) / opacity) : vec3(0.0);
    return vec4(emitted, f_rest);
}

#endif
