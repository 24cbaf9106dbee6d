#include "batch/render_job.h"

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <future>
#include <memory>

#include "batch/output_guard.h"
#include "batch/scene_checks.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/log.h"
#include "gpu/context.h"
#include "output/image_reader.h"
#include "output/image_writer.h"
#include "render/gpu_volume.h"
#include "render/march_params.h"
#include "render/scene_volume.h"
#include "render/step_search.h"
#include "scene/camera_path.h"

namespace volcast::batch {
namespace {

// What the frame was rendered with: the scene's settings as animated at this frame.
std::string settings_json(const scene::Scene& scene, const scene::RenderSettings& r, double step_world,
                          double early_termination) {
    nlohmann::json j;
    j["mode"] = scene::to_string(r.mode);
    if (r.value_range) j["value_range"] = {r.value_range->x, r.value_range->y};
    j["width"] = r.width;
    j["height"] = r.height;
    j["step"] = r.step;
    j["step_world"] = step_world;
    j["early_termination"] = early_termination;
    if (render::adaptive_steps(r)) j["adaptive_steps"] = true;  // step is then the base step
    if (r.mode == scene::Mode::iso) {
        nlohmann::json isovalues = nlohmann::json::array();
        for (const auto& surface : r.isosurfaces) isovalues.push_back(surface.value);
        j["isovalues"] = isovalues;
    }
    j["projection"] = scene::to_string(scene.camera.projection);
    j["background"] = {r.background.r, r.background.g, r.background.b, r.background.a};
    return j.dump();
}

std::string error_json(const render::ErrorEstimate& e) {
    nlohmann::json j;
    j["rms"] = e.rms;
    j["max"] = e.max;
    j["early_termination_bound"] = e.early_termination;
    j["probe_pixels"] = e.pixels;
    j["contrast_pixels"] = e.contrast_pixels;
    j["method"] = e.contrast_pixels ? "step halving on the centre of every 8x8 block (rms, max) and on its pixel of "
                                      "greatest contrast (max)"
                                    : "step halving on the centre of every 8x8 block";
    return j.dump();
}

// Progress on stderr: a bar with frames done, frames/s and ETA on a terminal; plain lines otherwise
// (logs, CI); nothing with --quiet.
// The camera as OpenEXR's standard attributes state it (ImfStandardAttributes.h, as RenderMan's): row
// vectors times the matrix; camera space left-handed, x right, y up, z along the view; NDC (0, 0) the
// image's top-left corner, (1, 1) its bottom-right, after the homogeneous divide.
struct CameraMatrices {
    std::array<float, 16> world_to_camera{}, world_to_ndc{};
};
CameraMatrices camera_matrices(const scene::Camera& camera, std::uint32_t width, std::uint32_t height) {
    const render::CameraBasis basis = render::camera_basis(camera, width, height);
    const glm::dvec3 forward = basis.forward, right = basis.right, up = basis.true_up;
    double view[4][4] = {};  // [row][column]
    for (int i = 0; i < 3; ++i) {
        view[i][0] = right[i];
        view[i][1] = up[i];
        view[i][2] = forward[i];
    }
    view[3][0] = -glm::dot(camera.eye, right);
    view[3][1] = -glm::dot(camera.eye, up);
    view[3][2] = -glm::dot(camera.eye, forward);
    view[3][3] = 1.0;
    double projection[4][4] = {};
    // The image plane's half extents: tangents of the half angles (perspective) or half the size.
    const double tx = basis.u_scale, ty = basis.v_scale;
    if (camera.projection == scene::Projection::perspective) {
        projection[0][0] = 0.5 / tx;  // x' = (x / (z tx) + 1) / 2, with w' = z
        projection[2][0] = 0.5;
        projection[1][1] = -0.5 / ty;  // y' = (1 - y / (z ty)) / 2
        projection[2][1] = 0.5;
        projection[2][2] = 1.0;
        projection[2][3] = 1.0;
    } else {
        projection[0][0] = 0.5 / tx;  // x' = (x / tx + 1) / 2
        projection[3][0] = 0.5;
        projection[1][1] = -0.5 / ty;
        projection[3][1] = 0.5;
        projection[2][2] = 1.0;
        projection[3][3] = 1.0;
    }
    CameraMatrices out;
    for (std::size_t r = 0; r < 4; ++r)
        for (std::size_t c = 0; c < 4; ++c) {
            double ndc = 0.0;
            for (std::size_t k = 0; k < 4; ++k) ndc += view[r][k] * projection[k][c];
            out.world_to_camera[4 * r + c] = float(view[r][c]);
            out.world_to_ndc[4 * r + c] = float(ndc);
        }
    return out;
}

class Progress {
public:
    explicit Progress(std::size_t total) : total_(total), start_(std::chrono::steady_clock::now()) {}
    ~Progress() {
        if (drawn_) std::fputc('\n', stderr);
    }
    void frame_done(std::int64_t frame, const std::filesystem::path& image) {
        ++done_;
        // A single frame needs no progress: the command's own report names it.
        if (total_ <= 1 || log::level() == log::Level::quiet) return;
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const double rate = seconds > 0 ? double(done_) / seconds : 0.0;
        const double eta = rate > 0 ? double(total_ - done_) / rate : 0.0;
        if (!::isatty(::fileno(stderr))) {
            // A log file gets one line per frame, with what a bar would show: how long, how long still.
            char timing[96];
            std::snprintf(timing, sizeof timing, ", %.1f s elapsed, ETA %.0f s", seconds, eta);
            log::info("frame " + std::to_string(frame) + " (" + std::to_string(done_) + "/" + std::to_string(total_) +
                      "): " + image.string() + timing);
            return;
        }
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

// Encodes and writes frames on worker threads while the device renders the next ones. At most `capacity`
// writes are pending; finishing one rethrows its error here. (Pending writes complete even when the job
// throws: each future's destructor waits for its write.)
class WriteQueue {
public:
    WriteQueue(std::size_t capacity, Progress& progress) : capacity_(capacity), progress_(progress) {}

    void push(std::int64_t frame, std::filesystem::path image, Frame pixels, output::WriteOptions options) {
        while (pending_.size() >= capacity_) finish(pending_.begin());
        auto done = std::async(std::launch::async, [pixels = std::move(pixels), image, options = std::move(options)] {
            output::write_image(pixels, image, options);
        });
        pending_.push_back({frame, std::move(image), std::move(done)});
    }
    // Finishes the writes already done, without waiting for the others.
    void reap() {
        for (auto it = pending_.begin(); it != pending_.end();) {
            if (it->done.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
                it = finish(it);
            else
                ++it;
        }
    }
    void drain() {
        while (!pending_.empty()) finish(pending_.begin());
    }

private:
    struct Pending {
        std::int64_t frame;
        std::filesystem::path image;
        std::future<void> done;
    };
    std::deque<Pending>::iterator finish(const std::deque<Pending>::iterator& it) {
        it->done.get();
        progress_.frame_done(it->frame, it->image);
        return pending_.erase(it);
    }
    std::size_t capacity_;
    Progress& progress_;
    std::deque<Pending> pending_;
};

// Fails the job when the validation layer (asked for with --vk-validation) has spoken, naming the frame.
void check_validation(const gpu::Context& context, const JobOptions& options, std::int64_t frame) {
    if (!options.validation) return;
    const auto messages = context.validation_messages();
    if (!messages.empty())
        throw RuntimeError("frame " + std::to_string(frame) + ": Vulkan validation reported " +
                           std::to_string(messages.size()) + " message(s); first: " + messages.front());
}

// ": <what the system said>" after a failed stream operation, when it said anything.
std::string os_reason() { return errno ? std::string(": ") + std::strerror(errno) : std::string(); }

// Where a sequence's frames go once read back: image files with their provenance (encoded and written
// on worker threads), --stats lines, progress and the job's totals.
class FrameSink {
public:
    FrameSink(const scene::Scene& scene, const OutputTarget& output, const JobOptions& options, std::size_t frames,
              JobResult& result)
        : scene_(scene), output_(output), options_(options), result_(result), progress_(frames),
          writes_(kEncodeWorkers, progress_) {
        write_.format = output.format;
        write_.pixel_type = output.pixel_type;
        write_.compression = output.compression;
        if (options.stats) {
            errno = 0;
            stats_.open(*options.stats, options.stats_append ? std::ios::app : std::ios::trunc);
            if (!stats_) throw OutputError(options.stats->string(), "cannot write the statistics file" + os_reason());
        }
    }

    void take(render::RenderedFrame rendered) {
        const std::int64_t frame = rendered.number;
        result_.timing.dispatch_ms += rendered.timing.dispatch_ms;
        result_.timing.total_ms += rendered.timing.total_ms;
        const render::ErrorEstimate& error = *rendered.error;
        if (result_.images.empty() || error.rms > result_.error.rms) {
            result_.error = error;
            result_.worst_frame = frame;
        }
        result_.samples += rendered.samples_taken;
        const std::filesystem::path image = output_.pattern.name(frame);
        write_.metadata = {
            {"version", VOLCAST_VERSION},
            {"device", result_.device},
            {"scene_hash", result_.scene_hash},
            {"frame", std::to_string(frame)},
            {"settings", settings_json(scene_, rendered.settings, rendered.step_world, rendered.early_termination)},
            {"error_estimate", error_json(error)}};
        const CameraMatrices matrices =
            camera_matrices(scene::camera_at(scene_, frame), scene_.render.width, scene_.render.height);
        write_.world_to_camera = matrices.world_to_camera;
        write_.world_to_ndc = matrices.world_to_ndc;
        writes_.push(frame, image, std::move(rendered.frame), write_);
        result_.images.push_back(image);
        result_.image = image;
        if (options_.stats) write_stats(frame, image, rendered);
        writes_.reap();
    }

    void drain() { writes_.drain(); }

private:
    // Encoding a frame (half floats, compression) costs about what a small frame's dispatch does: two
    // workers keep up with the device without starving it of cores.
    static constexpr std::size_t kEncodeWorkers = 2;

    void write_stats(std::int64_t frame, const std::filesystem::path& image, const render::RenderedFrame& rendered) {
        nlohmann::json line = {{"frame", frame},
                               {"file", image.string()},
                               {"dispatch_ms", rendered.timing.dispatch_ms},
                               {"total_ms", rendered.timing.total_ms},
                               {"samples", rendered.samples_taken},
                               {"step", rendered.settings.step},
                               {"device", result_.device},
                               {"error", nlohmann::json::parse(error_json(*rendered.error))}};
        // File names need not be UTF-8 (-o takes any bytes); JSON must be: replace what is not.
        errno = 0;
        stats_ << line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n' << std::flush;
        if (!stats_) throw OutputError(options_.stats->string(), "cannot write the statistics file" + os_reason());
    }

    const scene::Scene& scene_;
    const OutputTarget& output_;
    const JobOptions& options_;
    JobResult& result_;
    std::ofstream stats_;
    Progress progress_;
    WriteQueue writes_;  // after progress_, which it reports to
    output::WriteOptions write_;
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
    if (const auto& image = scene.transfer_function.image)  // the picture is an input like the voxels
        hash.add(image->pixels.data(), image->pixels.size() * sizeof(image->pixels[0]));
    hash.add(volume.origin);
    hash.add(volume.dims.data(), sizeof volume.dims);
    hash.add(&volume.spacing, sizeof volume.spacing);
    hash.add(volume.voxels.data(), volume.voxels.size());
    if (const auto& sparse = volume.sparse) {
        hash.add(sparse->shift.data(), sizeof sparse->shift);
        hash.add(sparse->brick.data(), sparse->brick.size() * sizeof(sparse->brick[0]));
        hash.add(sparse->constant.data(), sparse->constant.size() * sizeof(sparse->constant[0]));
        hash.add(sparse->values.data(), sparse->values.size() * sizeof(sparse->values[0]));
    }
    return hash.hex();
}

namespace {

// What no kernel can do, for the scene's settings and, when it is animated, every frame's (a keyframed
// step), named by the scene key at fault and, for an animated setting, the frame.
void check_feasible(const volume::Volume& volume, const scene::Scene& scene) {
    const auto pointer = [](const render::Infeasible& why) {
        return why.setting == render::Infeasible::Setting::step ? "/render/step" : "/volume/dims";
    };
    if (const auto why = render::find_infeasible(volume, scene.render))
        throw SceneError(scene.source.string(), pointer(*why), why->reason);
    if (!scene.animation) return;
    for (std::int64_t f = 0; f < scene::frame_count(scene); ++f) {
        // An animated setting has no one place in the file: the frame says where it was reached.
        if (const auto why = render::find_infeasible(volume, scene::settings_at(scene, f)))
            throw SceneError(scene.source.string() + ": frame " + std::to_string(f), pointer(*why), why->reason);
    }
}

}  // namespace

namespace {

// A picture transfer function's pixels, bottom row first (row 0 holds the lowest gradients).
void load_transfer_image(scene::Scene& scene) {
    auto& image = scene.transfer_function.image;
    if (!image) return;
    output::RgbaImage picture;
    try {
        picture = output::read_rgba_image(image->file);
    } catch (const InputError& e) {
        throw SceneError(scene.source.string(), "/transfer_function/image", e.what());
    }
    // 2^24 pixels (256 MiB on the device): far past any resolution a transfer function has use for.
    if (std::uint64_t(picture.width) * picture.height > (1u << 24))
        throw SceneError(scene.source.string(), "/transfer_function/image",
                         image->file.string() + ": " + std::to_string(picture.width) + "x" +
                             std::to_string(picture.height) + " pixels; a transfer function image may have 2^24");
    image->width = picture.width;
    image->height = picture.height;
    image->pixels.resize(picture.pixels.size());
    for (std::uint32_t row = 0; row < picture.height; ++row)
        std::copy_n(picture.pixels.begin() + std::ptrdiff_t(std::size_t(picture.height - 1 - row) * picture.width),
                    picture.width, image->pixels.begin() + std::ptrdiff_t(std::size_t(row) * picture.width));
}

// The device the job will run on, surveyed (no logical device is made): a check that refuses volumes it
// cannot hold. None when no device is found or fits the selector: render_job then says why.
volume::ShapeCheck device_fit_check(const scene::Scene& scene, const std::string& selector) {
    gpu::DeviceChoice choice;
    try {
        choice = gpu::survey_devices(selector);
    } catch (const std::exception& e) {
        log::detail(std::string("no device survey before loading: ") + e.what());
        return {};
    }
    if (choice.chosen < 0) return {};
    const gpu::DeviceCandidate device = choice.verdicts[std::size_t(choice.chosen)].candidate;
    const std::string what =
        scene.volume.file.empty() ? "procedural:" + scene.volume.procedural : scene.volume.file.string();
    return [device, what](const volume::VolumeShape& shape) {
        render::check_volume_fits(shape, device.capacity, device.name, what);
    };
}

}  // namespace

PreparedJob prepare_job(const std::filesystem::path& scene_file, std::span<const scene::Override> overrides,
                        const JobOptions& options) {
    return prepare_job(scene::load_scene(scene_file, overrides), options);
}

PreparedJob prepare_job(scene::Scene scene, const JobOptions& options, std::optional<volume::Volume> loaded) {
    // What can be judged from the scene alone is judged before any loading; a framed camera's path waits
    // for the volume's box.
    if (!scene.camera.frame) scene::check_camera_path(scene);
    OutputTarget output = scene.output;
    if (options.output_override) {
        const std::string name = options.output_override->string();
        const auto format = image_format_of(name);
        if (!format)
            throw InputError("--output " + name + ": unknown image format \"" +
                             options.output_override->extension().string() + "\" (use " + kImageExtensions + ")");
        output = {FramePattern::parse(name), *format, scene.output.pixel_type, scene.output.compression};
    }
    std::vector<std::int64_t> frames = select_frames(scene::frame_count(scene), options.frames);
    check_unique_frame_names(output.pattern, frames);
    // Before anything is read or written: no output may replace one of the scene's own inputs.
    const std::vector<NamedFile> outputs =
        job_outputs(output.pattern, options.output_override ? "--output" : "output.path", frames,
                    options.stats ? &*options.stats : nullptr);
    check_outputs_spare_inputs(scene_inputs(scene), outputs);
    check_outputs_join_no_source(scene.volume.file, outputs);
    // Warned here, so validate says it too.
    if (scene.render.aovs.any() && output.format != ImageFormat::exr)
        log::warn(output.pattern.text() + ": AOVs are written to EXR only; PNG frames get the colour alone");
    PreparedJob job{std::move(scene), {}, std::move(output), std::move(frames), {}, {}};
    if (job.frames.empty()) return job;  // a shard with no frame: nothing to load

    // A volume the device cannot hold is refused once its header is read, before its voxels are.
    const volume::ShapeCheck fits = device_fit_check(job.scene, options.device_selector);
    if (loaded) {
        job.volume = render::reduce_scene_volume(std::move(*loaded), job.scene, fits);
        render::place_volume(job.volume, job.scene);
    } else {
        job.volume = render::load_scene_volume(job.scene, fits);
    }
    resolve_for_volume(job.scene, job.volume);
    load_transfer_image(job.scene);
    const volume::Volume& volume = job.volume;
    log::detail("volume " + volume.origin + ": " + std::to_string(volume.dims[0]) + "x" +
                std::to_string(volume.dims[1]) + "x" + std::to_string(volume.dims[2]) + " " +
                std::string(to_string(volume.type)) + ", values " + std::to_string(volume.min_value) + " .. " +
                std::to_string(volume.max_value));

    // What the volume tells (a keyframed step no ray could finish) is judged for every frame before any
    // device work, not after the frames before it are rendered.
    check_feasible(volume, job.scene);
    warn_if_nothing_shows(job.scene, volume, job.frames);

    // --resume: the frames already on disk from this very scene are found before the device is woken, so
    // a resubmitted farm job whose frames are all done costs a volume load and nothing more.
    job.scene_hash = scene_hash(job.scene, volume);
    if (options.resume) {
        // A killed run's temporary files go first; then a frame counts as done only if it reads back
        // whole and matches its checksum.
        std::vector<std::filesystem::path> names;
        for (const std::int64_t f : job.frames) names.emplace_back(job.output.pattern.name(f));
        if (const std::size_t removed = output::remove_stale_temporaries(names))
            log::info("resume: removed " + std::to_string(removed) + " temporary file(s) an interrupted run left");
    }
    for (const std::int64_t f : job.frames) {
        if (!(options.resume && output::is_finished_frame(job.output.pattern.name(f), job.scene_hash)))
            job.todo.push_back(f);
    }
    return job;
}

namespace {

// render.tolerance: the frame's step, found by the error estimates of trial passes (render/step_search.h).
double step_for_tolerance(render::Renderer& renderer, const volume::Volume& volume,
                          const scene::RenderSettings& settings, const scene::Camera& camera, std::int64_t frame) {
    const render::StepChoice choice = render::choose_step(renderer, volume, settings, camera, frame);
    const bool max = settings.tolerance->measure == scene::Tolerance::Measure::max;
    char text[256];
    std::snprintf(text, sizeof text,
                  "frame %lld: step %.4g voxels, estimated error %s %.3g for a tolerance of %.3g (%d trials)",
                  static_cast<long long>(frame), choice.step, max ? "max" : "rms",
                  max ? choice.error.max : choice.error.rms, settings.tolerance->value, choice.trials);
    if (!choice.met)
        log::warn(std::string(text) + ": the finest step allowed misses the tolerance");
    else
        log::detail(text);
    return choice.step;
}

}  // namespace

JobResult render_job(PreparedJob& job, const JobOptions& options) {
    JobResult result;
    result.scene_hash = job.scene_hash;
    result.skipped = job.frames.size() - job.todo.size();
    if (result.skipped) log::info("resumed: " + std::to_string(result.skipped) + " frame(s) already done");
    if (job.todo.empty()) return result;
    const scene::Scene& scene = job.scene;
    const volume::Volume& volume = job.volume;
    const std::vector<std::int64_t>& todo = job.todo;

    gpu::Context context({options.device_selector, options.validation});
    const auto& device = context.device_info();
    log::info("device: " + device.name + " (" + gpu::to_string(device.kind) + "), driver " + device.driver);

    // prepare_job judged the settings of every frame, so neither this nor update() below refuses them.
    render::Renderer renderer(context, volume, scene.transfer_function, scene.render, scene.camera.projection);
    log::detail("kernel: " + render::describe(renderer.variant(), renderer.occupied_fraction()) + "; pipeline " +
                std::to_string(std::lround(renderer.pipeline_ms())) + " ms");
    log::detail("volume on the device: " + renderer.residency());
    // What the frames read of the volume from here on is its geometry (dims, spacing, range): its voxels
    // are on the device. On lavapipe the device's memory is the host's, so this halves what a large
    // volume costs.
    std::vector<std::byte>().swap(job.volume.voxels);
    job.volume.sparse.reset();
    result.device = device.name + " / " + device.driver;

    // render.tolerance picks each frame's step where there is one to pick; the cell walks are exact.
    const bool search_steps = scene.render.tolerance && render::marches_in_steps(scene.render.mode);
    if (scene.render.tolerance && !search_steps)
        log::detail(std::string("render.tolerance: mode ") + scene::to_string(scene.render.mode) +
                    " walks cells exactly; there is no step to choose");
    FrameSink sink(scene, job.output, options, todo.size(), result);
    auto finish_oldest = [&] {
        render::RenderedFrame rendered = renderer.collect();
        check_validation(context, options, rendered.number);
        sink.take(std::move(rendered));
    };
    // The device always holds the next frame while the host reads back, judges and hands the previous
    // one to the encoders.
    for (const std::int64_t f : todo) {
        if (g_stop_signal) break;  // the frames already on the device are finished and written below
        scene::RenderSettings settings = scene::settings_at(scene, f);
        const scene::Camera camera = scene::camera_at(scene, f);
        if (search_steps) settings.step = step_for_tolerance(renderer, volume, settings, camera, f);
        renderer.update(settings);
        renderer.submit({f, camera});
        check_validation(context, options, f);  // recording and submission are validated here, before it runs
        if (renderer.in_flight() == renderer.frames_in_flight()) finish_oldest();
    }
    while (renderer.in_flight() > 0) finish_oldest();
    sink.drain();
    if (g_stop_signal) throw Interrupted(int(g_stop_signal));
    return result;
}

}  // namespace volcast::batch
