#pragma once
// Lowers a scene's volume, transfer function and settings onto the GPU once, then renders frames for
// cameras. The only place that fills the shared parameter block (glsl/shared/layout.h) and the only place
// that picks a kernel variant: each feature a scene does not use is a specialization constant set off.
//
// Every frame also carries an estimate of its own error: a probe re-renders one pixel in every 8x8
// block at half the step, and Richardson extrapolation of the second-order march turns the difference
// into an estimate of the frame's distance from the exact integral (about 3% extra work).
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/frame.h"
#include "gpu/context.h"
#include "gpu/pipeline.h"
#include "gpu/resources.h"
#include "render/classification.h"
#include "render/gpu_volume.h"
#include "render/kernel_catalogue.h"
#include "render/march_params.h"
#include "scene/scene.h"
#include "shared/layout.h"
#include "volume/volume.h"

namespace volcast::render {

struct FrameTiming {
    double dispatch_ms = 0.0;  // GPU time of the frame's kernel (timestamps; total_ms where unsupported)
    // What the frame added to the wall clock: from its submission, or from the frame before it being read
    // back when that came later (frames in flight overlap), to its own readback. Over a sequence they sum
    // to the time from the first submission to the last readback.
    double total_ms = 0.0;
};

// The march's estimated error against the exact emission-absorption integral, over RGBA.
struct ErrorEstimate {
    double rms = 0.0;
    double max = 0.0;
    std::uint32_t pixels = 0;  // probe pixels it rests on: the centre of every 8x8 block
    // Of a whole frame (not a trial of the probe's pixels alone) of a mode that marches in steps, the max
    // also covers the pixel of greatest contrast in every 8x8 block in the box's footprint
    // (KernelEntry::contrast_probe): this many.
    std::uint32_t contrast_pixels = 0;
    double early_termination = 0.0;  // bound on what early termination may add (not in rms/max)
};

// "dvr, perspective, early termination on, empty-space skipping on (35.0% of the bricks empty ...)": what
// -v says of the kernel a scene compiled. `occupied` is Renderer::occupied_fraction().
std::string describe(const KernelVariant& variant, double occupied);

// How the renderer may go about a scene; none of it changes the image.
struct RendererOptions {
    // Empty-space skipping: dvr, where the transfer function leaves any brick exactly transparent; iso,
    // mip and minip always.
    bool empty_space_skipping = true;
    // A second frame in flight only while one frame's images and readbacks take at most this much
    // (512x512 takes 8 MiB; 4096x4096 with AOVs 1 GiB or more, which a second copy may not afford).
    std::size_t second_frame_budget = std::size_t(256) << 20;
    // dvr that needs gradients (lit, or a 2-D TF) with fast reconstruction: read them from a texture of the
    // voxels' central differences (16 bytes per voxel, when the device has room) in one fetch instead of
    // six; the same image to float rounding (glsl/kernels/dvr.comp, central_gradient).
    bool gradient_texture = true;
    // Below the device's 3-D image limit: volumes longer than this along an axis are split into chunks
    // (render/gpu_volume.h), as the device's limit would split them. 0: the device's limit. For tests.
    std::uint32_t max_image_3d = 0;
    // An 8- or 16-bit volume in its own texel width even when float32 would fit (render/gpu_volume.h,
    // TexelFormat). For tests.
    bool native_texels = false;
    // The kernel runs only on the workgroups the volume box can be seen from (render/march_params.h,
    // box_footprint); the other pixels are copied from a row of the kernel's misses (a frame's pass) or
    // left out (the contrast probe's blocks). The same image and estimate (rms, max) bit for bit. The error probe and a
    // trial, which ride in one dispatch with a second grid, run whole. Off: for tests and benchmarks.
    bool box_footprint = true;
    // Iso, mip and minip read voxels from a texel buffer instead of the texture (render/gpu_volume.h,
    // upload_volume) where the float32 texels fit one, and so do dvr and average of an 8- or 16-bit volume, as
    // its corner texels. Default: on a CPU device (lavapipe), where its fetch costs less than one from the 3-D
    // texture; GPUs keep the texture and its cache. The same image bit for bit (dvr and average: the image of
    // exact reconstruction, whichever the scene asks for).
    std::optional<bool> voxel_buffer;
    // The contrast probe reads its frame's pixels as texels where the device's texel buffers hold them all,
    // from the storage buffer otherwise. Off: the storage buffer, as a frame past the limit would. For tests.
    bool frame_texels = true;
};

// What no kernel can do for this volume, e.g. more samples per ray than a shader loop may take: the
// scene value at fault and why. Needs no device.
struct Infeasible {
    enum class Setting : std::uint8_t { step, volume_dims } setting;  // which one is at fault
    std::string reason;
};
std::optional<Infeasible> find_infeasible(const volume::Volume& volume, const scene::RenderSettings& settings);
// Throws InputError saying why: the renderer's own precondition (prepare_job judges scenes first, and
// names the scene's key).
void check_feasible(const volume::Volume& volume, const scene::RenderSettings& settings);

// A frame to render: its number in the sequence (handed back with it by collect()), its camera, and
// whether to probe its error.
struct FrameRequest {
    std::int64_t frame = 0;
    scene::Camera camera;
    bool probe_error = true;
};

// A frame read back from the device, with what it was marched with.
struct RenderedFrame {
    std::int64_t number = 0;         // FrameRequest::frame
    scene::RenderSettings settings;  // as rendered: the step and isovalues update() gave it
    double early_termination = 0.0;  // the transmittance at which its rays stopped (0: never)
    Frame frame;
    FrameTiming timing;
    std::optional<ErrorEstimate> error;  // when it was asked for at submit()
    double step_world = 0.0;
    // Samples the kernel took, after early termination and skipping: classified steps (dvr), fetched
    // step ends (average), cells whose corners were read (mip, minip, iso).
    std::uint64_t samples_taken = 0;
};

class Renderer {
public:
    // Frames that may be on the device at once: while one renders, the host reads back, judges and
    // encodes the one before. Two hide the host's work behind the device's; more only add memory. A
    // frame whose images pass RendererOptions::second_frame_budget keeps one (frames_in_flight()).
    static constexpr std::size_t kMaxFramesInFlight = 2;

