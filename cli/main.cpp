// volcast: the command line. Parses arguments, wires the rooms together, and maps errors to exit codes
// (cli/errors.h): 0 success, 1 runtime failure (no device, out of memory, a failed write), 2 bad input or
// usage, 128 + signal for a sequence stopped by SIGINT or SIGTERM.
#include <CLI/CLI.hpp>

#include "compare_command.h"
#include "errors.h"
#include "histogram_plot.h"
#include "reference_docs.h"
#include "test_command.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <new>
#include <optional>
#include <string>

#include "batch/quick_scene.h"
#include "batch/render_job.h"
#include "core/error.h"
#include "core/image_format.h"
#include "core/log.h"
#include "gpu/context.h"
#include "output/image_writer.h"
#include "render/renderer.h"
#include "scene/framing.h"
#include "scene/parse.h"
#include "scene/presets.h"
#include "scene/schema.h"
#include "volume/registry.h"
#include "volume/statistics.h"

namespace {

using volcast::cli::kExitInput;
using volcast::cli::kExitRuntime;

constexpr std::size_t kInfoBins = 32;  // a terminal's worth of lines

// JSON for scripts; file names need not be UTF-8, so what is not is replaced.
void print_json(const nlohmann::json& j) {
    std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
}

int run_devices(const std::string& selector, bool as_json) {
    const auto choice = volcast::gpu::survey_devices(selector);
    if (as_json) {
        nlohmann::json devices = nlohmann::json::array();
        for (const auto& v : choice.verdicts)
            devices.push_back({{"index", v.candidate.index},
                               {"name", v.candidate.name},
                               {"kind", volcast::gpu::to_string(v.candidate.kind)},
                               {"driver", v.candidate.driver},
                               {"chosen", v.chosen},
                               {"reason", v.reason}});
        print_json({{"devices", devices}});
        return choice.chosen >= 0 ? 0 : kExitRuntime;
    }
    if (choice.verdicts.empty()) {
        std::printf("no Vulkan devices (install a driver, e.g. mesa-vulkan-drivers for lavapipe)\n");
        return kExitRuntime;
    }
    for (const auto& v : choice.verdicts) {
        std::printf("%s [%u] %s (%s), driver %s\n    %s\n", v.chosen ? "*" : " ", v.candidate.index,
                    v.candidate.name.c_str(), volcast::gpu::to_string(v.candidate.kind).c_str(),
                    v.candidate.driver.c_str(), v.reason.c_str());
    }
    return choice.chosen >= 0 ? 0 : kExitRuntime;
}

// volcast info: what a transfer-function designer needs to know about a volume file, from the same
// loaders render uses.
// --histogram OUT.png [--tf SCENE]: the plot of the histogram, with the scene's TF over it.
struct HistogramRequest {
    std::optional<std::string> plot;
    std::optional<std::string> tf_scene;
    std::int64_t index = 0;  // --index: the volume of a 4-D file described
};

int run_info(const std::string& file, bool as_json, const HistogramRequest& histogram) {
    if (file.empty()) throw volcast::InputError("info: empty volume file name");
    if (histogram.tf_scene && !histogram.plot)
        throw volcast::InputError("--tf: draws over --histogram OUT.png; give both");
    // The scene first: its mistakes are cheaper to find than the volume's loading.
    std::optional<volcast::scene::TransferFunction> tf;
    if (histogram.tf_scene) {
        tf = volcast::scene::load_scene(*histogram.tf_scene).transfer_function;
        if (!tf->shapes.empty())
            throw volcast::InputError("--tf " + *histogram.tf_scene +
                                      ": a 2-D transfer function (shapes) has no curve over a histogram of values");
    }
    const auto& format = volcast::volume::choose_format(file, {});
    // Which volume of a 4-D file (the first unless --index says), and NaN voxels kept (a statistical
    // map's outside): counted apart, as a scene's "nan": "transparent" would show them.
    const auto takes = [&](std::string_view option) {
        return std::find(format.options.begin(), format.options.end(), option) != format.options.end();
    };
    volcast::VolumeOptions options;
    if (takes("index")) options.index = histogram.index;
    if (takes("nan")) options.nan = std::numeric_limits<double>::quiet_NaN();
    const volcast::volume::Volume volume = format.load(file, options, {});
    const auto stats = volcast::volume::value_statistics(volume, kInfoBins);
    if (histogram.plot) {
        const auto target = volcast::image_format_of(*histogram.plot);
        if (target != volcast::ImageFormat::png)
            throw volcast::InputError("--histogram " + *histogram.plot + ": the plot is a PNG; name it *.png");
        volcast::output::WriteOptions options;
        options.format = volcast::ImageFormat::png;
        options.metadata = {{"histogram_of", file}};
        volcast::output::write_image(
            volcast::cli::plot_histogram(volcast::volume::value_statistics(volume, volcast::cli::kPlotBins), tf),
            *histogram.plot, options);
        if (!as_json)
            std::printf("histogram plot %s: %zu bins over %g .. %g, log counts%s\n", histogram.plot->c_str(),
                        volcast::cli::kPlotBins, stats.min, stats.max,
                        tf ? "; the scene's TF over it (opacity curve, colour band)" : "");
    }
    const std::string type(volcast::to_string(volume.type));
    // The frame the file states ("LAS": voxel axes toward left, anterior, superior), which render applies
    // by default (volume.placement); "voxel axes" when the file states none.
    std::string orientation = "voxel axes";
    if (volume.frame) {
        const auto how = volcast::volume::describe_frame(*volume.frame);
        orientation =
            how.codes + (how.oblique_degrees > 0.01
                             ? " (oblique by " + volcast::volume::number_string(how.oblique_degrees) + " degrees)"
                             : std::string());
    }
    // Where `"placement": "file"` puts the box (its centre, world units, RAS), when the file says.
    std::optional<glm::dvec3> centre;
    if (volume.frame && volume.frame_origin) centre = volcast::volume::file_box_centre(volume);
    if (as_json) {
        nlohmann::json j = {{"file", file},
                            {"format", std::string(format.name)},
                            {"dims", volume.dims},
                            {"type", type},
                            {"spacing", {volume.spacing.x, volume.spacing.y, volume.spacing.z}},
                            {"orientation", orientation},
                            {"min", stats.min},
                            {"max", stats.max},
                            {"fraction_at_min", stats.fraction_at_min},
                            {"nan_voxels", stats.nan_voxels},
                            {"histogram", {{"min", stats.min}, {"max", stats.max}, {"counts", stats.histogram}}}};
        for (std::size_t k = 0; k < stats.percentiles.size(); ++k)
            j["percentiles"][volcast::volume::number_string(stats.kPercentiles[k])] = stats.percentiles[k];
        if (!volume.header_facts.empty()) j["header"] = volume.header_facts;
        if (centre) j["centre"] = {centre->x, centre->y, centre->z};
        print_json(j);
        return 0;
    }
    std::printf("%s: %s, %s %s, spacing %g x %g x %g (world units per voxel), orientation %s\n", file.c_str(),
                std::string(format.name).c_str(), volcast::volume::dims_string(volume.dims).c_str(), type.c_str(),
                volume.spacing.x, volume.spacing.y, volume.spacing.z, orientation.c_str());
    if (centre)
        std::printf("placed by the file: the box centred at [%g, %g, %g], voxel 0 at [%g, %g, %g]\n", centre->x,
                    centre->y, centre->z, volume.frame_origin->x, volume.frame_origin->y, volume.frame_origin->z);
    for (const std::string& fact : volume.header_facts) std::printf("  %s\n", fact.c_str());
    std::printf("values %g .. %g; percentiles 1 / 50 / 99: %g / %g / %g; %.1f%% of the voxels at the minimum\n",
                stats.min, stats.max, stats.percentiles[0], stats.percentiles[1], stats.percentiles[2],
                100.0 * stats.fraction_at_min);
    if (stats.nan_voxels > 0)
        std::printf(
            "%llu of %zu voxels are NaN, in none of these figures (a scene needs \"nan\": a value, or "
            "\"transparent\")\n",
            static_cast<unsigned long long>(stats.nan_voxels), volume.voxel_count());
    // Bars on a log scale: background voxels outnumber tissue by orders of magnitude.
    const std::uint64_t most = *std::max_element(stats.histogram.begin(), stats.histogram.end());
    const double width = (stats.max - stats.min) / double(stats.histogram.size());
    std::printf("histogram, %zu bins, log scale:\n", stats.histogram.size());
    for (std::size_t b = 0; b < stats.histogram.size(); ++b) {
        const std::uint64_t count = stats.histogram[b];
        const int bar = most > 0 ? int(std::lround(40.0 * std::log1p(double(count)) / std::log1p(double(most)))) : 0;
        std::printf("  %12.6g .. %-12.6g %-40s %llu\n", stats.min + width * double(b),
                    stats.min + width * double(b + 1), std::string(std::size_t(bar), '#').c_str(),
                    static_cast<unsigned long long>(count));
    }
    return 0;
}

// --unset before --set, so that `--unset camera.eye --set camera.frame=auto` reads as it is meant.
std::vector<volcast::scene::Override> parse_overrides(const std::vector<std::string>& texts,
                                                      const std::vector<std::string>& unset = {}) {
    std::vector<volcast::scene::Override> overrides;
    overrides.reserve(texts.size() + unset.size());
    for (const auto& path : unset) overrides.push_back(volcast::scene::parse_unset(path));
    for (const auto& text : texts) overrides.push_back(volcast::scene::parse_override(text));
    return overrides;
}

// A scene named "-" is read from standard input and anchored at the current folder (its relative paths,
// and messages, say "<stdin>").
volcast::scene::Scene load_scene_argument(const std::string& file,
                                          const std::vector<volcast::scene::Override>& overrides) {
    if (file != "-") return volcast::scene::load_scene(file, overrides);
    std::string text;
    char buffer[65536];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, stdin)) > 0) {
        text.append(buffer, n);
        if (text.size() > (std::size_t{16} << 20))
            throw volcast::InputError("<stdin>: scene is more than the limit of 16 MiB");
    }
    if (std::ferror(stdin)) throw volcast::InputError("<stdin>: cannot read the scene from standard input");
    return volcast::scene::parse_scene(text, std::filesystem::current_path() / "<stdin>", overrides);
}

