#pragma once
// Colour and opacity given apart (transfer_function.color / .colormap and .opacity), as every GUI peer
// offers, merged into the one list of control points the renderer reads. Both curves are piecewise linear
// in the value, so the merge is exact: a point at every value where either has one, two where either
// steps.
#include <optional>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace volcast::scene {

struct ColorPoint {
    double value = 0;
    glm::dvec3 rgb{0.0};
};
struct OpacityPoint {
    double value = 0;
    double alpha = 0;
};

// Each list non-empty, values non-decreasing (equal values: a step, the later point at and above it).
std::vector<ControlPoint> merge_curves(const std::vector<ColorPoint>& color, const std::vector<OpacityPoint>& opacity);

// A named colormap stretched over the window [lo, hi] (lo < hi): its samples as linear radiance (the
// maps are defined in sRGB, as displays show them; decoded so that a PNG shows the map's own colours).
// std::nullopt for an unknown name. Names: gray, viridis, magma, cool-warm.
std::optional<std::vector<ColorPoint>> colormap(std::string_view name, double lo, double hi);

// The sRGB transfer function undone: a display's colour component in [0, 1] as linear radiance.
double srgb_to_linear(double c);

inline constexpr const char* kColormapNames = "\"gray\", \"viridis\", \"magma\", \"cool-warm\"";

}  // namespace volcast::scene
