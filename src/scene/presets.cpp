#include "scene/presets.h"

#include <array>
#include <stdexcept>

namespace volcast::scene {

namespace {

// Slicer's presets.xml (Modules/Loadable/VolumeRendering/Resources), points and lighting as published;
// MR presets' reference range [0, 255] is the intensity range of the MR data they were tuned on. The
// isovalues are ours: where each preset's first opaque material begins (ct-bone: the middle of its ramp).
std::vector<Preset> make_presets() {
    std::vector<Preset> out;
    out.push_back({"ct-bone",
                   "CT, bone opaque and skin faint (Hounsfield units)",
                   true,
                   0,
                   1,
                   {{-3024, {0, 0, 0}},
                    {-16.4458, {0.729412, 0.254902, 0.301961}},
                    {641.385, {0.905882, 0.815686, 0.552941}},
                    {3071, {1, 1, 1}}},
                   {{-3024, 0}, {-16.4458, 0}, {641.385, 0.715686}, {3071, 0.705882}},
                   300,
                   Shading::phong,
                   {0.1, 0.9, 0.2, 10, {}}});
    out.push_back({"ct-soft-tissue",
                   "CT, soft tissue and everything denser in gray (Hounsfield units)",
                   true,
                   0,
                   1,
                   {{-2048, {0, 0, 0}},
                    {-167.01, {0, 0, 0}},
                    {-160, {0.0556356, 0.0556356, 0.0556356}},
                    {240, {1, 1, 1}},
                    {3661, {1, 1, 1}}},
                   {{-2048, 0}, {-167.01, 0}, {-160, 1}, {240, 1}, {3661, 1}},
                   -160,
                   Shading::none,
                   {0.2, 1.0, 0.0, 1, {}}});
    out.push_back({"ct-lung",
                   "CT, the lungs' parenchyma (-600 .. -400 HU) in false colour (Hounsfield units)",
                   true,
                   0,
                   1,
                   {{-1000, {0.3, 0.3, 1}},
                    {-600, {0, 0, 1}},
                    {-530, {0.134704, 0.781726, 0.0724558}},
                    {-460, {0.929244, 1, 0.109473}},
                    {-400, {0.888889, 0.254949, 0.0240258}},
                    {2952, {1, 0.3, 0.3}}},
                   {{-1000, 0}, {-600, 0}, {-599, 0.15}, {-400, 0.15}, {-399, 0}, {2952, 0}},
                   -600,
                   Shading::phong,
                   {0.2, 1.0, 0.0, 1, {}}});
    out.push_back({"mr-default",
                   "MR, skin and tissue from dark red to white (over the volume's value range)",
                   false,
                   0,
                   255,
                   {{0, {0, 0, 0}},
                    {20, {0.168627, 0, 0}},
                    {40, {0.403922, 0.145098, 0.0784314}},
                    {120, {0.780392, 0.607843, 0.380392}},
                    {220, {0.847059, 0.835294, 0.788235}},
                    {1024, {1, 1, 1}}},
                   {{0, 0}, {20, 0}, {40, 0.15}, {120, 0.3}, {220, 0.375}, {1024, 0.5}},
                   40,
                   Shading::phong,
                   {0.2, 1.0, 0.0, 1, {}}});
    out.push_back(
        {"mr-angio",
         "MR angiography, the brightest vessels alone (over the volume's value range)",
         false,
         0,
         255,
         {{-2048, {0, 0, 0}},
          {151.354, {0, 0, 0}},
          {158.279, {0.74902, 0.376471, 0}},
          {190.112, {1, 0.866667, 0.733333}},
          {200.873, {0.937255, 0.937255, 0.937255}},
          {3661, {1, 1, 1}}},
         {{-2048, 0}, {151.354, 0}, {158.279, 0.4375}, {190.112, 0.580357}, {200.873, 0.732143}, {3661, 0.741071}},
         158.279,
         Shading::phong,
         {0.2, 1.0, 0.0, 1, {}}});
    // Ours: the lowest eighth of the values (background, air) transparent, then a warm ramp to white.
    out.push_back({"generic",
                   "any data: the lowest eighth of the values transparent, a warm ramp to white above",
                   false,
                   0,
                   1,
                   {{0, {0, 0, 0}},
                    {0.125, {0.35, 0.12, 0.08}},
                    {0.35, {0.75, 0.45, 0.3}},
                    {0.7, {0.93, 0.85, 0.72}},
                    {1, {1, 1, 1}}},
                   {{0, 0}, {0.125, 0}, {0.35, 0.08}, {0.7, 0.3}, {1, 0.6}},
                   0.2,
                   Shading::phong,
                   {0.25, 0.75, 0.2, 24, {}}});
    return out;
}

// A preset's value on a volume of values [lo, hi]: HU as they are; else the reference range stretched onto
// [lo, hi] (a constant volume keeps the reference's own width, so that the map stays increasing).
double place_value(const Preset& preset, double v, double lo, double hi) {
    if (preset.hounsfield) return v;
    const double scale = hi > lo ? (hi - lo) / (preset.reference_hi - preset.reference_lo) : 1.0;
    return lo + (v - preset.reference_lo) * scale;
}

}  // namespace

double preset_isovalue(const Preset& preset, double lo, double hi) {
    return place_value(preset, preset.isovalue, lo, hi);
}

std::span<const Preset> presets() {
    static const std::vector<Preset> all = make_presets();
    return all;
}

const Preset* preset_named(std::string_view name) {
    for (const Preset& preset : presets())
        if (preset.name == name) return &preset;
    return nullptr;
}

std::string preset_names() {
    std::string out;
    for (const Preset& preset : presets()) out += (out.empty() ? "\"" : ", \"") + std::string(preset.name) + "\"";
    return out;
}

TransferFunction preset_transfer_function(const Preset& preset, double lo, double hi, double min_spacing) {
    auto place = [&](double v) { return place_value(preset, v, lo, hi); };
    std::vector<ColorPoint> color;
    color.reserve(preset.color.size());
    for (const ColorPoint& c : preset.color)
        color.push_back({place(c.value), {srgb_to_linear(c.rgb.r), srgb_to_linear(c.rgb.g), srgb_to_linear(c.rgb.b)}});
    std::vector<OpacityPoint> opacity;
    opacity.reserve(preset.opacity.size());
    for (const OpacityPoint& o : preset.opacity) opacity.push_back({place(o.value), o.alpha});
    TransferFunction tf;
    tf.points = merge_curves(color, opacity);
    tf.opacity_unit = min_spacing;
    return tf;
}

void resolve_preset(TransferFunction& tf, double lo, double hi, double min_spacing) {
    if (!tf.preset) return;
    const Preset* preset = preset_named(*tf.preset);
    if (!preset)
        throw std::logic_error("resolve_preset: unknown preset " + *tf.preset);  // the parser admits known ones
    TransferFunction resolved = preset_transfer_function(*preset, lo, hi, min_spacing);
    tf.points = std::move(resolved.points);
    tf.opacity_unit = tf.opacity_unit_override.value_or(resolved.opacity_unit);
}

}  // namespace volcast::scene
