#pragma once
// Host side of classification: the transfer function sampled into the table the kernels read, and the
// map from a volume's texels to that table. Double precision; the GPU only interpolates.
#include <cstddef>
#include <vector>

#include <glm/vec4.hpp>

#include "scene/scene.h"

namespace volcast::render {

// Evaluates the TF per the contract: piecewise linear in data value, clamped outside the end points;
// at two equal values (a step) the later point wins at and above the step.
glm::dvec4 evaluate_transfer_function(const scene::TransferFunction& tf, double value);

// Extinction per world unit: -ln(1 - a) / opacity_unit, a clamped to 1 - 1e-6.
double extinction(const scene::TransferFunction& tf, double alpha);

// Something of the TF tabulated over data values: entry i belongs to value first + i * (last - first) /
// (n - 1). The kernels look up the nearest entry, so a value is off by at most half an entry: with 65536
// entries that is 8e-6 of the TF's range, far below what a float march resolves.
struct TransferTable {
    std::vector<glm::vec4> entries;
    double first_value = 0.0;  // data value at entry 0
    double last_value = 0.0;   // data value at the last entry
    // Fractional entry index of a data value: x = value * coordinate_scale + coordinate_offset; the
    // nearest entry is round(x) clamped to [0, n-1].
    double coordinate_scale = 0.0;
    double coordinate_offset = 0.0;
};

// DVR: one march step of length `step` (world units) through a homogeneous medium per entry,
// (rgb (1 - f), f) with f = exp(-kappa step).
TransferTable make_step_table(const scene::TransferFunction& tf, std::size_t resolution, double step);

// The TF itself, (rgb, a) per entry, for the modes that classify one value per ray (mip, minip, average).
TransferTable make_color_table(const scene::TransferFunction& tf, std::size_t resolution);

// The largest emitted colour component of the TF (bounds what one unit of opacity can contribute).
double max_emission(const scene::TransferFunction& tf);

// The early-termination threshold to use: the scene's if given, else one whose error stays below 5e-4
// (the remainder after stopping is at most T * max(emission_bound, background)).
double early_termination_threshold(double emission_bound, const scene::RenderSettings& settings);

}  // namespace volcast::render
