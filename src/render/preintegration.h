#pragma once
// Pre-integrated classification (render.classification "preintegrated"): the emission-absorption integral
// of one march step is taken over the straight line of data values from the step's front sample to its
// back sample, instead of the transfer function at its centre. A table over (front, back) holds, per pair
// and for one step length, the emitted radiance (self-attenuation included) and the optical depth, built
// in double precision from the TF's own pieces: exact for a steep feature or a step of the TF between the
// two values, however narrow, which post-classification only sees when a sample lands on it.
#include <cstddef>
#include <vector>

#include <glm/vec4.hpp>

#include "render/classification.h"
#include "scene/scene.h"

namespace volcast::render {

// The integral along a step of length `step` (world units) whose data value runs linearly from `front` to
// `back`: (rgb, tau), the emitted radiance and the optical depth. Exact in the front == back limit
// (rgb (1 - e^-tau), tau = kappa step) and at TF steps (two equal values: right-continuous, as the TF).
glm::dvec4 integrate_linear_step(const scene::TransferFunction& tf, double front, double back, double step);

// The table the dvr kernel reads with PREINTEGRATED: `resolution`^2 entries, entry (i, j) at
// [j * resolution + i] for front value v_i and back value v_j, v_k = first_value + k * (last_value -
// first_value) / (resolution - 1), holding (rgb, tau) as floats. The values span [lo, hi], the volume's
// range: every sample, and so every line between two, lies in it. The kernel interpolates bilinearly
// between entries; coordinate_scale/offset map a data value to its fractional index (without the 1-D
// tables' + 0.5). A volume of one value (lo == hi) gets one pair, exact: 2 x 2 entries at (lo, lo),
// coordinate_scale 0.
// The table resolution for a TF over the volume's values [lo, hi]: the scene's if it gives one, else 8
// entries across the narrowest piece of the TF (two neighbouring distinct point values) that meets
// [lo, hi], as a power of two from 256 to 1024. Bilinear reads smear a TF feature narrower than a few
// entries: on a spike 1/200 of the data range wide, 256 entries left an error floor of RMSE 0.0046 at
// steps 0.25-1 that 1024 lowers to 0.0008 (step 0.5); a 1024^2 table pair builds in about 0.9 s.
std::uint32_t preintegration_resolution(const scene::TransferFunction& tf, std::optional<std::uint32_t> given,
                                        double lo, double hi);

TransferTable make_preintegrated_table(const scene::TransferFunction& tf, std::size_t resolution, double step,
                                       double lo, double hi);

}  // namespace volcast::render
