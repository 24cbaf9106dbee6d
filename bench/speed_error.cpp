// Speed against error for DVR's ways of marching: steps x post / pre-integrated classification x fast /
// exact reconstruction, on the Colin27 head (unlit, and lit and cut as the demo) and on blobs with a
// narrow TF spike. Each configuration's frame time (the median dispatch of --frames frames) and its RGBA
// RMSE and max error against the CPU reference's exact integral of the same scene. Writes one CSV row per
// configuration to stdout (bench/speed-error.sh turns it into a Markdown table and a log-log plot).
//   volcast_speed_error [--quick] [--size N] [--frames N] [--resolution N] [--scene PREFIX]
// --quick: one tiny scene and two steps, so CI runs it and it cannot rot.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "gpu/context.h"
#include "reference.h"
#include "render/renderer.h"
#include "volume/volume.h"

using namespace volcast;

namespace {

struct Scene {
    std::string name;
    volume::Volume volume;
    scene::TransferFunction tf;
    scene::Camera camera;
    scene::RenderSettings settings;  // step and classification set per configuration
};

struct Error {
    double rmse = 0, max = 0;
};

Error compare(const Frame& a, const Frame& b) {
    double sum = 0, max = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        for (int c = 0; c < 4; ++c) {
            const double d = double(a.rgba[i][c]) - double(b.rgba[i][c]);
            sum += d * d;
            max = std::max(max, std::abs(d));
        }
    return {std::sqrt(sum / double(4 * a.rgba.size())), max};
}

scene::TransferFunction head_tf() {  // the first demo's: skin and tissue, smooth
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0},
                 {30, {0, 0, 0}, 0},
                 {50, {0.9, 0.6, 0.5}, 0.1},
                 {85, {0.9, 0.75, 0.65}, 0.15},
                 {110, {1.0, 0.95, 0.9}, 0.6},
                 {255, {1, 1, 1}, 0.95}};
    tf.opacity_unit = 3.0;
    return tf;
}

scene::TransferFunction demo_tf() {  // scenes/head.json
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0},
                 {28, {0, 0, 0}, 0},
                 {45, {0.75, 0.45, 0.4}, 0.06},
                 {75, {0.85, 0.5, 0.45}, 0.2},
                 {95, {0.9, 0.62, 0.55}, 0.35},
                 {112, {0.98, 0.93, 0.85}, 0.6},
                 {150, {1.0, 0.85, 0.7}, 0.7},
                 {255, {1, 0.95, 0.9}, 0.9}};
    tf.opacity_unit = 2.0;
    return tf;
}

scene::TransferFunction spike_tf() {  // a shell 1/200 of the data's range wide
    scene::TransferFunction tf;
    tf.points = {{0.0, {0, 0, 0}, 0},
                 {0.495, {0, 0, 0}, 0},
                 {0.5, {1.0, 0.8, 0.3}, 0.9},
                 {0.505, {0, 0, 0}, 0},
                 {2.0, {0, 0, 0}, 0}};
    tf.opacity_unit = 0.5;
    return tf;
}

std::vector<Scene> suite(bool quick, std::uint32_t size) {
    std::vector<Scene> scenes;
    auto base = [&](std::uint32_t n) {
        scene::RenderSettings s;
        s.width = s.height = n;
        s.background = {0.02, 0.02, 0.03, 1.0};
        return s;
    };
    if (quick) {
        Scene spike{"spike (blobs 32^3)",
                    volume::make_procedural(volume::ProceduralKind::blobs, {32, 32, 32}, {1, 1, 1}),
                    spike_tf(),
                    {},
                    base(32)};
        spike.camera.eye = {50, -60, 35};
        scenes.push_back(std::move(spike));
        return scenes;
    }
    const char* path = "/usr/share/mricron/templates/ch2.nii.gz";
    if (std::filesystem::exists(path)) {
        Scene head{"head", volume::load_nifti(path), head_tf(), {}, base(size)};
        head.camera.eye = {230, 470, 150};
        head.camera.fov_y_degrees = 36;
        scenes.push_back(head);
        Scene lit{"head lit and cut (the demo)", std::move(head.volume), demo_tf(), {}, base(size)};
        lit.camera.eye = {400, 340, 120};
        lit.camera.target = {0, 0, -8};
        lit.camera.fov_y_degrees = 32;
        lit.settings.shading = scene::Shading::phong;
        lit.settings.phong = {0.3, 0.75, 0.25, 24, std::nullopt};
        lit.settings.light = scene::Light{glm::normalize(glm::dvec3(-0.4, 0.5, 1)), scene::LightSpace::camera};
        lit.settings.clip_planes = {{{8, 0, 0}, {-1, 0, 0}}};
        scenes.push_back(std::move(lit));
    } else {
        std::fprintf(stderr, "volcast_speed_error: %s is missing (Debian package mricron-data): no head scenes\n",
                     path);
    }
    Scene spike{"spike (blobs 128^3)",
                volume::make_procedural(volume::ProceduralKind::blobs, {128, 128, 128}, {1, 1, 1}),
                spike_tf(),
                {},
                base(size)};
    spike.camera.eye = {190, -220, 140};
    scenes.push_back(std::move(spike));
    return scenes;
}

}  // namespace