// Everything short of rendering: the scene, its volume, and what the kernels can do with them.
int run_validate(const std::string& file, const std::vector<volcast::scene::Override>& overrides, bool as_json) {
    const auto job = volcast::batch::prepare_job(load_scene_argument(file, overrides), {});
    const auto& scene = job.scene;
    const auto& volume = job.volume;
    if (as_json) {
        print_json({{"file", file},
                    {"valid", true},
                    {"version", scene.version},
                    {"mode", volcast::scene::to_string(scene.render.mode)},
                    {"frames", job.frames.size()},
                    {"volume",
                     {{"origin", volume.origin},
                      {"dims", volume.dims},
                      {"type", std::string(volcast::to_string(volume.type))},
                      {"min", volume.min_value},
                      {"max", volume.max_value}}}});
        return 0;
    }
    std::printf("%s: valid (version %d); volume %s, %lldx%lldx%lld %s, values %g .. %g\n", file.c_str(), scene.version,
                volume.origin.c_str(), static_cast<long long>(volume.dims[0]), static_cast<long long>(volume.dims[1]),
                static_cast<long long>(volume.dims[2]), std::string(volcast::to_string(volume.type)).c_str(),
                volume.min_value, volume.max_value);
    return 0;
}

// A scene is "-", a *.json name, or a file whose first non-blank byte opens a JSON object; anything else
// given to render is a volume file for the one-line render.
bool names_scene(const std::string& file) {
    if (file == "-") return true;
    std::string lower = file;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (lower.size() >= 5 && lower.compare(lower.size() - 5, 5, ".json") == 0) return true;
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) return true;  // not there: the scene loader says so, with the name
    int c = 0;
    while ((c = std::fgetc(f)) == ' ' || c == '\t' || c == '\n' || c == '\r') {}
    std::fclose(f);
    return c == '{';
}

