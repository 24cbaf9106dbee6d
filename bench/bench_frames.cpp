// Frame times on the device volcast would choose, all measured in one run so the ratios mean something:
//   PlainMarch/blobs256  the yardstick: trilinear samples only, same rays and steps
//   Dvr/blobs256         the DVR kernel on a 256^3 blobs volume, 512x512, step 0.5
//   Dvr/blobs256-sparse  the same blobs, transparent below 0.45: 9.5% of the bricks occupied
//   Dvr/head             the demo scene (Colin27 head), 512x512, step 0.5
//   .../no_skipping      the same without empty-space skipping (same image, bit for bit)
//   Mip|Minip|Average|Iso/head  the other modes on the head (scenes/head-*.json)
// Counters: ms per frame (GPU timestamps), samples per second (samples the march would take without
// skipping or early termination, so skipping shows as more per second) and the occupied fraction of
// the brick grid. Run: build/bench/volcast_bench
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "gpu/context.h"
#include "gpu/pipeline.h"
#include "render/march_params.h"
#include "render/renderer.h"
#include "render/scene_volume.h"
#include "scene/parse.h"
#include "support/dense_samples.h"

namespace volcast::shaders {
extern const std::span<const std::uint32_t> plain_march;
}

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

void frame(benchmark::State& state, const char* scene_name, bool skip_empty = true) {
    const scene::Scene s = bundled(scene_name);
    const volume::Volume v = render::load_scene_volume(s);
    render::RendererOptions options;
    options.empty_space_skipping = skip_empty;
    render::Renderer renderer(context(), v, s.transfer_function, s.render, s.camera.projection, options);
    state.counters["occupied"] = renderer.occupied_fraction();
    const std::uint64_t samples = bench::dense_sample_count(s.camera, s.render, v.extent(), renderer.step_world());
    double total = 0.0;
    for (auto _ : state) {
        render::FrameTiming t;
        benchmark::DoNotOptimize(renderer.render(s.camera, &t));
        state.SetIterationTime(t.dispatch_ms * 1e-3);
        total += t.dispatch_ms;
    }
    report(state, total, samples);
}

void plain_march(benchmark::State& state) {
    const scene::Scene s = bundled("blobs.json");
    const volume::Volume v = render::load_scene_volume(s);
    gpu::Context& ctx = context();
    // A Renderer for its sample count and resources' shapes; the yardstick kernel gets its own pipeline.
    render::Renderer renderer(ctx, v, s.transfer_function, s.render, s.camera.projection);
    const std::uint64_t samples = bench::dense_sample_count(s.camera, s.render, v.extent(), renderer.step_world());
    render::GpuVolume gv = render::upload_volume(ctx, v);
    const auto table = render::make_step_table(s.transfer_function, 2, 0.5);
    const auto params_value = render::make_params(s.camera, s.render, v.extent(), renderer.step_world(), 0.0, gv, table,
                                                  render::PixelGrid{1, 0, s.render.width, s.render.height});
    gpu::Buffer params(ctx, sizeof params_value, VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    std::memcpy(params.mapped(), &params_value, sizeof params_value);
    gpu::ImageDesc out_desc;
    out_desc.type = VK_IMAGE_TYPE_2D;
    out_desc.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    out_desc.width = s.render.width;
    out_desc.height = s.render.height;
    out_desc.usage = VK_IMAGE_USAGE_STORAGE_BIT;
    gpu::Image out(ctx, out_desc, false);
    const std::array<VkDescriptorType, 4> bindings = {
        VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};
    const std::array<gpu::SpecializationConstant, 3> constants = {
        {{VC_SPEC_LOCAL_SIZE_X, 8}, {VC_SPEC_LOCAL_SIZE_Y, 8}, {VC_SPEC_ORTHOGRAPHIC, 0}}};
    gpu::ComputePipeline pipeline(ctx, shaders::plain_march, bindings, constants);
    pipeline.bind_buffer(VC_BINDING_PARAMS, params);
    pipeline.bind_sampled_image(VC_BINDING_VOLUME, gv.image);
    pipeline.bind_storage_image(VC_BINDING_OUTPUT, out);
    // The yardstick ignores the TF table, but every binding of the set must be valid.
    gpu::Buffer table_buffer(ctx, table.entries.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    pipeline.bind_buffer(VC_BINDING_TF_TABLE, table_buffer);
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
            pipeline.record_dispatch(cmd, (s.render.width + 7) / 8, (s.render.height + 7) / 8);
        });
    };
    dispatch();  // warm-up
    double total = 0.0;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        dispatch();
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        state.SetIterationTime(ms * 1e-3);
        total += ms;
    }
    report(state, total, samples);
}

}  // namespace

BENCHMARK(plain_march)->Name("PlainMarch/blobs256")->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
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