    // Builds and warms the pipeline so the first frame pays no compilation.
    Renderer(gpu::Context& context, const volume::Volume& volume, const scene::TransferFunction& tf,
             const scene::RenderSettings& settings, scene::Projection projection, RendererOptions options = {});
    ~Renderer();  // waits for the frames in flight
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Queues a frame with the current settings and returns at once. At most frames_in_flight() frames
    // may wait for collect(); submitting one more is a logic error.
    void submit(const FrameRequest& request);
    void submit(const scene::Camera& camera, bool probe_error = true) { submit({0, camera, probe_error}); }
    // Waits for the oldest frame submitted and not yet collected, and reads it back.
    RenderedFrame collect();
    std::size_t in_flight() const { return in_flight_; }
    std::size_t frames_in_flight() const { return frames_in_flight_; }

    // One frame start to finish (submit + collect), with nothing else in flight.
    Frame render(const scene::Camera& camera, FrameTiming* timing = nullptr, ErrorEstimate* error = nullptr);

    // The error estimate a frame of `camera` (numbered `frame`, for its jitter) would carry at the current
    // settings, from the probe's pixels alone: the frame's pass runs on the probe's grid only, then the
    // probe, on a slot of their own, so frames in flight are not disturbed. Equal, bit for bit, to what
    // the whole frame's estimate will be (about 1/20 of its work). Waits for the device.
    // With `whole_frame`, the trial renders the whole frame and the contrast probe too: the estimate the frame
    // will carry, max included (a trial of the probe's pixels alone has the frame's rms, and a max that
    // may be lower: it cannot see where the frame's contrast is).
    ErrorEstimate estimate(const scene::Camera& camera, std::int64_t frame = 0, bool whole_frame = false);

    // Takes up the numeric settings an animation may change between frames: the step (DVR step tables
    // are rebuilt) and the isovalues, for the frames submitted from now on. Everything else must stay as
    // the renderer was built.
    void update(const scene::RenderSettings& settings);

