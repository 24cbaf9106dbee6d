#include "render/kernel_catalogue.h"

#include <algorithm>
#include <array>
#include <bit>
#include <limits>

#include <glm/vec3.hpp>

#include "core/error.h"
#include "render/classification.h"
#include "shared/layout.h"

namespace volcast::shaders {
extern const std::span<const std::uint32_t> dvr;
extern const std::span<const std::uint32_t> projection;
extern const std::span<const std::uint32_t> iso;
}  // namespace volcast::shaders

namespace volcast::render {
namespace {

using Constants = std::vector<gpu::SpecializationConstant>;
constexpr std::uint32_t on(bool flag) { return flag ? 1u : 0u; }

#define VC_AS_DESCRIPTOR_TYPE(binding, type) VK_DESCRIPTOR_TYPE_##type,
#define VC_AS_BINDING_ID(binding, type) binding,
constexpr std::array kBindingTypes = {VC_BINDING_TYPES(VC_AS_DESCRIPTOR_TYPE)};
constexpr std::array kBindingIds = {VC_BINDING_TYPES(VC_AS_BINDING_ID)};
#undef VC_AS_DESCRIPTOR_TYPE
#undef VC_AS_BINDING_ID
// The list's order is the binding ids' order, so a position is an id.
static_assert([] {
    for (std::size_t i = 0; i < kBindingIds.size(); ++i)
        if (kBindingIds[i] != int(i)) return false;
    return true;
}());

double tf_emission(const scene::TransferFunction& tf, const scene::RenderSettings&) { return max_emission(tf); }

// Lit dvr: a step's colour times at most max(1, ka + kd) (the fade mixes the lit and the unlit colour),
// plus at most ks of white per unit of opacity.
double lit_emission(const scene::TransferFunction& tf, const scene::RenderSettings& settings) {
    if (settings.shading != scene::Shading::phong) return max_emission(tf);
    return max_emission(tf) * std::max(1.0, settings.phong.ka + settings.phong.kd) + settings.phong.ks;
}

// What one surface can send back: its colour under the brightest possible Phong term.
double surface_emission(const scene::TransferFunction& tf, const scene::RenderSettings& settings) {
    double bound = 0.0;
    for (const auto& surface : settings.isosurfaces) {
        const glm::dvec3 c = surface.color ? *surface.color : glm::dvec3(evaluate_transfer_function(tf, surface.value));
        const double brightest = std::max({c.r, c.g, c.b});
        bound = std::max(bound, settings.shading == scene::Shading::phong
                                    ? brightest * (settings.phong.ka + settings.phong.kd) + settings.phong.ks
                                    : brightest);
    }
    return bound;
}

void dvr_constants(const scene::RenderSettings& settings, const KernelVariant& variant, Constants& constants) {
    constants.push_back({VC_SPEC_EARLY_TERMINATION, on(variant.early_termination)});
    constants.push_back({VC_SPEC_AOV_DEPTH, on(settings.aovs.depth)});
    constants.push_back({VC_SPEC_AOV_TRANSMITTANCE, on(settings.aovs.transmittance)});
    constants.push_back({VC_SPEC_SKIP_EMPTY, on(variant.skip_empty)});
    constants.push_back({VC_SPEC_PHONG, on(settings.shading == scene::Shading::phong)});
    constants.push_back({VC_SPEC_DIRECTIONAL_LIGHT, on(settings.light.has_value())});
    constants.push_back({VC_SPEC_PREINTEGRATED, on(settings.classification == scene::Classification::preintegrated)});
    constants.push_back({VC_SPEC_JITTER, on(settings.jitter.has_value())});
    constants.push_back({VC_SPEC_EXACT_RECONSTRUCTION,
                         on(settings.reconstruction == scene::Reconstruction::exact || variant.native_texels)});
    constants.push_back({VC_SPEC_GRADIENT_TEXTURE, on(variant.gradient_texture)});
    constants.push_back({VC_SPEC_ADAPTIVE_STEPS, on(variant.adaptive_steps)});
}

void iso_constants(const scene::RenderSettings& settings, const KernelVariant& variant, Constants& constants) {
    constants.push_back({VC_SPEC_EARLY_TERMINATION, on(variant.early_termination)});
    constants.push_back({VC_SPEC_ISO_COUNT, std::uint32_t(settings.isosurfaces.size())});
    constants.push_back({VC_SPEC_PHONG, on(settings.shading == scene::Shading::phong)});
    constants.push_back({VC_SPEC_DIRECTIONAL_LIGHT, on(settings.light.has_value())});
    constants.push_back({VC_SPEC_AOV_DEPTH, on(settings.aovs.depth)});
    constants.push_back({VC_SPEC_AOV_VALUE, on(settings.aovs.value)});
    constants.push_back({VC_SPEC_AOV_NORMAL, on(settings.aovs.normal)});
    constants.push_back({VC_SPEC_SKIP_EMPTY, on(variant.skip_empty)});
}

template <std::uint32_t kProjectionMode>
void projection_constants(const scene::RenderSettings& settings, const KernelVariant& variant, Constants& constants) {
    constants.push_back({VC_SPEC_AOV_VALUE, on(settings.aovs.value)});
    constants.push_back({VC_SPEC_PROJECTION_MODE, kProjectionMode});
    constants.push_back({VC_SPEC_VALUE_RANGE, on(settings.value_range.has_value())});
    constants.push_back({VC_SPEC_EXACT_RECONSTRUCTION,
                         on(settings.reconstruction == scene::Reconstruction::exact || variant.native_texels)});
    constants.push_back({VC_SPEC_SKIP_EMPTY, on(variant.skip_empty)});
}

// Each as its kernel computes a pixel no ray step reached (radiance 0, transmittance 1), so that the
// same float operations give the same bits.
constexpr float kInfinity = std::numeric_limits<float>::infinity();
glm::vec4 background(const scene::RenderSettings& s) { return glm::vec4(s.background); }

MissPixels dvr_miss(const scene::RenderSettings& s) {
    const glm::vec4 bg = background(s);
    const float transmittance = 1.0f, alpha = 0.0f;
    MissPixels m;
    m.color = glm::vec4(glm::vec3(0.0f) + transmittance * glm::vec3(bg), alpha + transmittance * bg.a);
    m.aov = glm::vec4(kInfinity, 1.0f - alpha, 0.0f, 0.0f);  // Z not reached; T: 1 - alpha where T >= 0.5
    return m;
}

template <int Projection>
MissPixels projection_miss(const scene::RenderSettings& s) {
    const glm::vec4 color(0.0f);
    MissPixels m;
    m.color = color + (1.0f - color.a) * background(s);
    // Where no value is seen: -inf for MIP, +inf for MinIP, NaN for the average.
    const float none = Projection == VC_PROJECTION_MAXIMUM   ? -kInfinity
                       : Projection == VC_PROJECTION_MINIMUM ? kInfinity
                                                             : std::bit_cast<float>(0x7fc00000u);
    m.aov = glm::vec4(0.0f, 0.0f, none, 0.0f);
    return m;
}

MissPixels iso_miss(const scene::RenderSettings& s) {
    const glm::vec4 bg = background(s);
    const float transmittance = 1.0f;
    MissPixels m;
    m.color = glm::vec4(glm::vec3(0.0f) + transmittance * glm::vec3(bg), 1.0f - transmittance + transmittance * bg.a);
    m.aov = glm::vec4(kInfinity, 0.0f, std::bit_cast<float>(0x7fc00000u), 0.0f);  // Z, -, first value: none
    return m;
}

}  // namespace

const KernelEntry& kernel_entry(scene::Mode mode) {
    using scene::Mode;
    static const std::array<KernelEntry, 5> catalogue = {{
        {Mode::dvr, shaders::dvr, Classification::per_step, Skipping::occupancy, true, 4.0 / 3.0, true, lit_emission,
         dvr_constants, dvr_miss},
        {Mode::mip, shaders::projection, Classification::per_value, Skipping::brick_ranges, false, 1.0, false,
         tf_emission, projection_constants<VC_PROJECTION_MAXIMUM>, projection_miss<VC_PROJECTION_MAXIMUM>},
        {Mode::minip, shaders::projection, Classification::per_value, Skipping::brick_ranges, false, 1.0, false,
         tf_emission, projection_constants<VC_PROJECTION_MINIMUM>, projection_miss<VC_PROJECTION_MINIMUM>},
        {Mode::average, shaders::projection, Classification::per_value, Skipping::none, false, 4.0 / 3.0, true,
         tf_emission, projection_constants<VC_PROJECTION_AVERAGE>, projection_miss<VC_PROJECTION_AVERAGE>},
        {Mode::iso, shaders::iso, Classification::per_value, Skipping::brick_ranges, true, 1.0, false, surface_emission,
         iso_constants, iso_miss},
    }};
    for (const KernelEntry& entry : catalogue)
        if (entry.mode == mode) return entry;
    throw RuntimeError("internal: no kernel for mode " + std::string(scene::to_string(mode)));
}

std::span<const VkDescriptorType> kernel_bindings() { return kBindingTypes; }

}  // namespace volcast::render
