#pragma once
// Transfer-function presets by name (transfer_function.preset, volcast render --preset), from the volume
// renderers users know: 3D Slicer's CT and MR presets, and a generic one for any data. CT presets are in
// Hounsfield units and used as they are; the others are defined over a reference range of stored values
// and stretched onto the volume's own [min, max], since MR intensities carry no physical unit.
#include <span>
#include <string_view>
#include <vector>

#include "scene/scene.h"
#include "scene/transfer_curves.h"

namespace volcast::scene {

struct Preset {
    std::string_view name;         // "ct-bone"
    std::string_view description;  // for listings
    bool hounsfield = false;       // values in HU, used as they are; else over [reference_lo, reference_hi]
    double reference_lo = 0.0, reference_hi = 1.0;
    std::vector<ColorPoint> color;  // sRGB, as the presets are published (decoded to linear radiance)
    std::vector<OpacityPoint> opacity;
    double isovalue = 0.0;             // the surface mode iso shows, in the points' units
    Shading shading = Shading::phong;  // what the one-line render lights it with
    Phong phong;
};

std::span<const Preset> presets();
const Preset* preset_named(std::string_view name);
// "\"ct-bone\", \"ct-soft-tissue\", ..." for messages.
std::string preset_names();

// The preset's transfer function for a volume whose values span [lo, hi] and whose smallest voxel spacing
// is `min_spacing` (the opacity unit: the published opacities are per voxel step, as Slicer applies them).
TransferFunction preset_transfer_function(const Preset& preset, double lo, double hi, double min_spacing);
// The preset's isovalue placed on [lo, hi] as its points are.
double preset_isovalue(const Preset& preset, double lo, double hi);

// Fills a transfer function that names a preset (transfer_function.preset) for a volume of values
// [lo, hi]: its points, and its opacity unit (the scene's own when it gave one). Others are left alone.
void resolve_preset(TransferFunction& tf, double lo, double hi, double min_spacing);

}  // namespace volcast::scene
