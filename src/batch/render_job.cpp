#include "batch/render_job.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <future>
#include <memory>

#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "gpu/context.h"
#include "output/image_writer.h"
#include "render/scene_volume.h"
#include "scene/camera_path.h"

namespace volcast::batch {
namespace {

std::string settings_json(const scene::Scene& scene, const render::Renderer& renderer) {
    const auto& r = scene.render;
    nlohmann::json j;
    switch (r.mode) {
        case scene::Mode::dvr: j["mode"] = "dvr"; break;
        case scene::Mode::mip: j["mode"] = "mip"; break;
        case scene::Mode::minip: j["mode"] = "minip"; break;
        case scene::Mode::average: j["mode"] = "average"; break;
        case scene::Mode::iso: j["mode"] = "iso"; break;
    }
    if (r.value_range) j["value_range"] = {r.value_range->x, r.value_range->y};
    j["width"] = r.width;
    j["height"] = r.height;
    j["step"] = r.step;
    j["step_world"] = renderer.step_world();
    j["early_termination"] = renderer.early_termination();
    j["projection"] = scene.camera.projection == scene::Projection::perspective ? "perspective" : "orthographic";
    j["background"] = {r.background.r, r.background.g, r.background.b, r.background.a};
    return j.dump();
}

std::string error_json(const render::ErrorEstimate& e) {
    nlohmann::json j;
    j["rms"] = e.rms;
    j["max"] = e.max;
    j["early_termination_bound"] = e.early_termination;
    j["probe_pixels"] = e.pixels;
    j["method"] = "step halving on one pixel per 8x8 block";
    return j.dump();
}

// Progress on stderr: a bar with frames done, frames/s and ETA on a terminal; plain lines otherwise
// (logs, CI); nothing with --quiet.
class Progress {
public:
    explicit Progress(std::size_t total) : total_(total), start_(std::chrono::steady_clock::now()) {}
    ~Progress() {
        if (drawn_) std::fputc('\n', stderr);
    }
    void frame_done(std::int64_t frame, const std::filesystem::path& image) {
        ++done_;
        if (log::level() == log::Level::quiet) return;
        if (!::isatty(::fileno(stderr))) {
            log::info("frame " + std::to_string(frame) + " (" + std::to_string(done_) + "/" + std::to_string(total_) +
                      "): " + image.string());
            return;
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const double rate = seconds > 0 ? double(done_) / seconds : 0.0;
        const double eta = rate > 0 ? double(total_ - done_) / rate : 0.0;
        constexpr int kWidth = 30;
        const int filled = int(kWidth * double(done_) / double(total_));
        std::fprintf(stderr, "\rvolcast: [%.*s%*s] %zu/%zu frames, %.2f frames/s, ETA %.0f s ", filled,
                     "##############################", kWidth - filled, "", done_, total_, rate, eta);
        std::fflush(stderr);
        drawn_ = true;
    }

private:
    std::size_t total_, done_ = 0;
    std::chrono::steady_clock::time_point start_;
    bool drawn_ = false;
};

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

}  // namespace

void stop_between_frames_on_signals() {
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
}

std::string scene_hash(const scene::Scene& scene, const volume::Volume& volume) {
    ContentHash hash;
    hash.add(scene.canonical_json);
    hash.add(volume.origin);
    hash.add(volume.dims.data(), sizeof volume.dims);
    hash.add(&volume.spacing, sizeof volume.spacing);
    hash.add(volume.voxels.data(), volume.voxels.size());
    return hash.hex();
}

JobResult render_scene(const scene::Scene& scene, const JobOptions& options) {
    // What can be judged from the scene alone is judged before any loading.
    scene::check_camera_path(scene);
    const FramePattern pattern = FramePattern::parse(options.output_override ? options.output_override->string()
                                                                             : scene.output.pattern);
    const std::vector<std::int64_t> frames = select_frames(scene::frame_count(scene), options.frames);
    check_unique_frame_names(pattern, frames);

    const volume::Volume volume = render::load_scene_volume(scene.volume);
    log::detail("volume " + volume.origin + ": " + std::to_string(volume.dims[0]) + "x" +
                std::to_string(volume.dims[1]) + "x" + std::to_string(volume.dims[2]) + " " +
                std::string(to_string(volume.type)) + ", values " + std::to_string(volume.min_value) + " .. " +
                std::to_string(volume.max_value));

    gpu::Context context({options.device_selector, options.validation});
    const auto& device = context.device_info();
    log::info("device: " + device.name + " (" + gpu::to_string(device.kind) + "), driver " + device.driver);

    std::unique_ptr<render::Renderer> renderer_owner;
    try {
        renderer_owner = std::make_unique<render::Renderer>(context, volume, scene.transfer_function, scene.render,
                                                            scene.camera.projection);
    } catch (const InputError& e) {
        // The renderer judges what only the volume and the device can tell; say which scene it was.
        throw InputError(scene.source.string() + ": " + e.what());
    }
    render::Renderer& renderer = *renderer_owner;
    JobResult result;
    result.device = device.name + " / " + device.driver;
    result.scene_hash = scene_hash(scene, volume);

    std::ofstream stats;
    if (options.stats) {
        stats.open(*options.stats, std::ios::trunc);
        if (!stats) throw RuntimeError(options.stats->string() + ": cannot write the statistics file");
    }
    Progress progress(frames.size());
    std::future<void> pending_write;
    output::WriteOptions write;
    write.float_pixels = scene.output.pixel_type == scene::PixelType::float32;
    for (std::size_t n = 0; n < frames.size(); ++n) {
        if (g_stop_signal) throw Interrupted{int(g_stop_signal)};
        const std::int64_t f = frames[n];
        if (options.resume && output::read_metadata(pattern.name(f), "scene_hash") == result.scene_hash) {
            ++result.skipped;
            continue;
        }
        const scene::Camera camera = scene::camera_at(scene, f);
        try {
            renderer.update(scene::settings_at(scene, f));
        } catch (const InputError& e) {
            throw InputError(scene.source.string() + ": frame " + std::to_string(f) + ": " + e.what());
        }
        render::FrameTiming timing;
        Frame frame = renderer.render(camera, &timing, &result.error);
        result.timing.dispatch_ms += timing.dispatch_ms;
        result.timing.total_ms += timing.total_ms;
        const std::uint64_t samples = renderer.count_samples(camera);
        result.samples += samples;
        if (options.validation) {
            const auto messages = context.validation_messages();
            if (!messages.empty())
                throw RuntimeError("Vulkan validation reported " + std::to_string(messages.size()) +
                                   " message(s); first: " + messages.front());
        }
        const std::filesystem::path image = pattern.name(f);
        if (scene.render.aovs.any() && image.extension() != ".exr" && image.extension() != ".EXR" && n == 0)
            log::warn(image.string() + ": AOVs are written to EXR only; PNG frames get the colour alone");
        write.metadata = {{"version", VOLCAST_VERSION},
                          {"device", result.device},
                          {"scene_hash", result.scene_hash},
                          {"frame", std::to_string(f)},
                          {"settings", settings_json(scene, renderer)},
                          {"error_estimate", error_json(result.error)}};
        // Encode and write on a worker while the next frame renders; at most one write is in flight, and
        // waiting for it also rethrows its error here. (A pending write completes even when this loop
        // throws: the future's destructor waits for it.)
        if (pending_write.valid()) pending_write.get();
        pending_write = std::async(std::launch::async, [frame = std::move(frame), image, write] {
            output::write_image(frame, image, write);
        });
        result.images.push_back(image);
        if (options.stats) {
            nlohmann::json line = {{"frame", f},
                                   {"file", image.string()},
                                   {"dispatch_ms", timing.dispatch_ms},
                                   {"total_ms", timing.total_ms},
                                   {"samples", samples},
                                   {"device", result.device}};
            stats << line.dump() << '\n' << std::flush;
            if (!stats) throw RuntimeError(options.stats->string() + ": cannot write the statistics file");
        }
        result.image = image;
        if (frames.size() > 1) progress.frame_done(f, image);
    }
    if (pending_write.valid()) pending_write.get();
    if (g_stop_signal) throw Interrupted{int(g_stop_signal)};
    if (result.skipped) log::info("resumed: " + std::to_string(result.skipped) + " frame(s) already done");
    return result;
}

}  // namespace volcast::batch
