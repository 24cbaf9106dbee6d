// Classification: a filtered volume texel -> (rgb, w), w = -log2(1 - a) / opacity_unit, so that a step
// of length h transmits exp2(-w h) = exp(-kappa h), kappa = -ln(1 - a) / opacity_unit (the contract).
// Needs, declared before inclusion: DvrParams p, TF_SEGMENTS, and the TfSegments block `tf` or the
// table `tf_table`.
#ifndef VOLCAST_CLASSIFY_GLSL
#define VOLCAST_CLASSIFY_GLSL

vec4 classify(float texel) {
    if (TF_SEGMENTS > 0) {
        // Exact: the TF's own pieces. The loop bound is a specialization constant, so it unrolls.
        vec4 rgba = tf.base;
        for (int i = 0; i < TF_SEGMENTS; ++i)
            rgba += clamp(fma(texel, tf.ramp[i].x, tf.ramp[i].y), 0.0, 1.0) * tf.delta[i];
        float a = clamp(rgba.a, 0.0, 1.0 - 1e-6);   // the contract's clamp, after interpolation
        return vec4(max(rgba.rgb, vec3(0.0)), -log2(1.0 - a) * p.march.w);
    } else {
        // Sampled: linear interpolation between table entries. Two buffer loads cost far less than a
        // filtered 1-D texture fetch on lavapipe.
        float x = clamp(fma(texel, p.classify.x, p.classify.y), 0.0, p.march.z);
        uint i = uint(x);
        return mix(tf_table[i], tf_table[min(i + 1u, uint(p.march.z))], x - float(i));
    }
}

#endif