// The one-line render's wishes (--mode, --preset, --view), checked before the volume is read.
struct QuickFlags {
    std::string mode, preset, view;
    bool given = false;
};

volcast::batch::QuickRequest quick_request(const std::string& file, const QuickFlags& flags,
                                           const std::string& output) {
    volcast::batch::QuickRequest request;
    request.volume_file = file;
    request.output = output;
    if (!flags.mode.empty()) {
        constexpr volcast::scene::Mode modes[] = {volcast::scene::Mode::dvr, volcast::scene::Mode::mip,
                                                  volcast::scene::Mode::minip, volcast::scene::Mode::average,
                                                  volcast::scene::Mode::iso};
        bool known = false;
        for (const auto m : modes)
            if (flags.mode == volcast::scene::to_string(m)) request.mode = m, known = true;
        if (!known)
            throw volcast::InputError("--mode " + flags.mode + ": unknown mode (dvr, mip, minip, average, iso)");
    }
    if (!flags.preset.empty()) {
        if (!volcast::scene::preset_named(flags.preset))
            throw volcast::InputError("--preset " + flags.preset + ": unknown preset (" +
                                      volcast::scene::preset_names() + ")");
        if (request.mode != volcast::scene::Mode::dvr && request.mode != volcast::scene::Mode::iso)
            throw volcast::InputError(
                "--preset: applies to modes dvr and iso (mip, minip and average map values "
                "through a gray colormap over the value range)");
        request.preset = flags.preset;
    }
    if (!flags.view.empty()) {
        const auto view = volcast::scene::view_named(flags.view);
        if (!view)
            throw volcast::InputError("--view " + flags.view + ": unknown view (" + volcast::scene::kViewNames + ")");
        request.view = *view;
    }
    return request;
}