int main(int argc, char** argv) {
    bool quick = false;
    std::uint32_t size = 256;
    int frames = 5;
    std::uint32_t resolution = 0;  // pre-integration table; 0: the renderer's default
    std::string only;              // scenes whose name starts with this
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quick")) {
            quick = true;
        } else if (!std::strcmp(argv[i], "--size") && i + 1 < argc) {
            size = std::uint32_t(std::stoul(argv[++i]));
        } else if (!std::strcmp(argv[i], "--resolution") && i + 1 < argc) {
            resolution = std::uint32_t(std::stoul(argv[++i]));
        } else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) {
            only = argv[++i];
        } else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) {
            frames = std::max(1, std::stoi(argv[++i]));
        } else {
            std::fprintf(
                stderr,
                "usage: volcast_speed_error [--quick] [--size N] [--frames N] [--resolution N] [--scene PREFIX]\n");
            return 2;
        }
    }
    gpu::Context context(gpu::ContextOptions{});
    std::printf("scene,classification,reconstruction,step,ms,rmse,max\n");
    // --quick also checks what the suite exists to show, so a broken build of it fails: pre-integration
    // beats post-classification on the spike at the same step, and every error is finite.
    bool sane = true;
    double post_error = -1;
    const std::vector<double> steps = quick ? std::vector<double>{2.0, 0.5} : std::vector<double>{4, 2, 1, 0.5, 0.25};
    for (Scene& scene : suite(quick, size)) {
        if (scene.name.rfind(only, 0) != 0) continue;
        if (resolution) scene.settings.preintegration_resolution = resolution;
        reference::Field field(scene.volume);
        field.set_clipping(reference::clipping_of(scene.settings));
        const bool lit = scene.settings.shading == scene::Shading::phong;
        const auto t0 = std::chrono::steady_clock::now();
        const Frame ref = reference::render_dvr(
            scene.camera, scene.tf, scene.settings, field, {},
            lit ? std::optional(reference::lighting_of(scene.settings, scene.tf, scene.volume.spacing)) : std::nullopt);
        std::fprintf(stderr, "%s: reference %.1f s\n", scene.name.c_str(),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        for (const auto classification : {scene::Classification::post, scene::Classification::preintegrated})
            for (const auto reconstruction : {scene::Reconstruction::fast, scene::Reconstruction::exact})
                for (const double step : steps) {
                    scene::RenderSettings s = scene.settings;
                    s.step = step;
                    s.classification = classification;
                    s.reconstruction = reconstruction;
                    render::Renderer renderer(context, scene.volume, scene.tf, s, scene.camera.projection);
                    std::vector<double> ms;
                    Frame frame;
                    for (int f = 0; f < frames; ++f) {
                        render::FrameTiming timing;
                        frame = renderer.render(scene.camera, &timing);
                        ms.push_back(timing.dispatch_ms);
                    }
                    std::sort(ms.begin(), ms.end());
                    const Error e = compare(frame, ref);
                    sane = sane && std::isfinite(e.rmse) && std::isfinite(e.max);
                    if (quick && step == 0.5 && reconstruction == scene::Reconstruction::fast) {
                        if (classification == scene::Classification::post)
                            post_error = e.rmse;
                        else
                            sane = sane && e.rmse < post_error;
                    }
                    std::printf("%s,%s,%s,%g,%.2f,%.3g,%.3g\n", scene.name.c_str(),
                                classification == scene::Classification::post ? "post" : "preintegrated",
                                reconstruction == scene::Reconstruction::fast ? "fast" : "exact", step,
                                ms[ms.size() / 2], e.rmse, e.max);
                    std::fflush(stdout);
                }
    }
    if (!sane) std::fprintf(stderr, "volcast_speed_error: a non-finite error, or pre-integration lost to post\n");
    return sane ? 0 : 1;
}
