#pragma once
// Lowers a scene's volume, transfer function and settings onto the GPU once, then renders frames for
// cameras. The only place that fills the shared parameter block (glsl/shared/layout.h) and the only place
// that picks a kernel variant: each feature a scene does not use is a specialization constant set off.
//
// Every frame also carries an estimate of its own error: a probe re-renders one pixel in every 8x8
// block at half the step, and Richardson extrapolation of the second-order march turns the difference
// into an estimate of the frame's distance from the exact integral (about 3% extra work).
#include <cstdint>
#include <memory>

#include <vulkan/vulkan.h>

#include "core/frame.h"
#include "gpu/context.h"
#include "gpu/pipeline.h"
#include "gpu/resources.h"
#include "render/classification.h"
#include "render/gpu_volume.h"
#include "scene/scene.h"
#include "shared/layout.h"
#include "volume/volume.h"

namespace volcast::render {

struct FrameTiming {
    double dispatch_ms = 0.0;   // GPU time of the frame's kernel (timestamps; host time where unsupported)
    double total_ms = 0.0;      // parameters + dispatches + readback, on the host clock
};

// The march's estimated error against the exact emission-absorption integral, over RGBA.
struct ErrorEstimate {
    double rms = 0.0;
    double max = 0.0;
    std::uint32_t pixels = 0;           // probe pixels it rests on
    double early_termination = 0.0;     // bound on what early termination may add (not in rms/max)
};

struct KernelVariant {
    scene::Mode mode = scene::Mode::dvr;
    scene::Projection projection = scene::Projection::perspective;
    bool early_termination = true;
};

// Which pixels a dispatch renders: (gid * stride + offset), so a probe can take a sparse subset.
struct PixelGrid {
    std::uint32_t stride = 1;
    std::uint32_t offset = 0;
    std::uint32_t width = 0;    // pixels of the grid in x and y
    std::uint32_t height = 0;
};

// The parameter block for one dispatch: camera basis in double precision, then rounded once to float.
gpu_layout::MarchParams make_params(const scene::Camera& camera, const scene::RenderSettings& settings,
                                  glm::dvec3 extent, double step_world, double early_termination,
                                  const GpuVolume& volume, const TransferTable& table, const PixelGrid& grid);

// Throws InputError (naming the JSON pointer) when the settings ask what no kernel can do for this
// volume, e.g. more samples per ray than a shader loop may take. Needs no device: `validate` uses it.
void check_feasible(const volume::Volume& volume, const scene::RenderSettings& settings);

class Renderer {
public:
    // Builds and warms the pipeline so the first frame pays no compilation.
    Renderer(gpu::Context& context, const volume::Volume& volume, const scene::TransferFunction& tf,
             const scene::RenderSettings& settings, scene::Projection projection);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    Frame render(const scene::Camera& camera, FrameTiming* timing = nullptr, ErrorEstimate* error = nullptr);

    // Takes up the numeric settings an animation may change between frames: the step (DVR step tables
    // are rebuilt) and the isovalues. Everything else must stay as the renderer was built.
    void update(const scene::RenderSettings& settings);

    const KernelVariant& variant() const { return variant_; }
    double early_termination() const { return early_termination_; }
    double step_world() const { return step_world_; }

    // Samples the kernel takes for this camera without early termination (host-side count of the same
    // chords and steps), for throughput figures.
    std::uint64_t count_samples(const scene::Camera& camera) const;

private:
    // One dispatch's own resources: its step, table, parameters, output and readback.
    struct Pass {
        double step_world = 0.0;
        PixelGrid grid;
        TransferTable table;
        gpu::Buffer table_buffer;
        gpu::Buffer params;
        gpu::Image output;
        gpu::Buffer readback;
        gpu::Image aov;             // x = Z, y = T, z = value; 1x1 and never written without AOVs
        gpu::Buffer aov_readback;
        gpu::Image normal;          // xyz = N (iso); 1x1 and never written without it
        gpu::Buffer normal_readback;
        std::uint32_t set = 0;   // descriptor set of the pipeline
    };
    void init_pass(Pass& pass, const scene::TransferFunction& tf, std::uint32_t set);
    void write_iso_params();
    void record_pass(VkCommandBuffer cmd, const Pass& pass, bool timed) const;
    ErrorEstimate estimate_error(const Frame& frame) const;

    gpu::Context& context_;
    scene::RenderSettings settings_;
    scene::TransferFunction tf_;
    volume::Volume geometry_;   // dims and spacing of the volume (no voxels), for feasibility checks
    KernelVariant variant_;
    glm::dvec3 extent_;
    double step_world_ = 0.0;
    double early_termination_ = 0.0;
    double max_emission_ = 0.0;
    GpuVolume volume_;
    gpu::Buffer iso_params_;    // IsoParams (iso), a placeholder otherwise
    Pass frame_pass_;
    Pass probe_pass_;
    std::unique_ptr<gpu::ComputePipeline> pipeline_;
    VkQueryPool timestamps_ = VK_NULL_HANDLE;
};

}  // namespace volcast::render
