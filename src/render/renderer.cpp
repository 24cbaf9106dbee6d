#include "render/renderer.h"

#include "render/march_params.h"
#include "render/preintegration.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "core/error.h"
#include "scene/camera_path.h"

namespace volcast::render {
namespace {

// 8x8 invocations per workgroup: on lavapipe 4x4 doubles the frame time (per-group overhead); 16x16 and
// 32x32 measured no better than 8x8 within the noise of this machine.
constexpr std::uint32_t kLocalSize = 8;
// Workgroups along an axis of `invocations`.
constexpr std::uint32_t workgroups(std::uint32_t invocations) { return (invocations + kLocalSize - 1) / kLocalSize; }
// The error probe renders one pixel per kProbeStride x kProbeStride block: 1/64 of the pixels at twice
// the samples (on lavapipe it costs more than that share: docs/rendering.md, "How accurate each frame is").
constexpr std::uint32_t kProbeStride = 8;
// The contrast probe takes the pixel of greatest contrast in each kContrastBlock x kContrastBlock block
// (glsl/lib/probe_pixel.glsl). At 16 (1/256 of the pixels) it missed a random volume's worst pixels by 3x.
constexpr std::uint32_t kContrastBlock = 8;
// lavapipe (llvmpipe) stops every shader loop after this many iterations without telling anyone.
constexpr std::uint32_t kMaxStepsPerRay = 65535;
// Entries in the step table across the TF's value range (see TransferTable): 1 MiB, nearest lookup.
constexpr std::size_t kTableResolution = 65536;
// What the step tables kept for the steps a frame's search and a sequence come back to may take: sixteen
// four-level adaptive tables (4 MiB each), or four pre-integrated ones of 1024^2.
constexpr std::size_t kStepTablesBytes = std::size_t(64) << 20;

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::optional<Infeasible> find_infeasible(const volume::Volume& volume, const scene::RenderSettings& settings) {
    // lavapipe ends any shader loop after 65535 iterations: refuse what a ray could not finish.
    if (settings.mode == scene::Mode::iso || settings.mode == scene::Mode::mip || settings.mode == scene::Mode::minip) {
        // These walk cells, not steps: one iteration per cell a ray crosses.
        const double cells = double(volume.dims[0] + volume.dims[1] + volume.dims[2] + 3);
        if (!(cells <= double(kMaxStepsPerRay)))
            return Infeasible{Infeasible::Setting::volume_dims,
                              "this mode walks up to " + std::to_string(std::int64_t(cells)) +
                                  " cells per ray in this volume; a ray may take at most " +
                                  std::to_string(kMaxStepsPerRay)};
        return std::nullopt;
    }
    // The error probe marches at half the step, hence the factor 2.
    const double min_spacing = std::min({volume.spacing.x, volume.spacing.y, volume.spacing.z});
    const double longest_chord = glm::length(volume.extent());
    const double steps_per_ray = 2.0 * std::ceil(longest_chord / (settings.step * min_spacing)) + 2.0;
    if (!(steps_per_ray <= double(kMaxStepsPerRay))) {
        char text[256];
        std::snprintf(text, sizeof text,
                      "a step of %g voxels needs up to %.3g samples on a ray across this volume; a "
                      "ray may take at most %u: use a step of at least %.3g",
                      settings.step, steps_per_ray, kMaxStepsPerRay,
                      settings.step * steps_per_ray / double(kMaxStepsPerRay));
        return Infeasible{Infeasible::Setting::step, text};
    }
    return std::nullopt;
}

void check_feasible(const volume::Volume& volume, const scene::RenderSettings& settings) {
    if (const auto why = find_infeasible(volume, settings)) throw InputError(why->reason);
}

std::string describe(const KernelVariant& v, double occupied) {
    std::string text = std::string(scene::to_string(v.mode)) + ", " + scene::to_string(v.projection) +
                       (v.preintegrated ? ", pre-integrated" : "") + (v.adaptive_steps ? ", adaptive steps" : "") +
                       (v.lit ? ", phong shading" : "") + (v.gradient_texture ? ", gradient texture" : "") +
                       (v.split_texture ? ", volume texture in chunks" : "") +
                       (v.sparse_bricks ? ", sparse bricks" : "") +
                       (v.native_texels ? ", texels in the volume's own width (read exactly)" : "") +
                       (v.corners_per_texel == 4   ? ", corner quads (read exactly, two fetches a sample)"
                        : v.corners_per_texel == 2 ? ", corner pairs (read exactly, four fetches a sample)"
                                                   : "") +
                       ", early termination " + (v.early_termination ? "on" : "off") + ", empty-space skipping ";
    if (!v.skip_empty) return text + "off";
    if (v.mode != scene::Mode::dvr) return text + "on (bricks that cannot change a ray)";
    char share[96];
    std::snprintf(share, sizeof share, "on (%.1f%% of the %u^3-voxel bricks empty under this transfer function)",
                  100.0 * (1.0 - occupied), kBrickSize);
    return text + share;
}

Renderer::Renderer(gpu::Context& context, const volume::Volume& volume, const scene::TransferFunction& tf,
                   const scene::RenderSettings& settings, scene::Projection projection, RendererOptions options)
    : context_(context), settings_(settings), tf_(tf),
      extent_(volume.extent()), placement_{volume.centre, volume.rotation} {
    geometry_.dims = volume.dims;
    geometry_.spacing = volume.spacing;
    geometry_.min_value = volume.min_value;
    geometry_.max_value = volume.max_value;
    preintegration_resolution_ =
        render::preintegration_resolution(tf, settings.preintegration_resolution, volume.min_value, volume.max_value);
    const double min_spacing = std::min({volume.spacing.x, volume.spacing.y, volume.spacing.z});
    step_world_ = settings.step * min_spacing;
    check_feasible(volume, settings);
    kernel_ = &kernel_entry(settings.mode);
    const KernelEntry& kernel = *kernel_;
    const bool per_step = kernel.classification == Classification::per_step;
    max_emission_ = kernel.max_emission(tf, settings);
    early_termination_ = kernel.terminates_early ? early_termination_threshold(max_emission_, settings) : 0.0;
    variant_ = {settings.mode, projection, early_termination_ > 0.0};
    variant_.lit = (settings.mode == scene::Mode::dvr || settings.mode == scene::Mode::iso) &&
                   settings.shading == scene::Shading::phong;
    variant_.preintegrated = preintegrated();
    variant_.adaptive_steps = adaptive_steps(settings);

    // What the frames need beside the volume, judged before anything is allocated: per slot in flight,
    // the colour plane and the AOV planes, each a full frame of RGBA32F.
    {
        const auto& aovs = settings.aovs;
        const VkDeviceSize plane = VkDeviceSize(settings.width) * settings.height * sizeof(glm::vec4);
        const VkDeviceSize planes =
            1 + (aovs.depth || aovs.transmittance || aovs.value ? 1 : 0) + (aovs.normal ? 1 : 0);
        const volume::VolumeShape shape{volume.dims, volume.type, volume.sparse ? volume.sparse->brick_count() : 0};
        const std::uint32_t image_limit = options.max_image_3d
                                              ? std::min(options.max_image_3d, context.limits().maxImageDimension3D)
                                              : context.limits().maxImageDimension3D;
        // As upload_volume will hold it: float32, or an 8- or 16-bit volume in its own width if it must.
        const auto& memory = context.memory_limits();
        const TexelFormat format =
            volume.sparse ? TexelFormat::float32
                          : choose_texel_format(volume.type,
                                                std::uint64_t(device_volume_bytes(shape, image_limit) / sizeof(float)),
                                                memory.max_allocation, memory.device_local_heap, options.native_texels);
        const auto texture = VkDeviceSize(device_volume_bytes(shape, image_limit, format));
        const VkDeviceSize table_entries =
            preintegrated() ? VkDeviceSize(preintegration_resolution_) * preintegration_resolution_
            : tf.image      ? std::max<VkDeviceSize>(kTableResolution, tf.image->pixels.size())
                            : kTableResolution * (variant_.adaptive_steps ? VC_STEP_LEVELS : 1);
        const VkDeviceSize table_bytes = table_entries * sizeof(glm::vec4);
        gpu::require_memory(context,
                            volume.origin + (volume.sparse ? ": the volume's bricks, as a float32 atlas,"
                                             : format == TexelFormat::float32 ? ": the volume, as a float32 texture,"
                                                                              : ": the volume, in its own width,"),
                            texture, texture);
        gpu::require_memory(context,
                            "a " + std::to_string(settings.width) + "x" + std::to_string(settings.height) + " frame (" +
                                std::to_string(planes) + " image plane(s) and their readbacks) with the volume",
                            plane, texture + 2 * planes * plane + 2 * table_bytes);
    }
    const bool cell_walk =
        settings.mode == scene::Mode::iso || settings.mode == scene::Mode::mip || settings.mode == scene::Mode::minip;
    const VoxelReads reads = !options.voxel_buffer.value_or(context.device_info().kind == gpu::DeviceKind::cpu)
                                 ? VoxelReads::texture
                             : cell_walk                    ? VoxelReads::by_index
                             : voxel_size(volume.type) <= 2 ? VoxelReads::corners
                                                            : VoxelReads::texture;
    volume_ = upload_volume(context, volume, options.max_image_3d, options.native_texels, reads);
    variant_.voxel_buffer = volume_.voxels_in_buffer;
    variant_.corners_per_texel = volume_.corners_per_texel;
    variant_.split_texture = volume_.layout.split();
    variant_.sparse_bricks = volume_.atlas.has_value();
    variant_.native_texels = volume_.format != TexelFormat::float32;
    {
        const bool needs_gradient = settings.mode == scene::Mode::dvr &&
                                    (variant_.lit || !tf.shapes.empty() || tf.image.has_value()) &&
                                    settings.reconstruction == scene::Reconstruction::fast;
        // A split or sparse volume's gradients are six fetches of it: a gradient texture would be as long
        // as the volume, or dense over a sparse one's bounding box.
        if (needs_gradient && options.gradient_texture && !volume_.layout.split() && !volume.sparse &&
            !variant_.native_texels) {
            const VkDeviceSize bytes = gradient_texture_bytes(volume);
            const auto& limits = context.memory_limits();
            const VkDeviceSize texture = VkDeviceSize(volume_.layout.texels()) * sizeof(float);
            // Where it would take more than half the heap with the volume, six fetches per sample do the same.
            if (bytes <= limits.max_allocation && 2 * (texture + bytes) <= limits.device_local_heap) {
                gradient_ = upload_gradient(context, volume, volume_);
                variant_.gradient_texture = true;
            }
        }
    }

    // The frame's and the probe's tables come first: whether skipping is worth compiling in depends on
    // what the frame's table leaves transparent.
    // The per-value kernels evaluate the TF itself at one value per ray: their table holds its points.
    std::shared_ptr<const TransferTable> frame_table;
    if (per_step) {
        frame_table = tables_for(step_world_).table;
    } else {
        points_ = make_point_table(tf, volume_.value_scale, volume_.value_offset);
        TransferTable points;
        points.entries = points_.entries;
        frame_table = std::make_shared<const TransferTable>(std::move(points));
    }
    const std::shared_ptr<const TransferTable> probe_table =
        per_step ? tables_for(0.5 * step_world_).table : frame_table;
    if (kernel.skipping == Skipping::occupancy && options.empty_space_skipping)
        occupied_fraction_ = render::occupied_fraction(occupancy_of(tables_for(step_world_)));
    // The brick grids are texel buffers: on a device whose texel buffers cannot hold one per brick the
    // kernels take every step and walk every cell, which gives the same image bit for bit.
    const bool grid_fits = volume_.bricks.min.size() <= context.limits().maxTexelBufferElements;
    variant_.skip_empty =
        grid_fits && (kernel.skipping == Skipping::occupancy
                          ? occupied_fraction_ < 1.0
                          : kernel.skipping == Skipping::brick_ranges && options.empty_space_skipping);
    {
        // Read only by the cell walks that skip; the others get a placeholder.
        std::vector<glm::vec2> ranges = variant_.skip_empty && kernel.skipping == Skipping::brick_ranges
                                            ? widened_brick_ranges(volume_.bricks)
                                            : std::vector<glm::vec2>(1);
        if (ranges.size() > 1 && volume.nan_cells && settings.mode == scene::Mode::iso)
            open_bricks_with_nan_cells(ranges, volume_.bricks.grid, *volume.nan_cells);
        brick_range_ = gpu::TexelBuffer(context, std::as_bytes(std::span(ranges)), VK_FORMAT_R32G32_SFLOAT,
                                        volume.origin + ": its bricks' value ranges");
    }
    {
        // mip and minip read voxels by index on a CPU device: there a cell passed by one load of its reach
        // costs a quarter of one whose corners are fetched (when the reach fits one binding). Iso passing the
        // cells wholly on the ray's sides by their range the same way took as long as before on the head:
        // its time is in the cells it crosses.
        const std::size_t cells = std::size_t(volume.dims[0] + 1) * (volume.dims[1] + 1) * (volume.dims[2] + 1);
        const bool projection = settings.mode == scene::Mode::mip || settings.mode == scene::Mode::minip;
        variant_.cell_reach = projection && variant_.voxel_buffer && variant_.skip_empty &&
                              cells <= context.limits().maxTexelBufferElements &&
                              // A walk's turns: a cell each, and one per brick jump: under twice its cells.
                              2.0 * double(volume.dims[0] + volume.dims[1] + volume.dims[2] + 3) <= kMaxStepsPerRay;
        std::vector<float> reach(1);
        if (variant_.cell_reach) reach = cell_reach(volume, volume_, settings.mode == scene::Mode::mip);
        cell_reach_ = gpu::TexelBuffer(context, std::as_bytes(std::span(reach)), VK_FORMAT_R32_SFLOAT,
                                       volume.origin + ": its cells' reach");
    }

    frame_texels_ = options.frame_texels &&
                    std::uint64_t(settings.width) * settings.height <= context.limits().maxTexelBufferElements;
    const glm::vec4 nothing(0.0f);
    no_frame_texels_ = gpu::TexelBuffer(context, std::as_bytes(std::span(&nothing, 1)), VK_FORMAT_R32G32B32A32_SFLOAT,
                                        "a placeholder");

    std::vector<gpu::SpecializationConstant> constants = {
        {VC_SPEC_LOCAL_SIZE_X, kLocalSize},
        {VC_SPEC_LOCAL_SIZE_Y, kLocalSize},
        {VC_SPEC_ORTHOGRAPHIC, variant_.projection == scene::Projection::orthographic ? 1u : 0u},
    };
    kernel.add_constants(settings, variant_, constants);
    // Every kernel cuts its chords the same way.
    constants.push_back({VC_SPEC_CROP, settings.crop ? 1u : 0u});
    constants.push_back({VC_SPEC_CLIP_PLANES, std::uint32_t(settings.clip_planes.size())});
    // And every kernel reads the volume texture through its layout.
    if (volume_.layout.split()) {
        const TextureLayout& layout = volume_.layout;
        constants.push_back({VC_SPEC_SPLIT, 1u});
        constants.push_back({VC_SPEC_STACK_AXIS, std::uint32_t(layout.stack_axis)});
        for (std::uint32_t a = 0; a < 3; ++a) {
            constants.push_back({VC_SPEC_CHUNK_X + a, std::uint32_t(layout.chunk[a])});
            constants.push_back({VC_SPEC_CHUNKS_X + a, std::uint32_t(layout.chunks[a])});
        }
    }
    if (variant_.native_texels) {
        constants.push_back({VC_SPEC_NATIVE_SCALE,
                             std::bit_cast<std::uint32_t>(volume_.format == TexelFormat::unorm8 ? 255.0f : 65535.0f)});
        constants.push_back(
            {VC_SPEC_NATIVE_LOWEST, std::bit_cast<std::uint32_t>(float(native_lowest(volume.type, volume_.format)))});
    }
    if (volume_.has_nan_cells) constants.push_back({VC_SPEC_NAN_CELLS, 1u});
    if (volume_.voxels_in_buffer) constants.push_back({VC_SPEC_VOXEL_BUFFER, 1u});
    if (volume_.corners_per_texel > 0) {
        constants.push_back({VC_SPEC_CORNERS_PER_TEXEL, std::uint32_t(volume_.corners_per_texel)});
        const TexelFormat codes = volume_.corners_per_texel == 4 ? TexelFormat::unorm8 : TexelFormat::unorm16;
        constants.push_back(
            {VC_SPEC_NATIVE_LOWEST, std::bit_cast<std::uint32_t>(float(native_lowest(volume.type, codes)))});
    }
    if (variant_.cell_reach) constants.push_back({VC_SPEC_CELL_REACH, 1u});
    if (frame_texels_) constants.push_back({VC_SPEC_FRAME_TEXELS, 1u});
    if (volume_.atlas) {
        constants.push_back({VC_SPEC_SPARSE, 1u});
        constants.push_back({VC_SPEC_ATLAS_COLUMNS, volume_.atlas->columns});
        constants.push_back({VC_SPEC_ATLAS_ROWS, volume_.atlas->rows});
        constants.push_back({VC_SPEC_SPARSE_SHIFT_X, std::uint32_t(volume_.shift[0])});
        constants.push_back({VC_SPEC_SPARSE_SHIFT_Y, std::uint32_t(volume_.shift[1])});
        constants.push_back({VC_SPEC_SPARSE_SHIFT_Z, std::uint32_t(volume_.shift[2])});
    }
    if (settings.mode == scene::Mode::dvr) {
        constants.push_back({VC_SPEC_SHAPES, std::uint32_t(tf.shapes.size())});
        constants.push_back({VC_SPEC_TF_IMAGE, tf.image ? 1u : 0u});
    }
    const auto pipeline_start = std::chrono::steady_clock::now();
    pipeline_ = std::make_unique<gpu::ComputePipeline>(context, kernel.spirv, kernel_bindings(), constants,
                                                       std::uint32_t(2 * (kMaxFramesInFlight + 2)));
    pipeline_ms_ = ms_since(pipeline_start);
    box_footprint_ = options.box_footprint;

    init_slots(frame_table, probe_table, options.second_frame_budget);
    const auto warm_up_start = std::chrono::steady_clock::now();
    warm_up();
    pipeline_ms_ += ms_since(warm_up_start);

    // Last: nothing after it may throw, or the pool would leak (a throwing constructor runs no destructor).
    if (context.timestamps_supported()) {
        VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        info.queryType = VK_QUERY_TYPE_TIMESTAMP;
        info.queryCount = std::uint32_t(2 * kMaxFramesInFlight);
        gpu::check(vkCreateQueryPool(context.device(), &info, nullptr, &timestamps_), "vkCreateQueryPool");
    }
}

PixelGrid Renderer::probe_grid(std::uint32_t block) const {
    // The centre pixel of every block (or the whole frame when it is smaller).
    const std::uint32_t stride = std::min({block, settings_.width, settings_.height});
    return {stride, stride / 2, (settings_.width - stride / 2 + stride - 1) / stride,
            (settings_.height - stride / 2 + stride - 1) / stride};
}

void Renderer::init_slot(Slot& slot, std::size_t index, const PixelGrid& frame_grid, const SharedTable& frame_table,
                         const SharedTable& probe_table) {
    slot.frame.step_world = step_world_;
    slot.frame.grid = frame_grid;
    slot.probe.step_world = 0.5 * step_world_;
    slot.probe.grid = probe_grid(kProbeStride);
    slot.frame.table = frame_table;
    slot.probe.table = probe_table;
    // Only a whole frame shows where its contrast is.
    slot.contrast_probe = kernel_->contrast_probe && frame_grid.stride == 1;
    if (slot.contrast_probe) slot.probe.contrast_grid = probe_grid(kContrastBlock);
    // A trial over the probe's pixels marches them at two steps in one dispatch: on lavapipe a dispatch
    // costs about 2 ms whatever its size, and the two passes are of the same pixels.
    slot.coarse_in_probe = frame_grid.stride != 1;
    if (slot.coarse_in_probe) {
        slot.probe.coarse_grid = frame_grid;
        slot.probe.coarse_table = frame_table;
        slot.probe.coarse_step_world = step_world_;
    }
    slot.iso_params = gpu::Buffer(context_, sizeof(gpu_layout::IsoParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    write_iso_params(slot);
    init_pass(slot.frame, std::uint32_t(2 * index));
    init_pass(slot.probe, std::uint32_t(2 * index + 1));
    // The contrast probe reads the frame's colours as texels where they fit (FRAME_TEXELS); the placeholder
    // only keeps the binding valid otherwise.
    if (frame_texels_ && slot.frame.grid.stride == 1)
        slot.frame_texels =
            gpu::TexelView(context_, slot.frame.readback, VK_FORMAT_R32G32B32A32_SFLOAT, "the frame's pixels");
    const gpu::TexelView& frame_texels = slot.frame_texels.handle() ? slot.frame_texels : no_frame_texels_.view();
    for (const Pass* pass : {&slot.frame, &slot.probe}) {
        pipeline_->bind_buffer(VC_BINDING_ISO, slot.iso_params, pass->set);
        pipeline_->bind_buffer(VC_BINDING_FRAME_PIXELS, slot.frame.readback, pass->set);
        pipeline_->bind_texel_buffer(VC_BINDING_FRAME_TEXELS, frame_texels, pass->set);
    }
    slot.step = settings_.step;
    slot.first_query = std::uint32_t(2 * index);
    slot.commands = std::make_unique<gpu::CommandStream>(context_);
}

void Renderer::init_slots(const SharedTable& frame_table, const SharedTable& probe_table,
                          std::size_t second_frame_budget) {
    const scene::RenderSettings& settings = settings_;
    // A frame's planes: colour, and the AOV and normal planes when asked for.
    const std::size_t planes = 1 + (settings.aovs.depth || settings.aovs.transmittance || settings.aovs.value ? 1 : 0) +
                               (settings.aovs.normal ? 1 : 0);
    const std::size_t frame_bytes = std::size_t(settings.width) * settings.height * sizeof(glm::vec4) * planes;
    frames_in_flight_ = frame_bytes <= second_frame_budget ? kMaxFramesInFlight : 1;
    for (std::size_t s = 0; s < frames_in_flight_; ++s)
        init_slot(slots_[s], s, {1, 0, settings.width, settings.height}, frame_table, probe_table);
}

// A 1x1 dispatch makes the driver finish compiling the pipeline now, not in frame one.
void Renderer::warm_up() {
    context_.submit_and_wait([&](VkCommandBuffer cmd) { pipeline_->record_dispatch(cmd, 1, 1, slots_[0].frame.set); });
}

void Renderer::write_iso_params(Slot& slot) {
    gpu_layout::IsoParams iso_params{};
    for (std::size_t i = 0; i < settings_.isosurfaces.size(); ++i) {
        const scene::IsoSurface& surface = settings_.isosurfaces[i];
        const double texel = (surface.value - volume_.value_offset) / volume_.value_scale;
        iso_params.surface[i] = glm::vec4(float(texel), float(surface.opacity), float(surface.value), 0.0f);
        const glm::dvec3 color =
            surface.color ? *surface.color : glm::dvec3(evaluate_transfer_function(tf_, surface.value));
        iso_params.color[i] = glm::vec4(glm::vec3(color), 0.0f);
    }
    iso_params.phong = glm::vec4(float(settings_.phong.ka), float(settings_.phong.kd), float(settings_.phong.ks),
                                 float(settings_.phong.shininess));
    {
        // Texel units: |value_scale| data units per texel. 1 / 0 is +inf: any gradient shades fully.
        const double min_spacing = std::min({geometry_.spacing.x, geometry_.spacing.y, geometry_.spacing.z});
        const double threshold = shading_gradient_threshold(tf_, settings_.phong, min_spacing);
        iso_params.shading = glm::vec4(float(std::abs(volume_.value_scale) / threshold), 0.0f, 0.0f, 0.0f);
    }
    iso_params.shading.y = float(1.0 / tf_.opacity_unit);
    // The 2-D TF's shapes in texel units: values through the volume's texel map (which may descend),
    // gradient magnitudes scaled by |value_scale|.
    const double scale = volume_.value_scale, magnitude = std::abs(scale);
    auto texel = [&](double v) { return (v - volume_.value_offset) / scale; };
    for (std::size_t k = 0; k < tf_.shapes.size() && k < VC_MAX_SHAPES; ++k) {
        const scene::TransferShape& shape = tf_.shapes[k];
        if (shape.kind == scene::ShapeKind::box) {
            const double a = texel(shape.value[0]), b = texel(shape.value[1]);
            iso_params.shape_value[k] = glm::vec4(float(std::min(a, b)), float(std::max(a, b)), 0.0f, 0.0f);
            iso_params.shape_gradient[k] =
                glm::vec4(float(shape.gradient[0] / magnitude), float(shape.gradient[1] / magnitude), 0.0f, 0.0f);
        } else {
            iso_params.shape_value[k] =
                glm::vec4(float(texel(shape.value[0])), float(magnitude / shape.value[1]), 0.0f, 1.0f);
            iso_params.shape_gradient[k] =
                glm::vec4(float(shape.gradient[0] / magnitude), float(magnitude / shape.gradient[1]), 0.0f, 1.0f);
        }
        iso_params.shape_color[k] = glm::vec4(glm::vec3(shape.rgb), float(shape.alpha));
    }
    if (const auto& image = tf_.image) {
        // Pixel coordinates, pixel centres at integers: column i's centre is the value
        // lo + (i + 0.5) (hi - lo) / width, and likewise up the rows for gradients.
        const double w = image->width, h = image->height;
        const double per_value = w / (image->value_range[1] - image->value_range[0]);
        const double per_gradient = h / (image->gradient_range[1] - image->gradient_range[0]);
        iso_params.image_value =
            glm::vec4(float(scale * per_value), float((volume_.value_offset - image->value_range[0]) * per_value - 0.5),
                      float(w - 1), float(w));
        iso_params.image_gradient = glm::vec4(
            float(magnitude * per_gradient), float(-image->gradient_range[0] * per_gradient - 0.5), float(h - 1), 0.0f);
    }
    iso_params.grid = glm::vec4(glm::vec3(1.0 / geometry_.spacing), 0.0f);
    iso_params.dims = glm::ivec4(int(geometry_.dims[0]), int(geometry_.dims[1]), int(geometry_.dims[2]), 0);
    std::memcpy(slot.iso_params.mapped(), &iso_params, sizeof iso_params);
    slot.isovalues.clear();
    for (const auto& surface : settings_.isosurfaces) slot.isovalues.push_back(surface.value);
}

void Renderer::update(const scene::RenderSettings& settings) {
    if (settings.step != settings_.step) {
        check_feasible(geometry_, settings);
        settings_.step = settings.step;
        const double min_spacing = std::min({geometry_.spacing.x, geometry_.spacing.y, geometry_.spacing.z});
        step_world_ = settings_.step * min_spacing;
    }
    for (std::size_t i = 0; i < settings_.isosurfaces.size() && i < settings.isosurfaces.size(); ++i)
        settings_.isosurfaces[i].value = settings.isosurfaces[i].value;
    // The slots take the change up as each is next submitted: frames in flight keep what they had.
}

void Renderer::prepare(Slot& slot) {
    if (slot.step != settings_.step) {
        slot.frame.step_world = step_world_;
        slot.probe.step_world = 0.5 * step_world_;
        if (slot.coarse_in_probe) slot.probe.coarse_step_world = step_world_;
        if (kernel_->classification == Classification::per_step) {
            // Staged here, copied by the slot's own submission: the host never waits on the queue for it.
            // A trial's probe holds the frame's table and grid after its own (Pass::coarse_grid).
            std::optional<std::vector<std::uint32_t>> coarse_occupancy;
            if (slot.coarse_in_probe) {
                StepTables& tables = tables_for(step_world_);
                slot.frame.table = slot.probe.coarse_table = tables.table;
                if (variant_.skip_empty) coarse_occupancy = empty_radii_of(tables);
            }
            for (Pass* pass : {&slot.frame, &slot.probe}) {
                if (pass == &slot.frame && slot.coarse_in_probe) continue;
                StepTables& tables = tables_for(pass->step_world);
                pass->table = tables.table;
                const auto entries = std::as_bytes(std::span(pass->table->entries));
                if (pass->coarse_table)
                    pass->table_buffer.stage(context_,
                                             {entries, std::as_bytes(std::span(pass->coarse_table->entries))});
                else
                    pass->table_buffer.stage(context_, entries);
                if (!variant_.skip_empty) continue;
                const auto occupancy = std::as_bytes(std::span(empty_radii_of(tables)));
                if (coarse_occupancy && pass == &slot.probe)
                    pass->occupancy.stage(context_, {occupancy, std::as_bytes(std::span(*coarse_occupancy))});
                else
                    pass->occupancy.stage(context_, occupancy);
            }
        }
        slot.step = settings_.step;
    }
    bool isovalues_changed = slot.isovalues.size() != settings_.isosurfaces.size();
    for (std::size_t i = 0; !isovalues_changed && i < slot.isovalues.size(); ++i)
        isovalues_changed = slot.isovalues[i] != settings_.isosurfaces[i].value;
    if (isovalues_changed) write_iso_params(slot);
}

void Renderer::init_pass(Pass& pass, std::uint32_t set) {
    pass.set = set;
    std::vector<glm::vec4> entries = pass.table->entries;
    if (pass.coarse_table)
        entries.insert(entries.end(), pass.coarse_table->entries.begin(), pass.coarse_table->entries.end());
    pass.table_buffer =
        gpu::StagedBuffer(context_, std::as_bytes(std::span(entries)), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    pass.table_view = gpu::TexelView(context_, pass.table_buffer.buffer(), VK_FORMAT_R32G32B32A32_SFLOAT,
                                     "the transfer function's table");
    // The grid as the kernel reads it (empty_radii). Without skipping it is never read: one placeholder brick.
    const bool dvr_skipping = variant_.skip_empty && kernel_->skipping == Skipping::occupancy;
    auto occupancy_at = [&](const TransferTable& table, double step_world) {
        return dvr_skipping ? empty_radii(occupancy_for(table, step_world), volume_.bricks.grid)
                            : std::vector<std::uint32_t>{0u};
    };
    std::vector<std::uint32_t> occupancy = occupancy_at(*pass.table, pass.step_world);
    pass.coarse_occupancy_base = std::uint32_t(occupancy.size());
    if (pass.coarse_table) {
        const std::vector<std::uint32_t> coarse = occupancy_at(*pass.coarse_table, pass.coarse_step_world);
        occupancy.insert(occupancy.end(), coarse.begin(), coarse.end());
    }
    pass.occupancy =
        gpu::StagedBuffer(context_, std::as_bytes(std::span(occupancy)), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    pass.occupancy_view =
        gpu::TexelView(context_, pass.occupancy.buffer(), VK_FORMAT_R32_UINT, "the volume's occupancy grid");

    pass.params = gpu::Buffer(context_, sizeof(gpu_layout::MarchParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    // The AOV planes are full size only when asked for; otherwise one-pixel placeholders the kernel never
    // writes. The contrast probe's chosen pixels follow the colours.
    const VkDeviceSize plane = VkDeviceSize(pass.pixels()) * sizeof(glm::vec4);
    const VkDeviceSize chosen = VkDeviceSize(pass.contrast_grid.width) * pass.contrast_grid.height * sizeof(glm::vec4);
    auto pixels = [&](bool wanted) {
        return gpu::Buffer(context_, wanted ? plane : sizeof(glm::vec4),
                           VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    };
    const auto& aovs = settings_.aovs;
    pass.readback = gpu::Buffer(context_, plane + chosen,
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
                                    VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    pass.aov_readback = pixels(aovs.depth || aovs.transmittance || aovs.value);
    pass.normal_readback = pixels(aovs.normal);
    // The kernel's misses depend on the mode and the background alone, which no frame changes.
    pass.miss_row =
        gpu::Buffer(context_, 3 * VkDeviceSize(pass.grid.width) * sizeof(glm::vec4), VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    const MissPixels miss = kernel_->miss(settings_);
    auto* row = reinterpret_cast<glm::vec4*>(pass.miss_row.mapped());
    const std::size_t width = pass.grid.width;
    std::fill(row, row + width, miss.color);
    std::fill(row + width, row + 2 * width, miss.aov);
    std::fill(row + 2 * width, row + 3 * width, miss.normal);

    pipeline_->bind_buffer(VC_BINDING_PARAMS, pass.params, set);
    pipeline_->bind_sampled_image(VC_BINDING_VOLUME, volume_.image, set);
    // Without a gradient texture the kernel never reads the binding: the volume stands in.
    pipeline_->bind_sampled_image(VC_BINDING_GRADIENT, variant_.gradient_texture ? gradient_ : volume_.image, set);
    pipeline_->bind_texel_buffer(VC_BINDING_TF_TABLE, pass.table_view, set);
    pipeline_->bind_texel_buffer(VC_BINDING_OCCUPANCY, pass.occupancy_view, set);
    pipeline_->bind_texel_buffer(VC_BINDING_BRICK_RANGE, brick_range_.view(), set);
    pipeline_->bind_texel_buffer(VC_BINDING_BRICK_TABLE, volume_.brick_table.view(), set);
    pipeline_->bind_texel_buffer(VC_BINDING_NAN_CELLS, volume_.nan_cells.view(), set);
    pipeline_->bind_texel_buffer(VC_BINDING_VOXELS, volume_.voxels.view(), set);
    pipeline_->bind_texel_buffer(VC_BINDING_CELL_REACH, cell_reach_.view(), set);
    pass.counters = gpu::Buffer(context_, 2 * sizeof(std::uint32_t),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    pipeline_->bind_buffer(VC_BINDING_COUNTERS, pass.counters, set);
    pipeline_->bind_buffer(VC_BINDING_OUTPUT, pass.readback, set);
    pipeline_->bind_buffer(VC_BINDING_AOV, pass.aov_readback, set);
    pipeline_->bind_buffer(VC_BINDING_AOV_NORMAL, pass.normal_readback, set);
}

Renderer::~Renderer() {
    // The query pool goes before the slots do: nothing in flight may still write it.
    for (Slot& slot : slots_) {
        try {
            if (slot.commands) slot.commands->wait();
        } catch (const std::exception&) {
            // A lost device: nothing more will complete, and a destructor must not throw.
        }
    }
    if (timestamps_) vkDestroyQueryPool(context_.device(), timestamps_, nullptr);
}

TransferTable Renderer::step_table(double step_world) const {
    // The 2-D TF is evaluated in the kernel; its table only says which values some shape covers, for the
    // occupancy grid.
    if (!tf_.shapes.empty()) return make_shape_support_table(tf_, kTableResolution);
    if (tf_.image) {
        // The picture itself, which the kernel reads; occupancy_for takes its support apart.
        TransferTable table;
        table.entries = tf_.image->pixels;
        return table;
    }
    if (preintegrated())
        return make_preintegrated_table(tf_, preintegration_resolution_, step_world, geometry_.min_value,
                                        geometry_.max_value);
    return make_step_table(tf_, kTableResolution, step_world, volume_.value_scale,
                           variant_.adaptive_steps ? VC_STEP_LEVELS : 1);
}

Renderer::StepTables& Renderer::tables_for(double step_world) {
    const auto hit = std::find_if(step_tables_.begin(), step_tables_.end(),
                                  [&](const StepTables& t) { return t.step_world == step_world; });
    if (hit != step_tables_.end()) {
        step_tables_.splice(step_tables_.begin(), step_tables_, hit);
        return step_tables_.front();
    }
    step_tables_.push_front({step_world, std::make_shared<const TransferTable>(step_table(step_world)), std::nullopt});
    std::size_t bytes = 0;
    for (auto it = step_tables_.begin(); it != step_tables_.end();) {
        bytes += it->table->entries.size() * sizeof(glm::vec4) +
                 (it->occupancy ? it->occupancy->size() * sizeof(std::uint32_t) : 0) +
                 (it->radii ? it->radii->size() * sizeof(std::uint32_t) : 0);
        it = it != step_tables_.begin() && bytes > kStepTablesBytes ? step_tables_.erase(it) : std::next(it);
    }
    return step_tables_.front();
}

const std::vector<std::uint32_t>& Renderer::occupancy_of(StepTables& tables) {
    if (!tables.occupancy) tables.occupancy = occupancy_for(*tables.table, tables.step_world);
    return *tables.occupancy;
}

const std::vector<std::uint32_t>& Renderer::empty_radii_of(StepTables& tables) {
    if (!tables.radii) tables.radii = empty_radii(occupancy_of(tables), volume_.bricks.grid);
    return *tables.radii;
}

std::vector<std::uint32_t> Renderer::occupancy_for(const TransferTable& table, double step_world) const {
    if (tf_.image) {
        const TransferTable support = make_image_support_table(tf_);
        return brick_occupancy(volume_.bricks, support,
                               texel_lookup(support, volume_.value_scale, volume_.value_offset));
    }
    const TexelLookup lookup = texel_lookup(table, volume_.value_scale, volume_.value_offset);
    if (table.preintegrated_resolution > 0) {
        const double min_spacing = std::min({geometry_.spacing.x, geometry_.spacing.y, geometry_.spacing.z});
        return preintegrated_occupancy(volume_.bricks, table, lookup, step_world / min_spacing);
    }
    return brick_occupancy(volume_.bricks, table, lookup);
}

void Renderer::record_pass(VkCommandBuffer cmd, const Pass& pass, const Slot& slot, bool timed) const {
    vkCmdFillBuffer(cmd, pass.counters.handle(), 0, VK_WHOLE_SIZE, 0u);
    VkBufferMemoryBarrier cleared{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    cleared.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    cleared.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    cleared.srcQueueFamilyIndex = cleared.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    cleared.buffer = pass.counters.handle();
    cleared.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, 1,
                         &cleared, 0, nullptr);
    if (timed) {
        vkCmdResetQueryPool(cmd, timestamps_, slot.first_query, 2);
        // ALL_COMMANDS: taken once the work queued before (the other frame in flight) is done, so the
        // interval is this frame's kernel alone.
        vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, timestamps_, slot.first_query);
    }
    record_dispatches(cmd, pass);
    if (timed) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, timestamps_, slot.first_query + 1);

    // What the kernel wrote (the sample count and the pixel planes) becomes visible to the host.
    std::vector<VkBufferMemoryBarrier> to_host;
    for (const gpu::Buffer* written : {&pass.counters, &pass.readback, &pass.aov_readback, &pass.normal_readback}) {
        VkBufferMemoryBarrier b{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
        b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        b.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        b.buffer = written->handle();
        b.size = VK_WHOLE_SIZE;
        to_host.push_back(b);
    }
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, std::uint32_t(to_host.size()), to_host.data(), 0,
                         nullptr);
}

void Renderer::record_dispatches(VkCommandBuffer cmd, const Pass& pass) const {
    const PixelGrid& grid = pass.grid;
    const std::uint32_t gx = workgroups(grid.width), gy = workgroups(grid.height);
    if (const PixelGrid& blocks = pass.second_grid(); blocks.width > 0) {
        // One dispatch for both grids, whole: the kernel writes its own misses there, and the contrast
        // probe's workgroups outside its footprint return at once (glsl/lib/output.glsl).
        pipeline_->record_dispatch(cmd, std::max(gx, workgroups(blocks.width)), gy + workgroups(blocks.height),
                                   pass.set);
        return;
    }
    const GroupRect& r = pass.footprint;
    if (!box_footprint_ || (r.x0 == 0 && r.y0 == 0 && r.x1 == gx && r.y1 == gy)) {
        pipeline_->record_dispatch(cmd, gx, gy, pass.set);
        return;
    }
    pipeline_->record_dispatch(cmd, gpu::ComputePipeline::Groups{r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0}, pass.set);
    // The grid pixels the kernel wrote, and the misses copied around them, row by row: whole rows above
    // and below, the ends of the rows between. On a CPU device a masked-off lane still runs every
    // instruction of the march, so a miss costs a copy here instead of a whole kernel invocation.
    const std::uint32_t x0 = std::min(r.x0 * kLocalSize, grid.width), x1 = std::min(r.x1 * kLocalSize, grid.width);
    const std::uint32_t y0 = std::min(r.y0 * kLocalSize, grid.height), y1 = std::min(r.y1 * kLocalSize, grid.height);
    const VkDeviceSize texel = sizeof(glm::vec4), row = VkDeviceSize(grid.width) * texel;
    std::vector<VkBufferCopy> regions;
    for (std::uint32_t y = 0; y < grid.height; ++y) {
        const VkDeviceSize start = y * row;
        if (y < y0 || y >= y1 || x0 >= x1) {
            regions.push_back({0, start, row});
            continue;
        }
        if (x0 > 0) regions.push_back({0, start, x0 * texel});
        if (x1 < grid.width) regions.push_back({x1 * texel, start + x1 * texel, (grid.width - x1) * texel});
    }
    if (regions.empty()) return;
    const auto& aovs = settings_.aovs;
    const std::array<std::pair<const gpu::Buffer*, bool>, 3> planes = {
        {{&pass.readback, true},
         {&pass.aov_readback, aovs.depth || aovs.transmittance || aovs.value},
         {&pass.normal_readback, aovs.normal}}};
    for (std::size_t k = 0; k < planes.size(); ++k) {
        if (!planes[k].second) continue;
        std::vector<VkBufferCopy> plane = regions;
        for (VkBufferCopy& c : plane) c.srcOffset += k * row;  // plane k's row of misses
        vkCmdCopyBuffer(cmd, pass.miss_row.handle(), planes[k].first->handle(), std::uint32_t(plane.size()),
                        plane.data());
    }
}

void Renderer::submit(const FrameRequest& request) {
    const scene::Camera& camera = request.camera;
    const bool probe_error = request.probe_error;
    if (in_flight_ == frames_in_flight_)
        throw RuntimeError("internal: a frame was submitted with " + std::to_string(in_flight_) +
                           " already in flight; collect one first");
    Slot& slot = slots_[next_slot_];
    prepare(slot);
    write_params(slot, camera, request.frame);
    slot.probed = probe_error;
    slot.number = request.frame;
    slot.settings = settings_;
    slot.submitted = std::chrono::steady_clock::now();
    submit_slot(slot, timestamps_ != VK_NULL_HANDLE, probe_error);
    next_slot_ = (next_slot_ + 1) % frames_in_flight_;
    ++in_flight_;
}

void Renderer::submit_slot(Slot& slot, bool timed, bool probe) {
    slot.commands->submit([&](VkCommandBuffer cmd) {
        // Tables staged by prepare() are copied by the slot's own submission.
        for (Pass* pass : {&slot.frame, &slot.probe}) {
            pass->table_buffer.record(cmd);
            pass->occupancy.record(cmd);
        }
        if (!slot.coarse_in_probe) record_pass(cmd, slot.frame, slot, timed);
        if (probe) record_probe(cmd, slot);
    });
}

void Renderer::record_probe(VkCommandBuffer cmd, const Slot& slot) const {
    if (slot.contrast_probe) {
        // The contrast probe's chosen pixels start all ones: what its blocks outside the footprint keep.
        // The frame's colours, written by its kernel and its miss copies, become readable to its search.
        const Pass& probe = slot.probe;
        const VkDeviceSize colours = VkDeviceSize(probe.pixels()) * sizeof(glm::vec4);
        vkCmdFillBuffer(cmd, probe.readback.handle(), colours, VK_WHOLE_SIZE, ~0u);
        std::array<VkBufferMemoryBarrier, 2> ready{};
        for (VkBufferMemoryBarrier& b : ready) {
            b.sType = VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER;
            b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
            b.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
            b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
            b.size = VK_WHOLE_SIZE;
        }
        ready[0].buffer = slot.frame.readback.handle();
        ready[1].buffer = probe.readback.handle();
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                             VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, std::uint32_t(ready.size()),
                             ready.data(), 0, nullptr);
    }
    record_pass(cmd, slot.probe, slot, false);
}

void Renderer::write_params(Slot& slot, const scene::Camera& camera, std::int64_t frame) const {
    // What a ray can see: the box, within the crop box when there is one; in the volume's frame.
    const scene::Camera local = placement_.camera(camera);
    glm::dvec3 seen_min = -0.5 * extent_, seen_max = 0.5 * extent_;
    if (settings_.crop && !placement_.turned()) {
        seen_min = glm::max(seen_min, placement_.point(settings_.crop->min));
        seen_max = glm::min(seen_max, placement_.point(settings_.crop->max));
    }
    const PixelRect seen = box_footprint(local, settings_.width, settings_.height, seen_min, seen_max);
    for (Pass* pass : {&slot.frame, &slot.probe}) {
        gpu_layout::MarchParams p =
            make_params(camera, settings_, extent_, placement_, pass->step_world, early_termination_, volume_,
                        *pass->table, pass->grid, points_.count > 0 ? &points_ : nullptr);
        pass->footprint = groups_covering(seen, pass->grid, kLocalSize);
        // A second grid starts at the first invocation row after the pass's own workgroups, and its colours
        // after the pass's own pixels.
        const auto own = std::uint32_t(std::size_t(pass->grid.width) * pass->grid.height);
        const std::uint32_t own_rows = workgroups(pass->grid.height) * kLocalSize;
        if (const PixelGrid& blocks = pass->contrast_grid; blocks.width > 0) {
            pass->contrast_footprint = groups_covering(seen, blocks, kLocalSize);
            p.contrast = glm::uvec4(blocks.stride, own, own_rows, own + blocks.width * blocks.height);
            const GroupRect& r = box_footprint_ ? pass->contrast_footprint
                                                : GroupRect{0, 0, workgroups(blocks.width), workgroups(blocks.height)};
            p.contrast_groups = glm::uvec4(r.x0, r.y0, r.x1, r.y1);
        }
        if (pass->coarse_grid.width > 0) {
            // The frame's pass differs from the probe's in its step and its table's entries alone.
            gpu_layout::MarchParams q =
                make_params(camera, settings_, extent_, placement_, pass->coarse_step_world, early_termination_,
                            volume_, *pass->coarse_table, pass->coarse_grid, points_.count > 0 ? &points_ : nullptr);
            const glm::vec4 coarse_march(q.march.x, q.march.w, 0.0f, 0.0f);
            q.march.x = p.march.x;
            q.march.w = p.march.w;
            using Bytes = std::array<std::byte, sizeof p>;  // bit for bit: the kernel reads the bits
            if (std::bit_cast<Bytes>(p) != std::bit_cast<Bytes>(q))
                throw RuntimeError("internal: a trial's two steps need parameters beyond the step of their own");
            const auto entries = std::uint32_t(pass->table->entries.size());
            p.coarse = glm::uvec4(own_rows, own, entries, pass->coarse_occupancy_base);
            p.coarse_march = coarse_march;
        }
        // The jitter pattern is the frame's: a sequence renders each frame the same way every time.
        p.jitter.y = std::uint32_t(std::uint64_t(frame));
        std::memcpy(pass->params.mapped(), &p, sizeof p);
    }
}

ErrorEstimate Renderer::estimate(const scene::Camera& camera, std::int64_t frame, bool whole_frame) {
    std::unique_ptr<Slot>& trial = whole_frame ? whole_trial_ : trial_;
    if (!trial) {
        trial = std::make_unique<Slot>();
        const SharedTable frame_table = slots_[0].frame.table;
        const SharedTable probe_table = slots_[0].probe.table;
        const PixelGrid grid =
            whole_frame ? PixelGrid{1, 0, settings_.width, settings_.height} : probe_grid(kProbeStride);
        init_slot(*trial, kMaxFramesInFlight + (whole_frame ? 1 : 0), grid, frame_table, probe_table);
        trial->step = slots_[0].step;  // the tables copied are that slot's
    }
    Slot& slot = *trial;
    prepare(slot);
    write_params(slot, camera, frame);
    submit_slot(slot, false, true);
    slot.commands->wait();
    // Over the probe's pixels, the frame's pass wrote its colours after the probe's (Pass::coarse_grid).
    const auto* coarse = slot.coarse_in_probe ? reinterpret_cast<const glm::vec4*>(slot.probe.readback.mapped()) +
                                                    slot.probe.grid.width * std::size_t(slot.probe.grid.height)
                                              : reinterpret_cast<const glm::vec4*>(slot.frame.readback.mapped());
    const PixelGrid& g = slot.frame.grid;
    auto grid_at = [&](std::uint32_t x, std::uint32_t y) { return coarse[std::size_t(y) * g.width + x]; };
    if (!whole_frame) return estimate_error(slot, grid_at, nullptr);
    const PixelGrid& probed = slot.probe.grid;
    return estimate_error(
        slot,
        [&](std::uint32_t x, std::uint32_t y) {
            return grid_at(x * probed.stride + probed.offset, y * probed.stride + probed.offset);
        },
        grid_at);
}

RenderedFrame Renderer::collect() {
    if (in_flight_ == 0) throw RuntimeError("internal: a frame was collected with none in flight");
    Slot& slot = slots_[(next_slot_ + frames_in_flight_ - in_flight_) % frames_in_flight_];
    --in_flight_;
    slot.commands->wait();
    RenderedFrame out;
    out.number = slot.number;
    out.settings = slot.settings;
    out.early_termination = early_termination_;
    out.step_world = slot.frame.step_world;
    std::uint32_t counted[2];
    std::memcpy(counted, slot.frame.counters.mapped(), sizeof counted);
    out.samples_taken = (std::uint64_t(counted[1]) << 32) | counted[0];
    Frame& frame = out.frame;
    frame.width = settings_.width;
    frame.height = settings_.height;
    frame.rgba.resize(std::size_t(frame.width) * frame.height);
    std::memcpy(frame.rgba.data(), slot.frame.readback.mapped(), frame.rgba.size() * sizeof(glm::vec4));
    if (settings_.aovs.depth || settings_.aovs.transmittance || settings_.aovs.value) {
        const auto* aov = reinterpret_cast<const glm::vec4*>(slot.frame.aov_readback.mapped());
        auto plane = [&](const char* name, int channel) {
            std::vector<float>& plane_out = frame.aovs[name];
            plane_out.resize(frame.rgba.size());
            for (std::size_t i = 0; i < plane_out.size(); ++i) plane_out[i] = aov[i][channel];
        };
        if (settings_.aovs.depth) plane("Z", 0);
        if (settings_.aovs.transmittance) plane("T", 1);
        if (settings_.aovs.value) plane("value", 2);
    }
    if (settings_.aovs.normal) {
        const auto* normal = reinterpret_cast<const glm::vec4*>(slot.frame.normal_readback.mapped());
        // The kernel's normals are in the box's frame; N is the world's.
        const bool turned = placement_.turned();
        const glm::mat3 to_world(placement_.rotation);
        for (int c = 0; c < 3; ++c) {
            std::vector<float>& plane_out = frame.aovs[std::string("N.") + "XYZ"[c]];
            plane_out.resize(frame.rgba.size());
            for (std::size_t i = 0; i < plane_out.size(); ++i)
                plane_out[i] = turned ? (to_world * glm::vec3(normal[i]))[c] : normal[i][c];
        }
    }
    if (slot.probed) {
        const PixelGrid& g = slot.probe.grid;
        out.error = estimate_error(
            slot,
            [&](std::uint32_t x, std::uint32_t y) {
                return frame.at(x * g.stride + g.offset, y * g.stride + g.offset);
            },
            [&](std::uint32_t x, std::uint32_t y) { return frame.at(x, y); });
    }

    const auto since = last_collected_ ? std::max(*last_collected_, slot.submitted) : slot.submitted;
    out.timing.total_ms = ms_since(since);
    last_collected_ = std::chrono::steady_clock::now();
    // Without timestamps the host cannot tell when the kernel started: the frame's wall time stands in.
    out.timing.dispatch_ms = out.timing.total_ms;
    if (timestamps_) {
        std::uint64_t ticks[2] = {0, 0};
        if (vkGetQueryPoolResults(context_.device(), timestamps_, slot.first_query, 2, sizeof ticks, ticks,
                                  sizeof(ticks[0]), VK_QUERY_RESULT_64_BIT) == VK_SUCCESS)
            out.timing.dispatch_ms = double(ticks[1] - ticks[0]) * context_.timestamp_period_ns() * 1e-6;
    }
    return out;
}

Frame Renderer::render(const scene::Camera& camera, FrameTiming* timing, ErrorEstimate* error) {
    if (in_flight_ != 0) throw RuntimeError("internal: render() was called with frames in flight");
    submit(camera, error != nullptr);
    RenderedFrame out = collect();
    if (timing) *timing = out.timing;
    if (error) *error = *out.error;
    return std::move(out.frame);
}

ErrorEstimate Renderer::estimate_error(const Slot& slot,
                                       const std::function<glm::vec4(std::uint32_t, std::uint32_t)>& coarse_at,
                                       const std::function<glm::vec4(std::uint32_t, std::uint32_t)>& frame_at) const {
    // Richardson for the second-order marches: I_h - I_exact ~ (4/3) (I_h - I_{h/2}) (KernelEntry).
    const double richardson = kernel_->probe_error_factor;
    const auto* probe = reinterpret_cast<const glm::vec4*>(slot.probe.readback.mapped());
    const PixelGrid& g = slot.probe.grid;
    ErrorEstimate e;
    double sum = 0.0;
    for (std::uint32_t y = 0; y < g.height; ++y)
        for (std::uint32_t x = 0; x < g.width; ++x) {
            const glm::vec4 fine = probe[std::size_t(y) * g.width + x];
            const glm::vec4 coarse = coarse_at(x, y);
            for (int c = 0; c < 4; ++c) {
                const double d = richardson * (double(coarse[c]) - double(fine[c]));
                sum += d * d;
                e.max = std::max(e.max, std::abs(d));
            }
            ++e.pixels;
        }
    e.rms = e.pixels ? std::sqrt(sum / (4.0 * e.pixels)) : 0.0;
    if (slot.contrast_probe && frame_at) {
        // Colours after the probe's, then each one's pixel as bits; blocks outside the box's footprint were
        // never run (their pixel is still all ones, their colour never written) and are left out.
        const PixelGrid& blocks = slot.probe.contrast_grid;
        const auto* contrast =
            reinterpret_cast<const glm::vec4*>(slot.probe.readback.mapped()) + std::size_t(g.width) * g.height;
        const std::size_t n = std::size_t(blocks.width) * blocks.height;
        for (std::size_t k = 0; k < n; ++k) {
            std::uint32_t at[2];
            std::memcpy(at, &contrast[n + k], sizeof at);
            if (at[0] == ~0u) continue;
            const glm::vec4 coarse = frame_at(at[0], at[1]);
            for (int c = 0; c < 4; ++c)
                e.max = std::max(e.max, richardson * std::abs(double(coarse[c]) - double(contrast[k][c])));
            ++e.contrast_pixels;
        }
    }
    const glm::dvec4& bg = settings_.background;
    e.early_termination = early_termination_ * std::max({1.0, max_emission_, bg.r, bg.g, bg.b, bg.a});
    return e;
}

}  // namespace volcast::render
