#include "render/classification.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>

namespace volcast::render {

glm::dvec4 evaluate_transfer_function(const scene::TransferFunction& tf, double value) {
    const auto& pts = tf.points;
    auto as_vec = [](const scene::ControlPoint& p) { return glm::dvec4(p.rgb, p.alpha); };
    if (value <= pts.front().value) return as_vec(pts.front());
    if (value >= pts.back().value) return as_vec(pts.back());
    // First point strictly above `value`; its predecessor is at or below it.
    const auto upper = std::upper_bound(pts.begin(), pts.end(), value,
                                        [](double v, const scene::ControlPoint& p) { return v < p.value; });
    const auto& hi = *upper;
    const auto& lo = *(upper - 1);
    const double span = hi.value - lo.value;  // > 0: lo.value <= value < hi.value
    const double w = (value - lo.value) / span;
    return glm::mix(as_vec(lo), as_vec(hi), w);
}

double extinction(const scene::TransferFunction& tf, double alpha) {
    const double a = std::clamp(alpha, 0.0, 1.0 - 1e-6);
    return -std::log1p(-a) / tf.opacity_unit;
}

namespace {

// `resolution` entries across the TF's value range, entry i = entry_of(TF at value_i).
template <typename EntryOf>
TransferTable tabulate(const scene::TransferFunction& tf, std::size_t resolution, EntryOf entry_of) {
    if (tf.points.empty()) throw RuntimeError("internal: a transfer function without points reached the renderer");
    TransferTable table;
    table.first_value = tf.points.front().value;
    table.last_value = tf.points.back().value;
    const double range = table.last_value - table.first_value;
    const double magnitude = std::max(std::abs(table.first_value), 1.0);
    // A range within 1e-12 of the values' magnitude is a handful of double ulps: no table can spread
    // entries over it, so it is treated as the single step it is in float32 anyway.
    if (!(range > 1e-12 * magnitude)) {
        // All points at one value: a single step. Entry 0 is the TF below it, entry 1 at and above it
        // (the TF is right-continuous at a step); the index ramps from one to the other over 1e-4 of
        // the value's magnitude, which is what float32 texels resolve there anyway.
        table.entries = {entry_of(glm::dvec4(tf.points.front().rgb, tf.points.front().alpha)),
                         entry_of(glm::dvec4(tf.points.back().rgb, tf.points.back().alpha))};
        table.coordinate_scale = 1e4 / magnitude;
        table.coordinate_offset = 0.5 - table.first_value * table.coordinate_scale;
        return table;
    }
    const std::size_t n = std::max<std::size_t>(resolution, 2);
    table.entries.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double v = table.first_value + range * double(i) / double(n - 1);
        table.entries[i] = entry_of(evaluate_transfer_function(tf, v));
    }
    // Entry i holds value first + i * range / (n-1).
    table.coordinate_scale = double(n - 1) / range;
    table.coordinate_offset = -table.first_value * table.coordinate_scale;
    return table;
}

}  // namespace

TransferTable make_step_table(const scene::TransferFunction& tf, std::size_t resolution, double step) {
    return tabulate(tf, resolution, [&](const glm::dvec4& c) {
        const double f = std::exp(-extinction(tf, c.a) * step);
        return glm::vec4(glm::dvec3(c) * (1.0 - f), f);
    });
}

TransferTable make_color_table(const scene::TransferFunction& tf, std::size_t resolution) {
    return tabulate(tf, resolution, [](const glm::dvec4& c) { return glm::vec4(c); });
}

double max_emission(const scene::TransferFunction& tf) {
    double m = 0.0;
    for (const auto& p : tf.points) m = std::max({m, p.rgb.r, p.rgb.g, p.rgb.b});
    return m;
}

double early_termination_threshold(double emission_bound, const scene::RenderSettings& settings) {
    if (settings.early_termination) return *settings.early_termination;
    const glm::dvec4& bg = settings.background;
    const double bound = std::max({1.0, emission_bound, bg.r, bg.g, bg.b, bg.a});
    return 5e-4 / bound;
}

}  // namespace volcast::render
