#pragma once
// One entry per compositing mode: its kernel, how it classifies samples, what it reads beyond the common
// bindings, what bounds the light one ray returns, and the specialization constants a scene's settings
// set. Adding a mode (or a lit variant of one) touches its entry, its kernel and its tests.
#include <cstdint>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>
#include <glm/vec4.hpp>

#include "gpu/pipeline.h"
#include "scene/scene.h"

namespace volcast::render {

// What a frame's kernel compiles in (-v reports it).
struct KernelVariant {
    scene::Mode mode = scene::Mode::dvr;
    scene::Projection projection = scene::Projection::perspective;
    bool early_termination = true;
    // Skip bricks that cannot change a ray: dvr, those the occupancy grid marks empty; iso, those wholly on
    // one side of every surface; mip/minip, those that cannot beat the extremum so far.
    bool skip_empty = false;
    bool lit = false;               // Blinn-Phong shading (dvr, iso)
    bool preintegrated = false;     // dvr: pre-integrated classification
    bool gradient_texture = false;  // dvr: gradients from a texture of central differences (RendererOptions)
    bool split_texture = false;     // the volume texture holds chunks of a volume too long for one image
    bool sparse_bricks = false;     // the volume texture is a sparse volume's brick atlas
    bool native_texels = false;     // the volume's texels are in its own 8 or 16 bits (read exactly, by texel)
    bool voxel_buffer = false;      // voxels from a texel buffer, not the texture (RendererOptions::voxel_buffer)
    int corners_per_texel = 0;      // with voxel_buffer: an 8- or 16-bit volume's corner texels (render/gpu_volume.h)
    bool cell_reach = false;        // mip, minip with voxel_buffer: cells passed by their corners' extreme
    bool adaptive_steps = false;    // dvr: coarser steps where the transmittance is low (adaptive_steps())
};

enum class Classification : std::uint8_t {
    per_step,   // a table of one step's emission and transmittance, rebuilt whenever the step changes (dvr)
    per_value,  // the transfer function itself, one lookup per value (mip, minip, average; iso colours)
};

enum class Skipping : std::uint8_t {
    occupancy,     // bricks the step table leaves transparent (dvr): worth it only when some are
    brick_ranges,  // bricks a cell walk cannot be changed by (iso, mip, minip)
    none,          // average: every sample counts
};

// What a kernel writes for a ray that sees no volume, per plane (glsl/lib/output.glsl): colour, the AOV
// plane (Z, T, value) and the normal plane.
struct MissPixels {
    glm::vec4 color{0.0f}, aov{0.0f}, normal{0.0f};
};

struct KernelEntry {
    scene::Mode mode;
    std::span<const std::uint32_t> spirv;
    Classification classification;
    Skipping skipping;
    bool terminates_early;  // stops a ray once its transmittance is negligible
    // The probe's difference (frame at h minus probe at h/2) times this estimates the frame's error: 4/3 is
    // Richardson's factor for the second-order marches (midpoint rule); extrema refined between samples
    // and exact iso hits take the difference itself.
    double probe_error_factor;
    // The probe also takes, per block, the frame's pixel of greatest contrast, where a march's error
    // concentrates (glsl/lib/probe_pixel.glsl). The cell walks are exact: their probes measure rounding.
    bool contrast_probe;
    // The brightest light one unit of opacity can send back: bounds what early termination drops.
    double (*max_emission)(const scene::TransferFunction& tf, const scene::RenderSettings& settings);
    // The mode's own specialization constants (the common ones are set by the renderer).
    void (*add_constants)(const scene::RenderSettings& settings, const KernelVariant& variant,
                          std::vector<gpu::SpecializationConstant>& constants);
    // The kernel's misses, in its own float arithmetic: the renderer writes them itself to the pixels outside
    // the box's footprint instead of running the kernel there (tests/gpu/test_footprint.cpp holds the two
    // to the same bits).
    MissPixels (*miss)(const scene::RenderSettings& settings);
};

const KernelEntry& kernel_entry(scene::Mode mode);

// The descriptor types of every binding, in binding order, from glsl/shared/layout.h's list.
std::span<const VkDescriptorType> kernel_bindings();

}  // namespace volcast::render