// The one-line render's scene for a volume file, and the volume, loaded once for both.
struct QuickScene {
    std::string text;
    volcast::volume::Volume volume;
};
QuickScene compose_quick_scene(const volcast::batch::QuickRequest& request) {
    if (request.volume_file.empty()) throw volcast::InputError("empty volume file name");
    const auto& format = volcast::volume::choose_format(request.volume_file, {});
    QuickScene out{{}, format.load(request.volume_file, {}, {})};
    out.volume.origin = request.volume_file.string();
    out.text = volcast::batch::compose_scene(request, out.volume);
    return out;
}

// Where a one-line scene is anchored: the current folder, so that -o and output.path are relative to it.
std::filesystem::path quick_origin(const std::filesystem::path& volume_file) {
    return std::filesystem::current_path() / ("(the one-line scene of " + volume_file.filename().string() + ")");
}

int run_render(const std::string& scene_file, const std::vector<volcast::scene::Override>& overrides,
               const volcast::batch::JobOptions& options, const QuickFlags& flags) {
    std::optional<volcast::batch::PreparedJob> prepared;
    if (names_scene(scene_file)) {
        if (flags.given)
            throw volcast::InputError(
                "--mode, --preset and --view apply to a volume file; for a scene use --set "
                "(e.g. --set render.mode=mip)");
        prepared = volcast::batch::prepare_job(load_scene_argument(scene_file, overrides), options);
    } else {
        // The one-line render: -o is the scene's output.path, relative to the current folder.
        const std::string output = options.output_override ? options.output_override->string() : std::string();
        auto quick = compose_quick_scene(quick_request(scene_file, flags, output));
        // -o stays the override too, so that it wins over --set output.path as it does for a scene file.
        prepared =
            volcast::batch::prepare_job(volcast::scene::parse_scene(quick.text, quick_origin(scene_file), overrides),
                                        options, std::move(quick.volume));
    }
    auto& job = *prepared;
    const auto& scene = job.scene;
    volcast::batch::stop_between_frames_on_signals();
    const auto result = volcast::batch::render_job(job, options);
    if (result.images.empty()) {
        // A shard with no frame, or a resumed sequence with nothing left: say so, not "rendered 0 ms".
        volcast::log::info(result.skipped ? "nothing to render: the " + std::to_string(result.skipped) +
                                                " selected frame(s) are done (--resume)"
                                          : std::string("nothing to render: the selection holds no frame"));
        return 0;
    }
    const std::size_t frames = result.images.size();
    const double msamples = double(result.samples) * 1e-6;
    char line[256];
    std::snprintf(line, sizeof line,
                  "%s%ux%u, dispatch %.1f ms, total %.1f ms, %.1f M samples taken (%.0f M samples/s)",
                  frames > 1 ? (std::to_string(frames) + " frames of ").c_str() : "", scene.render.width,
                  scene.render.height, result.timing.dispatch_ms, result.timing.total_ms, msamples,
                  result.timing.dispatch_ms > 0 ? msamples / (result.timing.dispatch_ms * 1e-3) : 0.0);
    volcast::log::info(std::string("rendered ") + line);
    const std::string of_which = frames > 1 ? " of the worst frame (" + std::to_string(result.worst_frame) + ")" : "";
    std::snprintf(line, sizeof line,
                  "estimated error%s against the exact integral: RMS %.2g, max %.2g (+ at most %.2g from early "
                  "termination)",
                  of_which.c_str(), result.error.rms, result.error.max, result.error.early_termination);
    volcast::log::info(line);
    for (const auto& image : result.images) std::printf("%s\n", image.string().c_str());  // for scripts
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"volcast: batch volume rendering through Vulkan compute"};
    app.set_version_flag("--version", std::string("volcast ") + VOLCAST_VERSION);
    app.require_subcommand(1);
    app.fallthrough();  // -v and -q work after the subcommand too: `volcast render -q scene.json`
    bool verbose = false, quiet = false;
    app.add_flag("-v,--verbose", verbose, "Say more: volume statistics, kernel variant");
    app.add_flag("-q,--quiet", quiet, "Only errors and warnings");

    std::string scene_file;
    volcast::batch::JobOptions options;
    std::string output_path;
    auto* render = app.add_subcommand("render", "Render a scene, or a volume file as it is, to EXR or PNG");
    render
        ->add_option("scene", scene_file,
                     "Scene file (JSON, - for standard input), or a volume file to render as it is")
        ->required();
    QuickFlags quick_flags;
    render->add_option("--mode", quick_flags.mode, "Volume file: dvr (default), mip, minip, average or iso");
    render->add_option("--preset", quick_flags.preset,
                       "Volume file: transfer-function preset (ct-bone, ct-soft-tissue, ct-lung, mr-default, mr-angio, "
                       "generic)");
    render->add_option("--view", quick_flags.view,
                       "Volume file: front, back, left, right, top, bottom or iso (default)");
    render->add_option("-o,--output", output_path, "Write here instead of the scene's output.path");
    render->add_option("--device", options.device_selector, "Device: index, name substring, cpu or gpu");
    std::string frames_text, shard_text;
    std::vector<std::string> set_texts;
    render->add_flag("--resume", options.resume, "Skip frames whose file exists from this same scene (by scene hash)");
    std::string stats_path;
    render->add_option("--stats", stats_path,
                       "Write one JSON line per frame: frame, file, dispatch_ms, total_ms, samples (taken), device, "
                       "error (the frame's estimate)");
    render->add_flag("--stats-append", options.stats_append, "Append to the --stats file instead of replacing it");
    render->add_option("--set", set_texts, "Override a scene value: PATH=VALUE, e.g. render.width=256")->take_all();
    std::vector<std::string> unset_texts;
    render->add_option("--unset", unset_texts, "Remove a scene key: PATH, e.g. render.light")->take_all();
    render->add_option("--frames", frames_text,
                       "Frames of the scene's animation: A, A-B (inclusive), A-B:STEP, or a list (0,5,10-20:2)");
    render->add_option("--shard", shard_text, "Render only frames f with f mod N == K (K/N)");
    render->add_flag("--vk-validation", options.validation,
                     "Run under the Khronos validation layer; any message fails the render");

    std::string scene_volume_file, scene_output;
    QuickFlags scene_flags;
    auto* scene_command =
        app.add_subcommand("scene", "Print the scene the one-line render (volcast render VOLUME) would use, to edit");
    scene_command->add_option("volume", scene_volume_file, "Volume file")->required();
    scene_command->add_option("-o,--output", scene_output, "The scene's output.path (default: the volume's name .png)");
    scene_command->add_option("--mode", scene_flags.mode, "dvr (default), mip, minip, average or iso");
    scene_command->add_option("--preset", scene_flags.preset, "Transfer-function preset (dvr, iso)");
    scene_command->add_option("--view", scene_flags.view, "front, back, left, right, top, bottom or iso (default)");

    auto* schema_command = app.add_subcommand(
        "schema", "Print the scene format as a JSON Schema, for editors (\"$schema\": \"scene.schema.json\")");

    auto* man_command = app.add_subcommand("man", "Print the man page (roff), generated from these options");
    std::string completion_shell;
    auto* completion_command = app.add_subcommand("completion", "Print a shell completion script: bash");
    completion_command->add_option("shell", completion_shell, "bash")->required();

    std::string validate_file;
    auto* validate = app.add_subcommand("validate", "Check a scene without rendering");
    validate->add_option("scene", validate_file, "Scene file (JSON, - for standard input)")->required();
    std::vector<std::string> validate_set_texts;
    validate->add_option("--set", validate_set_texts, "Override a scene value first, as render does: PATH=VALUE")
        ->take_all();
    std::vector<std::string> validate_unset_texts;
    validate->add_option("--unset", validate_unset_texts, "Remove a scene key first, as render does: PATH")->take_all();

    std::string device_selector;
    bool devices_json = false, validate_json = false;
    validate->add_flag("--json", validate_json, "One JSON object instead of text");
    std::string info_file;
    bool info_json = false;
    auto* info =
        app.add_subcommand("info", "Describe a volume file: format, grid, value range, percentiles, histogram");
    info->add_option("volume", info_file, "Volume file (NIfTI, or anything the loaders recognise)")->required();
    info->add_flag("--json", info_json, "One JSON object instead of text");
    std::string histogram_plot, histogram_tf;
    info->add_option("--histogram", histogram_plot, "Also draw the histogram (log counts) into this PNG");
    info->add_option("--tf", histogram_tf, "Draw this scene's transfer function over the --histogram plot");
    std::int64_t info_index = 0;
    info->add_option("--index", info_index, "Which volume of a 4-D file to describe (default 0)");

    volcast::cli::CompareRequest compare_request;
    std::string compare_channels;
    auto* compare = app.add_subcommand(
        "compare",
        "Compare two images, or two sequences frame by frame (folders, or frame patterns): exit 3 on failure");
    compare->add_option("a", compare_request.a, "First image, folder or frame pattern (e.g. ref/f_%04d.exr)")
        ->required();
    compare->add_option("b", compare_request.b, "Second image, folder or frame pattern")->required();
    compare->add_option("--fail", compare_request.thresholds.fail, "A pixel fails past this difference (default 1e-6)");
    compare->add_option("--failpercent", compare_request.thresholds.fail_percent,
                        "Fail when more than this % of pixels fail (default 0)");
    compare->add_option("--hardfail", compare_request.thresholds.hard_fail, "Fail if any pixel differs by more");
    compare->add_option("--warn", compare_request.thresholds.warn, "A pixel warns past this difference (default 1e-6)");
    compare->add_option("--warnpercent", compare_request.thresholds.warn_percent,
                        "Warn when more than this % of pixels warn (default 0)");
    compare->add_option("--channels", compare_channels, "Channels to compare, e.g. R,G,B,A,Z (default: all of A's)");
    std::string compare_diff;
    compare->add_option("--diff", compare_diff,
                        "Write a false-colour difference PNG (a folder of them for sequences), with a colour bar");
    compare->add_flag("--json", compare_request.json, "One JSON object instead of text");

    volcast::cli::TestRequest test_request;
    std::string test_junit;
    auto* test = app.add_subcommand("test",
                                    "Golden-image tests: render each case folder (scene.json, ref/, tolerance.json) "
                                    "and compare: exit 3 on failure");
    test->add_option("cases", test_request.paths, "Case folders, or folders of them")->required();
    test->add_flag("--update", test_request.update, "Bless what is rendered now as each case's ref/");
    test->add_option("--junit", test_junit, "Write a JUnit XML report here");
    test->add_option("-j,--jobs", test_request.jobs, "Cases rendered at once (default 1)");
    test->add_option("--device", test_request.device_selector, "Device: index, name substring, cpu or gpu");

    auto* devices = app.add_subcommand("devices", "List Vulkan devices and which one a render would use");
    devices->add_option("--device", device_selector, "Device selector to judge against");
    devices->add_flag("--json", devices_json, "One JSON object instead of text");

    // "volcast rendr x.json": name the unknown command instead of CLI11's "a subcommand is required".
    if (argc > 1 && argv[1][0] != '-') {
        const std::string command = argv[1];
        bool known = false;
        for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; }))
            known = known || sub->get_name() == command;
        if (!known) {
            std::fprintf(stderr,
                         "volcast: error: unknown command \"%s\" (commands: render, scene, validate, info, compare, "
                         "test, devices)\n",
                         command.c_str());
            return kExitInput;
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Every usage error reads like every other error: prefixed, then a pointer to --help.
        std::fprintf(stderr, "volcast: error: %s (see volcast --help)\n", e.what());
        return kExitInput;
    }
    volcast::log::set_level(quiet     ? volcast::log::Level::quiet
                            : verbose ? volcast::log::Level::verbose
                                      : volcast::log::Level::normal);

    auto run_command = [&]() -> int {
        if (*render) {
            // Empty values are mistakes, not requests for the default; check them before any work.
            if (render->count("--output")) {
                if (output_path.empty()) throw volcast::InputError("--output: empty path");
                options.output_override = output_path;  // its format is judged with the job (prepare_job)
            }
            if (render->count("--stats")) {
                if (stats_path.empty()) throw volcast::InputError("--stats: empty path");
                options.stats = stats_path;
            }
            if (options.stats_append && !options.stats)
                throw volcast::InputError("--stats-append: appends to --stats FILE; give both");
            if (render->count("--frames")) options.frames.ranges = volcast::parse_frame_list(frames_text);
            if (render->count("--shard")) options.frames.shard = volcast::parse_frame_shard(shard_text);
            if (render->count("--device") && options.device_selector.empty())
                throw volcast::InputError("--device: empty selector (use an index, a name substring, cpu or gpu)");
            quick_flags.given = render->count("--mode") + render->count("--preset") + render->count("--view") > 0;
            return run_render(scene_file, parse_overrides(set_texts, unset_texts), options, quick_flags);
        }
        if (*scene_command) {
            if (scene_command->count("--output") && scene_output.empty())
                throw volcast::InputError("--output: empty path");
            std::fputs(compose_quick_scene(quick_request(scene_volume_file, scene_flags, scene_output)).text.c_str(),
                       stdout);
            return 0;
        }
        if (*man_command) {
            std::fputs(volcast::cli::man_page(app, VOLCAST_VERSION).c_str(), stdout);
            return 0;
        }
        if (*completion_command) {
            if (completion_shell != "bash")
                throw volcast::InputError("completion " + completion_shell + ": bash is the shell known");
            std::fputs(volcast::cli::bash_completion(app).c_str(), stdout);
            return 0;
        }
        if (*schema_command) {
            std::fputs(std::string(volcast::scene::scene_schema()).c_str(), stdout);
            return 0;
        }
        if (*validate)
            return run_validate(validate_file, parse_overrides(validate_set_texts, validate_unset_texts),
                                validate_json);
        if (*info) {
            HistogramRequest histogram;
            if (info->count("--histogram")) {
                if (histogram_plot.empty()) throw volcast::InputError("--histogram: empty path");
                histogram.plot = histogram_plot;
            }
            if (info->count("--tf")) {
                if (histogram_tf.empty()) throw volcast::InputError("--tf: empty path");
                histogram.tf_scene = histogram_tf;
            }
            if (info_index < 0) throw volcast::InputError("--index: from 0");
            histogram.index = info_index;
            return run_info(info_file, info_json, histogram);
        }
        if (*test) {
            if (test->count("--junit")) {
                if (test_junit.empty()) throw volcast::InputError("--junit: empty path");
                test_request.junit = test_junit;
            }
            if (test_request.jobs < 1) throw volcast::InputError("--jobs: at least 1");
            return volcast::cli::run_test(test_request);
        }
        if (*compare) {
            for (const double t : {compare_request.thresholds.fail, compare_request.thresholds.fail_percent,
                                   compare_request.thresholds.hard_fail, compare_request.thresholds.warn,
                                   compare_request.thresholds.warn_percent})
                if (!(t >= 0)) throw volcast::InputError("compare: thresholds must be >= 0");
            std::string_view rest = compare_channels;
            while (!rest.empty()) {
                const std::size_t comma = std::min(rest.find(','), rest.size());
                if (comma == 0) throw volcast::InputError("--channels " + compare_channels + ": an empty channel name");
                compare_request.channels.emplace_back(rest.substr(0, comma));
                rest.remove_prefix(std::min(comma + 1, rest.size()));
            }
            if (compare->count("--diff")) {
                if (compare_diff.empty()) throw volcast::InputError("--diff: empty path");
                compare_request.diff = compare_diff;
            }
            return volcast::cli::run_compare(compare_request);
        }
        if (*devices) return run_devices(device_selector, devices_json);
        return 0;
    };
    try {
        const int code = run_command();
        // What scripts read comes through stdout (the image names, --json): a failed write of it, such
        // as a full disk, fails the command.
        if (std::fflush(stdout) != 0 || std::ferror(stdout))
            throw volcast::OutputError("standard output", std::string("cannot write: ") + std::strerror(errno));
        return code;
    } catch (const std::exception& e) {
        const auto verdict = volcast::cli::judge(e);
        const bool interrupted = dynamic_cast<const volcast::Interrupted*>(&e) != nullptr;
        std::fprintf(stderr, "volcast: %s%s\n", interrupted ? "" : "error: ", verdict.message.c_str());
        return verdict.exit_code;
    }
}