    const KernelVariant& variant() const { return variant_; }
    // What the volume takes on the device (render/gpu_volume.h, describe_residency).
    std::string residency() const { return describe_residency(volume_); }
    double early_termination() const { return early_termination_; }
    double step_world() const { return step_world_; }
    // Fraction of the occupancy grid's bricks that the frame's kernel cannot step over (1 without skipping).
    double occupied_fraction() const { return occupied_fraction_; }
    // Whether the contrast probe reads its frame's pixels as texels (RendererOptions::frame_texels).
    bool frame_texels() const { return frame_texels_; }
    // What creating the kernel's pipeline took, the driver's compile included (the warm-up dispatch): most
    // of a short job's start-up on a CPU device.
    double pipeline_ms() const { return pipeline_ms_; }

private:
    // One dispatch's own resources: its step, table, parameters, output and readback.
    struct Pass {
        double step_world = 0.0;
        PixelGrid grid;
        // dvr: its step table; the per-value kernels: the TF's points (points_). Shared with the step tables
        // kept (StepTables) and the other passes of the same step.
        std::shared_ptr<const TransferTable> table;
        gpu::StagedBuffer table_buffer;
        gpu::TexelView table_view;      // the kernels read the table through it (rgba32f texels)
        gpu::StagedBuffer occupancy;    // per brick of the volume, from this pass's table (dvr)
        gpu::TexelView occupancy_view;  // r32ui
        gpu::Buffer params;
        // The pixels, written by the kernel and read by the host where they are (glsl/lib/output.glsl).
        gpu::Buffer readback;
        gpu::Buffer aov_readback;     // x = Z, y = T, z = value; one pixel, never written, without AOVs
        gpu::Buffer normal_readback;  // xyz = N (iso); one pixel, never written, without it
        gpu::Buffer counters;         // samples taken, two words (glsl/lib/counters.glsl)
        std::uint32_t set = 0;        // descriptor set of the pipeline
        GroupRect footprint;          // the workgroups that may see the box this frame (write_params)
        gpu::Buffer miss_row;         // one row of the kernel's misses per plane: colour, AOV, normal
        // The error probe of a whole frame also carries the contrast probe, at the same step: its grid's
        // workgroups are dispatched after the pass's own rows (glsl/lib/output.glsl), its colours follow
        // the probe's in the planes and its chosen pixels follow those. Empty (width 0) in any other pass.
        PixelGrid contrast_grid{1, 0, 0, 0};
        GroupRect contrast_footprint;  // of contrast_grid's workgroups, those that may see the box
        // A trial's probe (estimate() over the probe's pixels) carries the frame's pass over the same pixels
        // in the same way, at the frame's step: its table and occupancy grid follow the probe's in the
        // pass's buffers. Empty (width 0) in any other pass.
        PixelGrid coarse_grid{1, 0, 0, 0};
        std::shared_ptr<const TransferTable> coarse_table;
        double coarse_step_world = 0.0;
        std::uint32_t coarse_occupancy_base = 0;  // its occupancy grid's first brick in the pass's buffer
        const PixelGrid& second_grid() const { return contrast_grid.width > 0 ? contrast_grid : coarse_grid; }
        std::size_t pixels() const {
            return std::size_t(grid.width) * grid.height + std::size_t(second_grid().width) * second_grid().height;
        }
    };
    // Everything one frame in flight owns, so the next frame never touches it before it is collected.
    struct Slot {
        Pass frame;
        Pass probe;                      // with the contrast probe in it, where contrast_probe
        gpu::TexelView frame_texels;     // what the contrast probe reads the frame's colours through
        bool contrast_probe = false;     // whether it runs with the probe: whole frames of the marching modes
        bool coarse_in_probe = false;    // a trial over the probe's pixels: its frame pass is in the probe's
        gpu::Buffer iso_params;          // IsoParams (iso), a placeholder otherwise
        double step = 0.0;               // the settings' step its tables were built for
        std::vector<double> isovalues;   // the isovalues its IsoParams hold
        bool probed = false;             // whether the probe ran with the frame
        std::int64_t number = 0;         // the frame's number in its sequence
        scene::RenderSettings settings;  // what it was submitted with
        std::uint32_t first_query = 0;   // its two timestamps
        std::chrono::steady_clock::time_point submitted;
        std::unique_ptr<gpu::CommandStream> commands;  // last: destroyed (waited for) first
    };
    void init_pass(Pass& pass, std::uint32_t set);
    using SharedTable = std::shared_ptr<const TransferTable>;
    void init_slots(const SharedTable& frame_table, const SharedTable& probe_table, std::size_t second_frame_budget);
    // Slot `index` (its descriptor sets 2 index and 2 index + 1), the frame's pass over `frame_grid`.
    void init_slot(Slot& slot, std::size_t index, const PixelGrid& frame_grid, const SharedTable& frame_table,
                   const SharedTable& probe_table);
    // One pixel per `block` x `block` block, its centre.
    PixelGrid probe_grid(std::uint32_t block) const;
    void write_params(Slot& slot, const scene::Camera& camera, std::int64_t frame) const;
    // Records the slot's staged tables, its frame pass (timestamped when `timed`) and, with `probe`, the
    // error probe, and submits them.
    void submit_slot(Slot& slot, bool timed, bool probe);
    void warm_up();
    // The occupancy grid of a step table for steps of `step_world`.
    std::vector<std::uint32_t> occupancy_for(const TransferTable& table, double step_world) const;
    // dvr: the table of one step of `step_world`: post-classified or pre-integrated, as the settings say.
    TransferTable step_table(double step_world) const;
    // A step's table and occupancy grid, built once: a tolerance's trials come back to the same steps (the
    // search starts every frame from one step, and the frame renders at one of its trials' steps), and so
    // does a sequence. Most recently used first; the oldest go past kStepTablesBytes.
    struct StepTables {
        double step_world = 0.0;
        std::shared_ptr<const TransferTable> table;
        std::optional<std::vector<std::uint32_t>> occupancy;  // made when first asked for
        std::optional<std::vector<std::uint32_t>> radii;      // empty_radii of it, what the kernel reads
    };
    // The reference holds until the next call.
    StepTables& tables_for(double step_world);
    const std::vector<std::uint32_t>& occupancy_of(StepTables& tables);
    const std::vector<std::uint32_t>& empty_radii_of(StepTables& tables);
    bool preintegrated() const {
        return settings_.mode == scene::Mode::dvr && settings_.classification == scene::Classification::preintegrated;
    }
    void prepare(Slot& slot);
    void write_iso_params(Slot& slot);
    void record_pass(VkCommandBuffer cmd, const Pass& pass, const Slot& slot, bool timed) const;
    // After the frame's pass: the error probe, and the contrast probe in the same dispatch, which reads
    // the frame's colours.
    void record_probe(VkCommandBuffer cmd, const Slot& slot) const;
    // The pass's kernel over its footprint's workgroups, and the misses copied to the pixels around them.
    void record_dispatches(VkCommandBuffer cmd, const Pass& pass) const;
    // From the probe's pixels and the frame's at the same places (grid coordinates), and with the contrast
    // probe the frame's pixel at image coordinates.
    ErrorEstimate estimate_error(const Slot& slot,
                                 const std::function<glm::vec4(std::uint32_t, std::uint32_t)>& coarse_at,
                                 const std::function<glm::vec4(std::uint32_t, std::uint32_t)>& frame_at) const;

