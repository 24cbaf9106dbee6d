#pragma once
// Lowers a scene's volume, transfer function and settings onto the GPU once, then renders frames for
// cameras. The only place that fills the shared parameter block (glsl/shared/layout.h) and the only place
// that picks a kernel variant: each feature a scene does not use is a specialization constant set off.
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
    double dispatch_ms = 0.0;   // GPU time of the kernel (timestamp queries; host time where unsupported)
    double total_ms = 0.0;      // parameters + dispatch + readback, on the host clock
};

struct KernelVariant {
    scene::Mode mode = scene::Mode::dvr;
    scene::Projection projection = scene::Projection::perspective;
    bool early_termination = true;
};

// The parameter block for one frame: camera basis in double precision, then rounded once to float.
gpu_layout::DvrParams make_params(const scene::Camera& camera, const scene::RenderSettings& settings,
                                  glm::dvec3 extent, double step_world, double early_termination,
                                  const GpuVolume& volume, const TransferTable& table);

class Renderer {
public:
    // Builds and warms the pipeline so the first frame pays no compilation.
    Renderer(gpu::Context& context, const volume::Volume& volume, const scene::TransferFunction& tf,
             const scene::RenderSettings& settings, scene::Projection projection);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    Frame render(const scene::Camera& camera, FrameTiming* timing = nullptr);

    const KernelVariant& variant() const { return variant_; }
    double early_termination() const { return early_termination_; }
    double step_world() const { return step_world_; }

    // Samples the kernel takes for this camera without early termination (host-side count of the same
    // chords and steps), for throughput figures.
    std::uint64_t count_samples(const scene::Camera& camera) const;

private:
    void write_params(const scene::Camera& camera);

    gpu::Context& context_;
    scene::RenderSettings settings_;
    KernelVariant variant_;
    glm::dvec3 extent_;
    double step_world_ = 0.0;
    double early_termination_ = 0.0;
    GpuVolume volume_;
    TransferTable table_;
    gpu::Buffer table_buffer_;
    gpu::Image output_image_;
    gpu::Buffer params_;
    gpu::Buffer readback_;
    std::unique_ptr<gpu::ComputePipeline> pipeline_;
    VkQueryPool timestamps_ = VK_NULL_HANDLE;
};

}  // namespace volcast::render
