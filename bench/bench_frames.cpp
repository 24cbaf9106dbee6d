// Frame times on the device volcast would choose, all measured in one run so the ratios mean something:
//   PlainMarch/blobs256  the yardstick: trilinear samples only, same rays and steps (PlainMarch/head: the
//                        head's rays, every step of every chord: no skipping, no early termination)
//   Dvr/blobs256         the DVR kernel on a 256^3 blobs volume, 512x512, step 0.5
//   Dvr/blobs256-sparse  the same blobs, transparent below 0.45: 9.5% of the bricks occupied
//   Dvr/head             the demo scene (Colin27 head), 512x512, step 0.5
//   .../no_skipping      the same without empty-space skipping (same image, bit for bit)
//   Mip|Minip|Average|Iso/head  the other modes on the head (scenes/head-*.json)
//   Dvr|Mip/head-away    the head's camera turned away: no ray meets the volume, the per-pixel floor
//   Floor/...            what that floor is made of (floor_dispatch below)
// Counters: ms per frame (GPU timestamps), frame_ms (the whole frame: both passes, readback, the error
// estimate), samples per second (samples the march would take without skipping or early termination, so
// skipping shows as more per second) and the occupied fraction of the brick grid.
// Run: build/bench/volcast_bench
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <vector>

#include "core/hash.h"
#include "gpu/context.h"
#include "gpu/pipeline.h"
#include "render/march_params.h"
#include "render/renderer.h"
#include "render/scene_volume.h"
#include "scene/parse.h"
#include "support/dense_samples.h"

namespace volcast::shaders {
extern const std::span<const std::uint32_t> plain_march;
extern const std::span<const std::uint32_t> floor;
}  // namespace volcast::shaders

namespace {

using namespace volcast;

gpu::Context& context() {
    static gpu::Context ctx(gpu::ContextOptions{});
    return ctx;
}

scene::Scene bundled(const char* name) { return scene::load_scene(std::filesystem::path(VOLCAST_SCENES) / name); }

void report(benchmark::State& state, double ms_total, std::uint64_t samples) {
    const double frames = double(state.iterations());
    state.counters["ms/frame"] = ms_total / frames;
    state.counters["Msamples/s"] = double(samples) * 1e-6 / (ms_total / frames * 1e-3);
}

void frame(benchmark::State& state, const char* scene_name, bool skip_empty = true, bool look_away = false) {
    scene::Scene s = bundled(scene_name);
    if (look_away) s.camera.target = s.camera.eye + (s.camera.eye - s.camera.target);  // no ray meets the box
    const volume::Volume v = render::load_scene_volume(s);
    render::RendererOptions options;
    options.empty_space_skipping = skip_empty;
    render::Renderer renderer(context(), v, s.transfer_function, s.render, s.camera.projection, options);
    state.counters["occupied"] = renderer.occupied_fraction();
    const std::uint64_t samples = bench::dense_sample_count(s.camera, s.render, v.extent(), renderer.step_world());
    double total = 0.0, wall = 0.0;
    for (auto _ : state) {
        render::FrameTiming t;
        benchmark::DoNotOptimize(renderer.render(s.camera, &t));
        state.SetIterationTime(t.dispatch_ms * 1e-3);
        total += t.dispatch_ms;
        wall += t.total_ms;
    }
    report(state, total, samples);
    state.counters["frame_ms"] = wall / double(state.iterations());  // the whole frame: passes, readback, probe
}

// Wall-clock ms of each `dispatch` (submitted and waited for) after one to warm up: the iteration time of
// the kernels that have no renderer's timestamps. Returns the sum.
double time_dispatches(benchmark::State& state, const std::function<void()>& dispatch) {
    dispatch();
    double total = 0.0;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        dispatch();
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        state.SetIterationTime(ms * 1e-3);
        total += ms;
    }
    return total;
}

