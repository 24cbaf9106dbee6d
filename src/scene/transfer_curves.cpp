#include "scene/transfer_curves.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace volcast::scene {
namespace {

// A curve's value at v from the right (the later point at a step) and from the left.
template <typename Point, typename Get>
auto right_value(const std::vector<Point>& c, double v, Get get) {
    if (v < c.front().value) return get(c.front());
    if (v >= c.back().value) return get(c.back());
    const auto hi = std::upper_bound(c.begin(), c.end(), v, [](double x, const Point& p) { return x < p.value; });
    const auto lo = hi - 1;
    if (lo->value == v) return get(*lo);  // on a point: its own value, not a blend a rounding off
    const double w = (v - lo->value) / (hi->value - lo->value);
    return get(*lo) + (get(*hi) - get(*lo)) * w;
}
template <typename Point, typename Get>
auto left_value(const std::vector<Point>& c, double v, Get get) {
    if (v <= c.front().value) return get(c.front());
    if (v > c.back().value) return get(c.back());
    const auto hi = std::lower_bound(c.begin(), c.end(), v, [](const Point& p, double x) { return p.value < x; });
    if (hi->value == v) return get(*hi);  // the first point at v: the limit from the left
    const auto lo = hi - 1;
    const double w = (v - lo->value) / (hi->value - lo->value);
    return get(*lo) + (get(*hi) - get(*lo)) * w;
}

struct Map {
    std::string_view name;
    std::array<glm::dvec3, 9> srgb;  // at 0, 1/8, .. 1 of the window
};

// viridis and magma: matplotlib's (van der Walt and Smith), cool-warm: Moreland's diverging map, each
// sampled at ninths of its range; between samples linear in radiance.
constexpr std::array<Map, 4> kMaps{{
    {"gray",
     {{{0, 0, 0},
       {0.125, 0.125, 0.125},
       {0.25, 0.25, 0.25},
       {0.375, 0.375, 0.375},
       {0.5, 0.5, 0.5},
       {0.625, 0.625, 0.625},
       {0.75, 0.75, 0.75},
       {0.875, 0.875, 0.875},
       {1, 1, 1}}}},
    {"viridis",
     {{{0.267004, 0.004874, 0.329415},
       {0.282623, 0.140926, 0.457517},
       {0.229739, 0.322361, 0.545706},
       {0.172719, 0.448791, 0.557885},
       {0.127568, 0.566949, 0.550556},
       {0.134692, 0.658636, 0.517649},
       {0.266941, 0.748751, 0.440573},
       {0.477504, 0.821444, 0.318195},
       {0.993248, 0.906157, 0.143936}}}},
    {"magma",
     {{{0.001462, 0.000466, 0.013866},
       {0.078815, 0.054184, 0.211667},
       {0.232077, 0.059889, 0.437695},
       {0.390384, 0.100379, 0.501864},
       {0.550287, 0.161158, 0.505719},
       {0.716387, 0.214982, 0.475290},
       {0.868793, 0.287728, 0.409303},
       {0.967671, 0.439703, 0.359810},
       {0.987053, 0.991438, 0.749504}}}},
    {"cool-warm",
     {{{0.230, 0.299, 0.754},
       {0.384, 0.510, 0.918},
       {0.553, 0.690, 0.996},
       {0.722, 0.816, 0.976},
       {0.865, 0.865, 0.865},
       {0.958, 0.770, 0.672},
       {0.957, 0.604, 0.482},
       {0.871, 0.394, 0.312},
       {0.706, 0.016, 0.150}}}},
}};

}  // namespace

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

std::vector<ControlPoint> merge_curves(const std::vector<ColorPoint>& color, const std::vector<OpacityPoint>& opacity) {
    auto rgb = [](const ColorPoint& p) { return p.rgb; };
    auto alpha = [](const OpacityPoint& p) { return p.alpha; };
    std::vector<double> values;
    values.reserve(color.size() + opacity.size());
    for (const auto& p : color) values.push_back(p.value);
    for (const auto& p : opacity) values.push_back(p.value);
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    std::vector<ControlPoint> points;
    for (const double v : values) {
        const glm::dvec3 c_left = left_value(color, v, rgb), c_right = right_value(color, v, rgb);
        const double a_left = left_value(opacity, v, alpha), a_right = right_value(opacity, v, alpha);
        // A step in either curve: the limit from the left, then the value at and above.
        if (c_left != c_right || a_left != a_right) points.push_back({v, c_left, std::clamp(a_left, 0.0, 1.0)});
        points.push_back({v, c_right, std::clamp(a_right, 0.0, 1.0)});
    }
    return points;
}

std::optional<std::vector<ColorPoint>> colormap(std::string_view name, double lo, double hi) {
    for (const Map& map : kMaps) {
        if (map.name != name) continue;
        std::vector<ColorPoint> points;
        points.reserve(map.srgb.size());
        for (std::size_t k = 0; k < map.srgb.size(); ++k) {
            const glm::dvec3 s = map.srgb[k];
            points.push_back({lo + (hi - lo) * double(k) / double(map.srgb.size() - 1),
                              {srgb_to_linear(s.r), srgb_to_linear(s.g), srgb_to_linear(s.b)}});
        }
        return points;
    }
    return std::nullopt;
}

}  // namespace volcast::scene
