#include "render/classification.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/common.hpp>

namespace volcast::render {

glm::dvec4 evaluate_transfer_function(const scene::TransferFunction& tf, double value) {
    const auto& pts = tf.points;
    if (pts.empty()) return glm::dvec4(0.0);  // a 2-D TF has no 1-D curve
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
TransferTable tabulate(const scene::TransferFunction& tf, std::size_t resolution, double texel_scale,
                       EntryOf entry_of) {
    if (tf.points.empty()) throw RuntimeError("internal: a transfer function without points reached the renderer");
    TransferTable table;
    table.first_value = tf.points.front().value;
    table.last_value = tf.points.back().value;
    const double range = table.last_value - table.first_value;
    const double magnitude = std::max(std::abs(table.first_value), std::abs(table.last_value));
    const std::size_t n = std::max<std::size_t>(resolution, 2);
    // A range within 1e-12 of the values' magnitude is a handful of double ulps, and one whose entries
    // would be under 2^-100 of a texel apart needs an index scale beyond float's range: no table can
    // spread entries over either, so each is treated as the single step it is in float32 anyway.
    if (!(range > 1e-12 * magnitude) || !(range / double(n - 1) > 0x1p-100 * std::abs(texel_scale))) {
        // Entry 0 is the TF below the last point, entry 1 at and above it (right-continuous at a step);
        // texel_lookup places the switch at the first float texel at or past it.
        table.entries = {entry_of(glm::dvec4(tf.points.front().rgb, tf.points.front().alpha)),
                         entry_of(glm::dvec4(tf.points.back().rgb, tf.points.back().alpha))};
        table.single_step = true;
        return table;
    }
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

TransferTable make_step_table(const scene::TransferFunction& tf, std::size_t resolution, double step,
                              double texel_scale, std::size_t levels) {
    // Per entry, the base step's colour, opacity and transmittance in double, for the longer steps.
    struct Base {
        glm::dvec3 rgb;
        double opacity, transmittance;
    };
    std::vector<Base> bases;
    TransferTable table = tabulate(tf, resolution, texel_scale, [&](const glm::dvec4& c) {
        const double depth = extinction(tf, c.a) * step;
        const double opacity = -std::expm1(-depth);
        const double transmittance = opacity <= 0.5 ? 1.0 - opacity : std::exp(-depth);
        if (levels > 1) bases.push_back({glm::dvec3(c), opacity, transmittance});
        return glm::vec4(glm::dvec3(c) * opacity, opacity <= 0.5 ? opacity : -transmittance);
    });
    // Twice as long a step: 1 - f^2 = a (2 - a) and f^2, in double within a few ulps of its own exp (far
    // below float's resolution), at a few multiplies instead of an exp per entry.
    const std::size_t n = table.entries.size();
    table.entries.resize(n * levels);
    for (std::size_t level = 1; level < levels; ++level)
        for (std::size_t i = 0; i < n; ++i) {
            Base& b = bases[i];
            b.opacity *= 2.0 - b.opacity;
            b.transmittance *= b.transmittance;
            table.entries[level * n + i] =
                glm::vec4(b.rgb * b.opacity, b.opacity <= 0.5 ? b.opacity : -b.transmittance);
        }
    table.levels = levels;
    return table;
}

namespace {

constexpr double kFloatMin = 0x1p-126;  // the smallest normal float
// Beyond every texel a volume holds (8/16-bit stored numbers reach 65535, wider types are scaled into
// [0, 2)): a TF point past it in texel units lies on the same side of all of them, wherever it is, and
// is held there so that float can carry it.
constexpr double kTexelHorizon = 0x1p100;

// A texel threshold as a float a GPU compares exactly: a subnormal moves to the nearest normal float away
// from zero, or to zero, whichever keeps `texel passes` (texel >= it, or <= it when `descending`) true
// for exactly the normal floats it held for.
float comparable(float threshold, bool descending) {
    if (threshold == 0.0f || std::abs(double(threshold)) >= kFloatMin) return threshold;
    const bool toward_passing_side = (threshold > 0.0f) != descending;
    return toward_passing_side ? std::copysign(float(kFloatMin), threshold) : 0.0f;
}

}  // namespace

TexelLookup texel_lookup(const TransferTable& table, double texel_scale, double texel_offset) {
    TexelLookup lookup;
    const bool descending = texel_scale < 0.0;
    if (table.single_step) {
        // The first float texel whose value is at or past the step (the last when the map descends),
        // then a scale that sends every float on the other side at least one entry away.
        const double at = std::clamp((table.last_value - texel_offset) / texel_scale, -kTexelHorizon, kTexelHorizon);
        float threshold = float(at);
        if (!descending && double(threshold) < at) threshold = std::nextafter(threshold, INFINITY);
        if (descending && double(threshold) > at) threshold = std::nextafter(threshold, -INFINITY);
        threshold = comparable(threshold, descending);
        const double gap =
            std::max(double(std::nextafter(std::abs(threshold), INFINITY) - std::abs(threshold)), kFloatMin);
        const double scale = std::min(2.0 / gap, 0x1p127);
        lookup.origin = threshold;
        lookup.scale = descending ? -scale : scale;
        lookup.offset = 1.0;  // x = 1 at the threshold: entry 1 at and past it, x <= 0 (entry 0) before
        return lookup;
    }
    // texel -> data value -> table index, folded in double precision; + 0.5 so truncation rounds.
    // The origin is entry 0's texel where texels can be near it (held to +-2^20 otherwise, as texels
    // are), and the offset the rest, held to +-2^60: far past the table's ends, which the clamp reads.
    const double first_texel = (table.first_value - texel_offset) / texel_scale;
    lookup.origin = float(std::clamp(first_texel, -0x1p20, 0x1p20));
    lookup.scale = texel_scale * table.coordinate_scale;
    lookup.offset = std::clamp(-(first_texel - double(lookup.origin)) * lookup.scale + 0.5, -0x1p60, 0x1p60);
    return lookup;
}

TransferPoints make_point_table(const scene::TransferFunction& tf, double texel_scale, double texel_offset) {
    if (tf.points.empty()) throw RuntimeError("internal: a transfer function without points reached the renderer");
    const bool descending = texel_scale < 0.0;
    TransferPoints points;
    points.sign = descending ? -1.0f : 1.0f;
    points.count = std::uint32_t(tf.points.size());
    std::vector<double> x(tf.points.size());
    for (std::size_t k = 0; k < x.size(); ++k)
        x[k] = std::clamp((tf.points[k].value - texel_offset) / std::abs(texel_scale), -kTexelHorizon, kTexelHorizon);
    for (std::size_t k = 0; k < x.size(); ++k) {
        float hi = comparable(float(x[k]), false);
        // Past a subnormal's move the point is the float itself (lo 0), so the comparison stays exact.
        const double lo = hi == float(x[k]) ? x[k] - double(hi) : 0.0;
        const double width = k + 1 < x.size() ? x[k + 1] - x[k] : 0.0;
        const double inverse = width > 0.0 ? std::min(1.0 / width, double(std::numeric_limits<float>::max())) : 0.0;
        points.entries.emplace_back(hi, float(lo), float(inverse), 0.0f);
        const scene::ControlPoint& p = tf.points[k];
        points.entries.emplace_back(glm::vec4(glm::dvec4(p.rgb, p.alpha)));
    }
    return points;
}

TransferTable make_color_table(const scene::TransferFunction& tf, std::size_t resolution, double texel_scale) {
    return tabulate(tf, resolution, texel_scale, [](const glm::dvec4& c) { return glm::vec4(c); });
}

namespace {

// The values a 2-D TF's shape can be non-zero at.
std::pair<double, double> shape_support(const scene::TransferShape& shape) {
    if (shape.kind == scene::ShapeKind::box) return {shape.value[0], shape.value[1]};
    return {shape.value[0] - 6.0 * shape.value[1], shape.value[0] + 6.0 * shape.value[1]};
}

// The TF's value span: its points', or its shapes' supports'.
std::pair<double, double> value_span(const scene::TransferFunction& tf) {
    if (tf.image) return {tf.image->value_range[0], tf.image->value_range[1]};
    if (!tf.shapes.empty()) {
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& shape : tf.shapes) {
            const auto [a, b] = shape_support(shape);
            lo = std::min(lo, a);
            hi = std::max(hi, b);
        }
        return {lo, hi};
    }
    if (tf.points.empty()) return {0.0, 0.0};
    return {tf.points.front().value, tf.points.back().value};
}

}  // namespace

double shading_gradient_threshold(const scene::TransferFunction& tf, const scene::Phong& phong, double min_spacing) {
    if (phong.gradient_threshold) return *phong.gradient_threshold;
    const auto [lo, hi] = value_span(tf);
    return (hi - lo) / (100.0 * min_spacing);
}

TransferTable make_image_support_table(const scene::TransferFunction& tf) {
    const scene::TransferImage& image = *tf.image;
    const std::size_t w = image.width;
    const double lo = image.value_range[0], hi = image.value_range[1];
    // Which columns have any alpha; between two column centres the blend is non-zero where either does.
    std::vector<bool> column(w, false);
    for (std::size_t row = 0; row < image.height; ++row)
        for (std::size_t i = 0; i < w; ++i) column[i] = column[i] || image.pixels[row * w + i].a > 0.0f;
    TransferTable table;
    table.first_value = lo + 0.5 * (hi - lo) / double(w);
    if (w == 1) {
        table.last_value = table.first_value;
        table.entries.assign(2, column[0] ? glm::vec4(1.0f) : glm::vec4(0.0f));
        return table;  // coordinate_scale 0: every value reads entry 0
    }
    // 64 entries per column gap, so brick_occupancy's padding of a few entries stays within one gap.
    const std::size_t per_gap = std::min<std::size_t>(64, 65535 / (w - 1));
    const std::size_t n = per_gap * (w - 1) + 1;
    table.last_value = hi - 0.5 * (hi - lo) / double(w);
    table.coordinate_scale = double(n - 1) / (table.last_value - table.first_value);
    table.coordinate_offset = -table.first_value * table.coordinate_scale;
    table.entries.assign(n, glm::vec4(0.0f));
    for (std::size_t e = 0; e < n; ++e) {
        const std::size_t left = std::min(e / per_gap, w - 1), right = std::min(left + 1, w - 1);
        const bool at_centre = e % per_gap == 0;
        if (column[left] || (!at_centre && column[right])) table.entries[e] = glm::vec4(1.0f);
    }
    return table;
}

TransferTable make_shape_support_table(const scene::TransferFunction& tf, std::size_t resolution) {
    const auto [lo, hi] = value_span(tf);
    TransferTable table;
    const std::size_t n = std::max<std::size_t>(resolution, 8);
    // A sixth of the table's span of margin on each side: transparent entries past the support, so that
    // the few entries brick_occupancy pads a brick's range by do not reach into it from outside.
    const double width = std::max(hi - lo, 1e-12 * std::max({std::abs(lo), std::abs(hi), 1e-300}));
    const double entry = 1.5 * width / double(n - 1);
    table.first_value = lo - 0.25 * width;
    table.last_value = table.first_value + double(n - 1) * entry;
    table.coordinate_scale = 1.0 / entry;
    table.coordinate_offset = -table.first_value * table.coordinate_scale;
    table.entries.assign(n, glm::vec4(0.0f));
    for (const auto& shape : tf.shapes) {
        if (!(shape.alpha > 0.0)) continue;
        const auto [a, b] = shape_support(shape);
        const auto first =
            std::size_t(std::clamp(std::floor((a - table.first_value) / entry) - 1.0, 1.0, double(n - 2)));
        const auto last = std::size_t(std::clamp(std::ceil((b - table.first_value) / entry) + 1.0, 1.0, double(n - 2)));
        for (std::size_t i = first; i <= last; ++i) table.entries[i] = glm::vec4(1.0f);
    }
    return table;
}

double max_emission(const scene::TransferFunction& tf) {
    double m = 0.0;
    for (const auto& p : tf.points) m = std::max({m, p.rgb.r, p.rgb.g, p.rgb.b});
    for (const auto& s : tf.shapes) m = std::max({m, s.rgb.r, s.rgb.g, s.rgb.b});
    if (tf.image)
        for (const auto& px : tf.image->pixels) m = std::max({m, double(px.r), double(px.g), double(px.b)});
    return m;
}

bool adaptive_steps(const scene::RenderSettings& settings) {
    return settings.mode == scene::Mode::dvr && settings.classification == scene::Classification::post &&
           settings.adaptive_steps.value_or(settings.tolerance.has_value());
}

double early_termination_threshold(double emission_bound, const scene::RenderSettings& settings) {
    if (settings.early_termination) return *settings.early_termination;
    const glm::dvec4& bg = settings.background;
    const double bound = std::max({1.0, emission_bound, bg.r, bg.g, bg.b, bg.a});
    // Under a tolerance, what stopping drops takes at most a quarter of it.
    const double budget = settings.tolerance ? std::min(5e-4, 0.25 * settings.tolerance->value) : 5e-4;
    return budget / bound;
}

}  // namespace volcast::render
