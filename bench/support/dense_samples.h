#pragma once
// The samples a march takes without early termination or skipping: the host's count of the same chords
// and steps, in double precision. The dense-equivalent work behind the benchmarks' throughput figures,
// and what the tests hold the kernels' own sample counters to.
#include <cstdint>

#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace volcast::bench {

std::uint64_t dense_sample_count(const scene::Camera& camera, const scene::RenderSettings& settings, glm::dvec3 extent,
                                 double step_world);

}  // namespace volcast::bench
