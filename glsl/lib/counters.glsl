// Samples a dispatch actually took (after early termination and skipping), summed with one atomic per
// invocation into a 64-bit count kept as two words: a wrap of the low word carries into the high one.
// What a "sample" is: a classified step (dvr), a fetched step end (average), a cell whose corners were
// read (mip, minip, iso).
#ifndef VOLCAST_COUNTERS_GLSL
#define VOLCAST_COUNTERS_GLSL

layout(std430, binding = VC_BINDING_COUNTERS) buffer Counters { uint samples_low; uint samples_high; };

void count_samples(uint taken) {
    if (taken == 0u) return;
    uint before = atomicAdd(samples_low, taken);
    if (before + taken < before) atomicAdd(samples_high, 1u);
}

#endif