    gpu::Context& context_;
    scene::RenderSettings settings_;
    scene::TransferFunction tf_;
    TransferPoints points_;                // the TF's points, for the kernels that evaluate it per value
    volume::Volume geometry_;              // dims and spacing of the volume (no voxels), for feasibility checks
    const KernelEntry* kernel_ = nullptr;  // the catalogue's entry for the mode
    KernelVariant variant_;
    glm::dvec3 extent_;
    BoxPlacement placement_;  // where the file puts the box (volume::Volume::centre, rotation)
    double step_world_ = 0.0;
    double early_termination_ = 0.0;
    double max_emission_ = 0.0;
    double occupied_fraction_ = 1.0;
    double pipeline_ms_ = 0.0;
    std::uint32_t preintegration_resolution_ = 0;  // dvr, preintegrated: table entries per axis
    GpuVolume volume_;
    gpu::Image gradient_;           // VariantKernel::gradient_texture only
    gpu::TexelBuffer brick_range_;  // (min, max) texel per brick, widened by a few ulps (iso, mip, minip)
    gpu::TexelBuffer cell_reach_;   // KernelVariant::cell_reach (render/gpu_volume.h); one placeholder otherwise
    // Whether the contrast probe reads the frame's pixels as texels (at most maxTexelBufferElements of them);
    // the one texel bound in their place otherwise.
    bool frame_texels_ = false;
    gpu::TexelBuffer no_frame_texels_;
    std::unique_ptr<gpu::ComputePipeline> pipeline_;
    bool box_footprint_ = true;  // RendererOptions::box_footprint
    VkQueryPool timestamps_ = VK_NULL_HANDLE;
    std::array<Slot, kMaxFramesInFlight> slots_;  // after what their frames use: destroyed first
    std::list<StepTables> step_tables_;
    std::unique_ptr<Slot> trial_;                        // estimate()'s, made on its first call
    std::unique_ptr<Slot> whole_trial_;                  // estimate(.., whole_frame)'s, likewise
    std::size_t frames_in_flight_ = kMaxFramesInFlight;  // slots in use
    std::size_t next_slot_ = 0;                          // where the next submit() goes
    std::size_t in_flight_ = 0;  // submitted, not collected; the oldest is next_slot_ - in_flight_
    std::optional<std::chrono::steady_clock::time_point> last_collected_;
};

}  // namespace volcast::render
