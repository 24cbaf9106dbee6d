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

// The TF as a sum of clamped linear ramps over data values, for exact evaluation in the kernel:
// rgba(v) = base + sum_i clamp((v - start_i) * inv_width_i + shift_i, 0, 1) * delta_i.
struct TransferPiece {
    double start = 0.0;       // data value where the piece starts
    double inv_width = 0.0;   // 1 / (end - start); a step gets a ramp 1e-7 of the range wide
    double shift = 0.0;       // 1 for a step, so the later point wins at the step value itself
    glm::dvec4 delta{0.0};    // rgba change across the piece
};
struct TransferPieces {
    glm::dvec4 base{0.0};     // rgba of the first point
    std::vector<TransferPiece> pieces;
};
TransferPieces transfer_pieces(const scene::TransferFunction& tf);

struct TransferTable {
    std::vector<glm::vec4> entries;   // (rgb, -log2(1 - a) / opacity_unit) at evenly spaced data values
    double first_value = 0.0;         // data value at entry 0
    double last_value = 0.0;          // data value at the last entry
    // Fractional entry index of a data value: x = value * coordinate_scale + coordinate_offset, clamped
    // to [0, n-1] and interpolated linearly between entries floor(x) and floor(x) + 1.
    double coordinate_scale = 0.0;
    double coordinate_offset = 0.0;
};

// `resolution` entries across [first point value, last point value].
TransferTable make_transfer_table(const scene::TransferFunction& tf, std::size_t resolution);

// The largest emitted colour component of the TF (bounds what one unit of opacity can contribute).
double max_emission(const scene::TransferFunction& tf);

// The early-termination threshold to use: the scene's if given, else one whose error stays below 5e-4
// (the remainder after stopping is at most T * max(rgb, background)).
double early_termination_threshold(const scene::TransferFunction& tf, const scene::RenderSettings& settings);

}  // namespace volcast::render
