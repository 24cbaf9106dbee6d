// Cropping and clip planes (render.crop, render.clip_planes) in every mode, against the CPU reference's
// analytically cut chords.
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::blobs_tf;
using volcast::testing::GpuTest;

namespace {

struct Cut {
    const char* name;
    std::optional<scene::Crop> crop;
    std::vector<scene::ClipPlane> planes;
};

// The camera the cuts are seen from, and a plane through its eye (rays on both sides of it).
const glm::dvec3 kEye(60, -70, 35);

std::vector<Cut> cuts() {
    return {
        {"crop to an octant and more", scene::Crop{{-24, -24, -24}, {6, 10, 24}}, {}},
        {"two oblique planes",
         std::nullopt,
         {{{0, 0, 4}, glm::normalize(glm::dvec3(0.3, 0.2, -1))}, {{-5, 0, 0}, glm::normalize(glm::dvec3(1, 1, 0))}}},
        {"a plane through the eye, and a crop",
         scene::Crop{{-20, -24, -15}, {24, 24, 24}},
         {{kEye, glm::normalize(glm::cross(glm::dvec3(-kEye), glm::dvec3(0, 0, 1)))}}},
    };
}

}  // namespace

TEST_F(GpuTest, ClippedDvrMatchesReference) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {48, 48, 48}, {1, 1, 1});
    const auto tf = blobs_tf();
    scene::Camera camera;
    camera.eye = kEye;
    for (const Cut& cut : cuts()) {
        scene::RenderSettings s;
        s.width = s.height = 64;
        s.step = 0.25;
        s.early_termination = 0.0;
        s.crop = cut.crop;
        s.clip_planes = cut.planes;
        const Frame gpu = render(volume, tf, s, camera);
        reference::Field field(volume);
        field.set_clipping(reference::clipping_of(s));
        const Frame ref = reference::render_dvr(camera, tf, s, field);
        // Without the cut the picture differs: the test can see a cut that does nothing.
        s.crop.reset();
        s.clip_planes.clear();
        const auto uncut = volcast::testing::compare(render(volume, tf, s, camera), ref);
        const auto e = volcast::testing::compare(gpu, ref);
        std::printf("[ figures ] dvr, %s: RMSE %.3g, max %.3g (uncut: RMSE %.3g)\n", cut.name, e.rmse, e.max_abs,
                    uncut.rmse);
        EXPECT_LE(e.rmse, 2e-4) << cut.name;
        EXPECT_LE(e.max_abs, 1e-2) << cut.name;
        EXPECT_GT(uncut.rmse, 20 * e.rmse) << cut.name;
    }
}

TEST_F(GpuTest, ClippedProjectionsAndIsoMatchReference) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {40, 40, 40}, {1, 1, 1});
    scene::TransferFunction gray;
    gray.points = {{0.0, {0, 0, 0}, 0.0}, {1.0, {1, 1, 1}, 1.0}};
    scene::Camera camera;
    camera.eye = kEye;
    for (const Cut& cut : cuts()) {
        scene::RenderSettings cut_settings;
        cut_settings.crop = cut.crop;
        cut_settings.clip_planes = cut.planes;
        reference::Field field(volume);
        field.set_clipping(reference::clipping_of(cut_settings));
        for (const auto& [mode, ref_mode] : {std::pair{scene::Mode::mip, reference::ProjectionMode::maximum},
                                             std::pair{scene::Mode::minip, reference::ProjectionMode::minimum},
                                             std::pair{scene::Mode::average, reference::ProjectionMode::average}}) {
            scene::RenderSettings s;
            s.mode = mode;
            s.width = s.height = 48;
            s.step = 0.25;
            s.crop = cut.crop;
            s.clip_planes = cut.planes;
            const Frame gpu = render(volume, gray, s, camera);
            const Frame ref = reference::render_projection(camera, gray, s, field, ref_mode);
            const auto e = volcast::testing::compare(gpu, ref);
            std::printf("[ figures ] %s, %s: RMSE %.3g, max %.3g\n", scene::to_string(mode), cut.name, e.rmse,
                        e.max_abs);
            // Exact extrema (mip, minip); a second-order mean (average).
            EXPECT_LE(e.max_abs, mode == scene::Mode::average ? 2e-3 : 1e-4)
                << scene::to_string(mode) << ", " << cut.name;
        }
        scene::RenderSettings s;
        s.mode = scene::Mode::iso;
        s.width = s.height = 48;
        s.isosurfaces = {{0.5, glm::dvec3(0.9, 0.7, 0.5), 1.0}};
        s.shading = scene::Shading::phong;
        s.crop = cut.crop;
        s.clip_planes = cut.planes;
        const Frame gpu = render(volume, gray, s, camera);
        reference::Shading shading;
        const auto ref = reference::render_iso(
            camera, s, field, std::vector<reference::IsoSurface>{{0.5, {0.9, 0.7, 0.5}, 1.0}}, shading);
        const auto e = volcast::testing::compare(gpu, ref.frame);
        std::printf("[ figures ] iso, %s: RMSE %.3g, max %.3g\n", cut.name, e.rmse, e.max_abs);
        EXPECT_LE(e.rmse, 1e-3) << "iso, " << cut.name;
    }
}

TEST_F(GpuTest, ACropShowsTheInsideOfTheHeadInMinip) {
    // Without a crop, air is the minimum on every ray through the head's box: a blank picture.
    const auto head = volcast::testing::colin27_head();
    scene::TransferFunction gray;
    gray.points = {{0.0, {0, 0, 0}, 0.0}, {255.0, {1, 1, 1}, 1.0}};
    scene::Camera camera;
    camera.eye = {0, 470, 0};
    camera.fov_y_degrees = 8;  // the middle of the head, where the crop below lies
    scene::RenderSettings s;
    s.mode = scene::Mode::minip;
    s.width = s.height = 48;
    // The share of pixels that show tissue (alpha above that of the darkest tenth of the data range).
    auto tissue = [](const Frame& f) {
        std::size_t n = 0;
        for (const auto& px : f.rgba) n += px.a > 0.1f;
        return double(n) / double(f.rgba.size());
    };
    const double blank = tissue(render(head, gray, s, camera));
    s.crop = scene::Crop{{-40, -40, -20}, {40, 40, 40}};  // inside the skull
    const Frame inside = render(head, gray, s, camera);
    reference::Field field(head);
    field.set_clipping(reference::clipping_of(s));
    const Frame ref = reference::render_projection(camera, gray, s, field, reference::ProjectionMode::minimum);
    std::printf("[ figures ] head minip: %.1f%% of pixels show tissue, %.1f%% with the crop\n", 100 * blank,
                100 * tissue(inside));
    EXPECT_LT(blank, 0.05);
    EXPECT_GT(tissue(inside), 0.8);
    EXPECT_LE(volcast::testing::compare(inside, ref).max_abs, 1e-4);
}