void plain_march(benchmark::State& state, const char* scene_name) {
    const scene::Scene s = bundled(scene_name);
    const volume::Volume v = render::load_scene_volume(s);
    gpu::Context& ctx = context();
    // A Renderer for its sample count and resources' shapes; the yardstick kernel gets its own pipeline.
    render::Renderer renderer(ctx, v, s.transfer_function, s.render, s.camera.projection);
    const std::uint64_t samples = bench::dense_sample_count(s.camera, s.render, v.extent(), renderer.step_world());
    render::GpuVolume gv = render::upload_volume(ctx, v);
    const auto table = render::make_step_table(s.transfer_function, 2, 0.5);
    const auto params_value = render::make_params(
        s.camera, s.render, v.extent(), render::BoxPlacement{v.centre, v.rotation}, renderer.step_world(), 0.0, gv,
        table, render::PixelGrid{1, 0, s.render.width, s.render.height});
    gpu::Buffer params(ctx, sizeof params_value, VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    std::memcpy(params.mapped(), &params_value, sizeof params_value);
    gpu::Buffer out(ctx, VkDeviceSize(s.render.width) * s.render.height * sizeof(glm::vec4),
                    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    const std::array<VkDescriptorType, 4> bindings = {
        VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    const std::array<gpu::SpecializationConstant, 3> constants = {
        {{VC_SPEC_LOCAL_SIZE_X, 8}, {VC_SPEC_LOCAL_SIZE_Y, 8}, {VC_SPEC_ORTHOGRAPHIC, 0}}};
    gpu::ComputePipeline pipeline(ctx, shaders::plain_march, bindings, constants);
    pipeline.bind_buffer(VC_BINDING_PARAMS, params);
    pipeline.bind_sampled_image(VC_BINDING_VOLUME, gv.image);
    pipeline.bind_buffer(VC_BINDING_OUTPUT, out);
    // The yardstick ignores the TF table, but every binding of the set must be valid.
    gpu::Buffer table_buffer(ctx, table.entries.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    pipeline.bind_buffer(VC_BINDING_TF_TABLE, table_buffer);
    auto dispatch = [&] {
        ctx.submit_and_wait([&](VkCommandBuffer cmd) {
            pipeline.record_dispatch(cmd, (s.render.width + 7) / 8, (s.render.height + 7) / 8);
        });
    };
    const double total = time_dispatches(state, dispatch);
    report(state, total, samples);
}

// The floor: a 512x512 dispatch of the floor kernel (glsl/bench/floor.comp), the head's camera turned to
// look away from the volume. Args: write mode (0 an rgba32f image store, 1 a buffer store, 2 none), local
// size x and y, rays (1; 2 with an image that is also a transfer source, as a readback needs) or not (0).
// Measured (lavapipe, 2 cores, wall clock per dispatch): nothing 0.64 ms, buffer stores 1.1, image stores
// 2.9-3.1; with rays and the box test 2.3 / 2.7-3.3 / 4.5-6.2; local sizes 16x16, 32x8 and 64x1 within
// the noise of 8x8. And a kernel's untaken branches are not free there: gallivm runs an `if` body under a
// mask even when no lane takes it (two texture fetches in an untaken branch took the empty view from 4.7 to
// 9 ms), which is what an empty view pays for the march it does not make.
void floor_dispatch(benchmark::State& state) {
    scene::Scene s = bundled("head.json");
    s.camera.target = s.camera.eye + (s.camera.eye - s.camera.target);  // looking away
    const volume::Volume v = render::load_scene_volume(s);
    gpu::Context& ctx = context();
    render::GpuVolume gv = render::upload_volume(ctx, v);
    const auto table = render::make_step_table(s.transfer_function, 2, 0.5);
    const auto params_value =
        render::make_params(s.camera, s.render, v.extent(), render::BoxPlacement{v.centre, v.rotation}, 0.5, 0.0, gv,
                            table, render::PixelGrid{1, 0, s.render.width, s.render.height});
    gpu::Buffer params(ctx, sizeof params_value, VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    std::memcpy(params.mapped(), &params_value, sizeof params_value);
    gpu::ImageDesc out_desc;
    out_desc.type = VK_IMAGE_TYPE_2D;
    out_desc.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    out_desc.width = s.render.width;
    out_desc.height = s.render.height;
    out_desc.usage =
        VK_IMAGE_USAGE_STORAGE_BIT | (state.range(3) == 2 ? VkImageUsageFlags(VK_IMAGE_USAGE_TRANSFER_SRC_BIT) : 0u);
    gpu::Image out(ctx, out_desc, false);
    gpu::Buffer pixels(ctx, VkDeviceSize(s.render.width) * s.render.height * sizeof(glm::vec4),
                       VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    const std::array<VkDescriptorType, 4> bindings = {
        VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};
    const std::uint32_t lx = std::uint32_t(state.range(1)), ly = std::uint32_t(state.range(2));
    const std::array<gpu::SpecializationConstant, 5> constants = {{{VC_SPEC_LOCAL_SIZE_X, lx},
                                                                   {VC_SPEC_LOCAL_SIZE_Y, ly},
                                                                   {VC_SPEC_ORTHOGRAPHIC, 0},
                                                                   {20, std::uint32_t(state.range(0))},
                                                                   {21, std::uint32_t(state.range(3) != 0)}}};
    gpu::ComputePipeline pipeline(ctx, shaders::floor, bindings, constants);
    pipeline.bind_buffer(VC_BINDING_PARAMS, params);
    pipeline.bind_sampled_image(VC_BINDING_VOLUME, gv.image);
    pipeline.bind_storage_image(VC_BINDING_OUTPUT, out);
    pipeline.bind_buffer(VC_BINDING_TF_TABLE, pixels);
    auto dispatch = [&] {
        ctx.submit_and_wait([&](VkCommandBuffer cmd) {
            VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
            b.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
            b.newLayout = VK_IMAGE_LAYOUT_GENERAL;
            b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
            b.image = out.handle();
            b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0,
                                 nullptr, 0, nullptr, 1, &b);
            pipeline.record_dispatch(cmd, (s.render.width + lx - 1) / lx, (s.render.height + ly - 1) / ly);
        });
    };
    const double total = time_dispatches(state, dispatch);
    state.counters["ms/frame"] = total / double(state.iterations());
}

// The content hash every render takes of the whole volume (its scene hash) and every image of its
// pixels: GB/s over 256 MiB.
void content_hash(benchmark::State& state) {
    std::vector<std::uint8_t> bytes(std::size_t(256) << 20);
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = std::uint8_t(i * 2654435761u >> 13);
    for (auto _ : state) {
        ContentHash hash;
        hash.add(bytes.data(), bytes.size());
        benchmark::DoNotOptimize(hash.value());
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(bytes.size()));
}

}  // namespace

BENCHMARK(content_hash)->Name("Hash/256MiB")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(frame, head_away, "head.json", true, true)
    ->Name("Dvr/head-away")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);
BENCHMARK_CAPTURE(frame, head_mip_away, "head-mip.json", true, true)
    ->Name("Mip/head-away")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);
BENCHMARK(floor_dispatch)
    ->Name("Floor/write:rays")
    ->ArgNames({"write", "lx", "ly", "rays"})
    ->Args({0, 8, 8, 1})
    ->Args({1, 8, 8, 1})
    ->Args({2, 8, 8, 1})
    ->Args({0, 8, 8, 0})
    ->Args({1, 8, 8, 0})
    ->Args({2, 8, 8, 0})
    ->Args({1, 16, 16, 1})
    ->Args({1, 32, 8, 1})
    ->Args({1, 64, 1, 1})
    ->Args({0, 16, 16, 1})
    ->Args({0, 8, 8, 2})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);
BENCHMARK_CAPTURE(plain_march, blobs256, "blobs.json")
    ->Name("PlainMarch/blobs256")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(plain_march, head, "head.json")
    ->Name("PlainMarch/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, blobs256, "blobs.json")
    ->Name("Dvr/blobs256")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, blobs256_dense, "blobs.json", false)
    ->Name("Dvr/blobs256/no_skipping")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, blobs256_sparse, "blobs-sparse.json")
    ->Name("Dvr/blobs256-sparse")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, blobs256_sparse_dense, "blobs-sparse.json", false)
    ->Name("Dvr/blobs256-sparse/no_skipping")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head, "head.json")
    ->Name("Dvr/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_dense, "head.json", false)
    ->Name("Dvr/head/no_skipping")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_mip, "head-mip.json")
    ->Name("Mip/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_minip, "head-minip.json")
    ->Name("Minip/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_average, "head-average.json")
    ->Name("Average/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_mip_dense, "head-mip.json", false)
    ->Name("Mip/head/no_skipping")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(frame, head_iso, "head-iso.json")
    ->Name("Iso/head")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(frame, head_iso_dense, "head-iso.json", false)
    ->Name("Iso/head/no_skipping")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_MAIN();
