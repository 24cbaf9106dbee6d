// Classification of one march step from a filtered volume texel, through the step table the host
// builds (src/render/classification.h): entry i holds, for the data value v_i, the step's emission
// rgb(v_i) (1 - f) and, in w, its opacity 1 - f where that is at most 1/2, else minus its transmittance
// f = exp(-kappa(v_i) h): each where float holds it to full relative precision. Opacity alone would lose
// thick media (1 - 1e-22 is 1, and a short last step could not be scaled from it); transmittance alone
// would lose thin ones (1 - 1e-9 is 1 too, and the medium would vanish). The table is fine enough (65536
// entries across the TF's range) that the nearest entry is as good as interpolating, and one lookup
// replaces the TF evaluation, a log and an exp per sample.
// Needs, declared before inclusion: MarchParams p and the texel buffer tf_table.
#ifndef VOLCAST_CLASSIFY_GLSL
#define VOLCAST_CLASSIFY_GLSL

// The index is taken relative to the texel of entry 0 (lookup.x, its float part; classify.y holds the
// rest): a difference of two nearby floats is exact, so the index keeps float's relative precision even
// where the TF's range is a millionth of its values (a narrow spike at 128), which texel * scale + offset
// loses to cancellation.
// `level` picks the table of steps 2^level base steps long: with adaptive steps the host lays
// VC_STEP_LEVELS tables of lookup.z entries one after another (lookup.z is 0 otherwise, and level 0).
vec4 classify_step(float texel, int level) {
    int entry = int(clamp(fma(texel - p.lookup.x, p.classify.x, p.classify.y), 0.0, p.march.z));
    return texelFetch(tf_table, table_base + entry + level * int(p.lookup.z));
}

// log(1 - a) and 1 - exp(y), accurate where a and y are small: float's log(1 - a) is 0 below a = 6e-8.
float log_one_minus(float a) { return a < 1e-3 ? -a * (1.0 + a * (0.5 + a * (1.0 / 3.0))) : log(1.0 - a); }
float one_minus_exp(float y) { return y > -1e-3 ? -y * (1.0 + y * (0.5 + y * (1.0 / 6.0))) : 1.0 - exp(y); }

// Which of the two w holds, by its sign bit and not by w >= 0: a step so thick that its transmittance is
// below float's range holds -0.0 (-f rounded), which compares equal to 0 and would read as a transparent
// step that emits without absorbing.
bool holds_opacity(float w) { return (floatBitsToUint(w) & 0x80000000u) == 0u; }
float step_opacity(float w) { return holds_opacity(w) ? w : 1.0 + w; }
float step_transmittance(float w) { return holds_opacity(w) ? 1.0 - w : -w; }
float step_log_transmittance(float w) { return holds_opacity(w) ? log_one_minus(w) : log(-w); }

// The same medium over a shorter step of length `rest` (the last one of a chord): transmittance
// f^(rest/h), emission scaled by the shorter step's opacity over the full step's. A fully transparent entry
// emits nothing.
vec4 shorten_step(vec4 step, float rest) {
    float opacity = step_opacity(step.w);
    float log_f = step_log_transmittance(step.w) * (rest * march_inv_h);
    float rest_opacity = one_minus_exp(log_f);
    vec3 emitted = opacity > 0.0 ? step.rgb * (rest_opacity / opacity) : vec3(0.0);
    return vec4(emitted, rest_opacity <= 0.5 ? rest_opacity : -exp(log_f));
}

// Pre-integrated classification (src/render/preintegration.h): the step whose value runs from `front` to
// `back`, read bilinearly from the (front, back) table of (rgb, optical depth) and put in the form
// classify_step returns. The host sets the lookup without the 1-D tables' + 0.5, march.z to the last
// index and lookup.w to the resolution. Optical depth interpolates without losing thin or thick media,
// which a blend of opacities and transmittances would.
vec4 preintegrated_step(float front, float back) {
    vec2 x = clamp(vec2(fma(front - p.lookup.x, p.classify.x, p.classify.y),
                        fma(back - p.lookup.x, p.classify.x, p.classify.y)), 0.0, p.march.z);
    ivec2 i0 = ivec2(x);
    ivec2 i1 = min(i0 + 1, ivec2(int(p.march.z)));
    vec2 f = x - vec2(i0);
    int n = int(p.lookup.w), b = table_base;
    vec4 e = mix(mix(texelFetch(tf_table, b + i0.y * n + i0.x), texelFetch(tf_table, b + i0.y * n + i1.x), f.x),
                 mix(texelFetch(tf_table, b + i1.y * n + i0.x), texelFetch(tf_table, b + i1.y * n + i1.x), f.x), f.y);
    float opacity = one_minus_exp(-e.w);
    return vec4(e.rgb, opacity <= 0.5 ? opacity : -exp(-e.w));
}

#endif
