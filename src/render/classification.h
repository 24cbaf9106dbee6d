#pragma once
// Host side of classification: the transfer function sampled into the table the kernels read, and the
// map from a volume's texels to that table. Double precision; the GPU only interpolates.
#include <cstddef>
#include <cstdint>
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
// entries that is 8e-6 of the TF's range, far below what a float march resolves. (The lookup keeps that
// bound at any ratio of the TF's range to its values: see TexelLookup.)
struct TransferTable {
    std::vector<glm::vec4> entries;
    double first_value = 0.0;  // data value at entry 0
    double last_value = 0.0;   // data value at the last entry
    // Fractional entry index of a data value: x = value * coordinate_scale + coordinate_offset; the
    // nearest entry is round(x) clamped to [0, n-1].
    double coordinate_scale = 0.0;
    double coordinate_offset = 0.0;
    // A TF whose points span less than double precision can spread entries over (1e-12 of their
    // magnitude), or less than float texels can index: two entries, the TF below last_value and at or
    // above it, the step exact at float resolution of the texels.
    bool single_step = false;
    // Non-zero for a pre-integrated table (render/preintegration.h): entries is resolution^2 (front, back)
    // pairs, interpolated bilinearly.
    std::size_t preintegrated_resolution = 0;
    // entries holds this many tables of equal length one after another, the same values for steps of 1, 2,
    // 4, ... base steps (adaptive steps); the lookup fields describe each.
    std::size_t levels = 1;
};

// How a kernel finds a texel's entry: x = (texel - origin) * scale + offset, entry trunc(clamp(x, 0,
// n - 0.5)). origin is a float (the texel of entry 0, or of a single step, rounded to float): the kernel's
// texel - origin is then exact where the two are close, so no cancellation loses the index when the TF's
// range is a millionth of its values; offset holds the rest of the origin and the 0.5 that makes
// truncation round.
struct TexelLookup {
    float origin = 0.0f;
    double scale = 0.0;
    double offset = 0.0;
};

// For texels that are data values through value = texel_scale * texel + texel_offset.
TexelLookup texel_lookup(const TransferTable& table, double texel_scale, double texel_offset);

// DVR: one march step of length `step` (world units) through a homogeneous medium per entry: rgb (1 - f)
// with f = exp(-kappa step), and in w the opacity 1 - f where it is at most 1/2, else -f: each where
// float holds it to full relative precision (thin media, where f rounds to 1; thick ones, where 1 - f
// does). glsl/lib/classify.glsl reads it.
// texel_scale: data units per texel of the volume it classifies (GpuVolume::value_scale).
// With `levels` > 1, the tables for steps of 2, 4, ... 2^(levels-1) times `step` follow the first
// (TransferTable::levels; adaptive steps).
TransferTable make_step_table(const scene::TransferFunction& tf, std::size_t resolution, double step,
                              double texel_scale = 1.0, std::size_t levels = 1);

// A 2-D TF's support over values: entry i is (1, 1, 1, 1) where some shape is non-zero at value_i for some
// gradient (a box's [lo, hi], a Gaussian's centre +- 6 sigma, each widened by an entry), else (0, 0, 0, 0);
// the table spans the shapes' supports and a quarter of their span beyond each end.
// Read only to build the occupancy grid: a brick whose range meets no shape is empty whatever its
// gradients. The table's ends lie past every shape, so values beyond it are transparent too.
TransferTable make_shape_support_table(const scene::TransferFunction& tf, std::size_t resolution);

// A 2-D TF picture's support over values, from the first column centre to the last: an entry is (1, 1, 1,
// 1) where the bilinear blend of the two columns around it can be non-zero (some pixel of either has
// alpha > 0), else 0; values past the picture clamp to its edge columns, as the picture does.
TransferTable make_image_support_table(const scene::TransferFunction& tf);

// The TF itself, (rgb, a) per entry.
TransferTable make_color_table(const scene::TransferFunction& tf, std::size_t resolution, double texel_scale = 1.0);

// The TF's control points for a kernel that evaluates it exactly at one value per ray (mip, minip,
// average), in texel units: x = sign * texel runs the way the data values do (sign = the sign of
// texel_scale), and point k sits at x_k = sign * (value_k - texel_offset) / texel_scale. Per point two
// entries: (hi, lo, 1 / (x_{k+1} - x_k), 0), where hi + lo = x_k (hi its float part, lo the rest; a
// subnormal hi, which GPUs may flush to 0, moves to the nearest normal float away from zero), and the
// point's (rgb, a).
struct TransferPoints {
    std::vector<glm::vec4> entries;
    float sign = 1.0f;
    std::uint32_t count = 0;
};
TransferPoints make_point_table(const scene::TransferFunction& tf, double texel_scale, double texel_offset);

// Lit dvr: the gradient magnitude (data units per world length) from which a sample is fully shaded: the
// scene's phong.gradient_threshold, else 1/100 of the TF's value span (last point minus first) per
// smallest voxel spacing; 0 for a TF of one value (any gradient shades fully).
double shading_gradient_threshold(const scene::TransferFunction& tf, const scene::Phong& phong, double min_spacing);

// The largest emitted colour component of the TF (bounds what one unit of opacity can contribute).
double max_emission(const scene::TransferFunction& tf);

// The early-termination threshold to use: the scene's if given, else one whose error stays below 5e-4,
// or a quarter of render.tolerance when that is less (the remainder after stopping is at most
// T * max(emission_bound, background)).
double early_termination_threshold(double emission_bound, const scene::RenderSettings& settings);

// Whether a dvr march takes adaptive steps (glsl/kernels/dvr.comp, step_multiple): where the transmittance
// has fallen below 1/8, 1/64 and 1/512, steps of 2, 4 and 8 base steps. The scene's adaptive_steps, else on
// with a tolerance (the step is volcast's choice there) and off with a step, so that a scene's images do not
// change under it; never pre-integrated (its table holds one step length).
bool adaptive_steps(const scene::RenderSettings& settings);

}  // namespace volcast::render
