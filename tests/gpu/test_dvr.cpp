// DVR on the GPU against closed forms and against the independent CPU reference (tests/reference).
#include <cstdio>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::blobs_tf;
using volcast::testing::GpuTest;

namespace {

scene::TransferFunction constant_tf(glm::dvec3 rgb, double alpha, double opacity_unit) {
    scene::TransferFunction tf;
    tf.points = {{0.0, rgb, alpha}, {2.0, rgb, alpha}};
    tf.opacity_unit = opacity_unit;
    return tf;
}

scene::RenderSettings settings(std::uint32_t w, std::uint32_t h, double step = 0.5) {
    scene::RenderSettings s;
    s.width = w;
    s.height = h;
    s.step = step;
    return s;
}

struct CameraCase {
    const char* name;
    scene::Camera camera;
};

std::vector<CameraCase> homogeneous_cameras() {
    std::vector<CameraCase> cases;
    scene::Camera persp;
    persp.eye = {30, -22, 14};
    persp.fov_y_degrees = 40;
    cases.push_back({"perspective", persp});
    scene::Camera ortho;
    ortho.projection = scene::Projection::orthographic;
    ortho.eye = {-20, -17, 9};
    ortho.target = {0, 0, 0};
    ortho.ortho_height = 30;
    cases.push_back({"orthographic", ortho});
    scene::Camera inside;
    inside.eye = {2, -3, 1};
    inside.target = {5, 4, -2};
    inside.fov_y_degrees = 90;
    cases.push_back({"inside", inside});
    // Axis-aligned orthographic rays; row 10 lies exactly in the face plane z = +8 (v' = 43/64 * 16 = 10.75).
    scene::Camera grazing;
    grazing.projection = scene::Projection::orthographic;
    grazing.eye = {-20, 0, 8 - 10.75};
    grazing.target = {0, 0, 8 - 10.75};
    grazing.up = {0, 0, 1};
    grazing.ortho_height = 32;
    cases.push_back({"grazing", grazing});
    return cases;
}

}  // namespace

// A step so thick that its transmittance is below float's range (here exp(-230)) is stored as -0.0, which
// compares equal to 0: read as "opacity 0" it emitted without absorbing (a white box summed to 43) and a
// black one was taken for air and skipped. Both must be opaque, with and without skipping.
TEST_F(GpuTest, AStepTooThickForFloatIsOpaque) {
    volume::Volume half = volcast::testing::constant_volume({16, 16, 32}, {1, 1, 1}, 1.0f);
    auto* voxels = reinterpret_cast<float*>(half.voxels.data());
    for (std::size_t i = 0; i < 16 * 16 * 16; ++i) voxels[i] = 0.0f;  // z < 16: air, behind
    half.min_value = 0.0f;
    scene::Camera camera;
    camera.eye = {0, 0, 60};  // looking down -z: the dense half is in front
    camera.up = {0, 1, 0};
    camera.fov_y_degrees = 10;
    auto s = settings(16, 16);
    s.background = {1.0, 1.0, 1.0, 1.0};
    for (const glm::dvec3 rgb : {glm::dvec3(0.9, 0.6, 0.3), glm::dvec3(0.0)}) {
        scene::TransferFunction tf;
        tf.points = {{0.0, rgb, 0.0}, {0.5, rgb, 0.0}, {0.5, rgb, 0.99}, {1.0, rgb, 0.99}};
        tf.opacity_unit = 0.01;  // 4.6 / 0.01 * 0.5 = an optical depth of 230 per step
        for (const bool skipping : {true, false}) {
            render::RendererOptions options;
            options.empty_space_skipping = skipping;
            render::Renderer r(context(), half, tf, s, camera.projection, options);
            EXPECT_EQ(r.variant().skip_empty, skipping);
            const Frame f = r.render(camera);
            const glm::vec4 centre = f.at(8, 8);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(centre[c], rgb[c], 1e-5) << "channel " << c << " skipping " << skipping;
            EXPECT_NEAR(centre.a, 1.0, 1e-6) << "skipping " << skipping;
        }
    }
}

TEST_F(GpuTest, HomogeneousBoxMatchesClosedForm) {
    const auto volume = volcast::testing::constant_volume({16, 16, 16}, {1, 1, 1}, 1.0f);
    const glm::dvec3 rgb(0.9, 0.6, 0.3);
    const glm::dvec4 bg(0.1, 0.2, 0.05, 0.5);
    auto s = settings(64, 48);
    s.background = bg;
    for (double kappa : {1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0}) {
        // a = 1/2 everywhere, so kappa = ln 2 / opacity_unit.
        const auto tf = constant_tf(rgb, 0.5, std::log(2.0) / kappa);
        // One renderer per projection: building one is most of a frame's time here.
        render::Renderer perspective(context(), volume, tf, s, scene::Projection::perspective);
        render::Renderer orthographic(context(), volume, tf, s, scene::Projection::orthographic);
        for (const auto& [name, camera] : homogeneous_cameras()) {
            const Frame frame =
                (camera.projection == scene::Projection::orthographic ? orthographic : perspective).render(camera);
            double max_err = 0.0;
            int grazing_rays = 0;
            for (std::uint32_t py = 0; py < s.height; ++py)
                for (std::uint32_t px = 0; px < s.width; ++px) {
                    const auto ray = reference::pixel_ray(camera, s.width, s.height, px, py);
                    const double len = reference::box_chord(ray, volume.extent()).length();
                    const double T = std::exp(-kappa * len);
                    const glm::dvec4 expected(rgb * (1.0 - T) + T * glm::dvec3(bg), 1.0 - T + T * bg.a);
                    for (int c = 0; c < 4; ++c)
                        max_err = std::max(max_err, std::abs(double(frame.at(px, py)[c]) - expected[c]));
                    if (std::string(name) == "grazing" && py == 10 && len > 15.9) ++grazing_rays;
                }
            EXPECT_LE(max_err, 2e-3) << name << " kappa " << kappa;
            if (std::string(name) == "grazing") {
                EXPECT_GT(grazing_rays, 0) << "row 10 should lie in the face";
            }
        }
    }
}

namespace {

struct ReferenceCase {
    const char* name;
    std::array<std::int64_t, 3> dims;
    glm::dvec3 spacing;
    glm::dvec3 eye;
    std::uint32_t width, height;
    double max_rmse, max_abs;  // about 5x what lavapipe measures (in the figures line), room for GPUs'
                               // 8-bit filter weights, far below what a misplaced voxel or ray causes
};

// The blobs volume rendered by the GPU and by the CPU reference; reports and bounds RMSE and max error.
void expect_blobs_match_reference(const ReferenceCase& c) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, c.dims, c.spacing);
    scene::Camera camera;
    camera.eye = c.eye;
    camera.fov_y_degrees = 38;
    const auto s = settings(c.width, c.height);
    const auto tf = blobs_tf();
    const Frame gpu = GpuTest::render(volume, tf, s, camera);
    const auto e = volcast::testing::compare(gpu, reference::render_dvr(camera, tf, s, volume));
    std::printf("[ figures ] %s: RMSE %.3g, max abs error %.3g\n", c.name, e.rmse, e.max_abs);
    EXPECT_EQ(e.nonfinite, 0u) << c.name;
    EXPECT_LE(e.rmse, c.max_rmse) << c.name;
    EXPECT_LE(e.max_abs, c.max_abs) << c.name;
}

// Marschner-Lobb: smooth but full of high frequencies, the classic test of reconstruction and steps.
struct MarschnerLobbCase {
    volume::Volume volume = volume::make_procedural(volume::ProceduralKind::marschner_lobb, {41, 41, 41}, {1, 1, 1});
    scene::TransferFunction tf;
    scene::Camera camera;
    scene::RenderSettings settings = ::settings(64, 64);
    MarschnerLobbCase() {
        tf.points = {{0.0, {0.1, 0.2, 0.8}, 0.0}, {0.5, {0.9, 0.8, 0.2}, 0.3}, {1.0, {1, 0.3, 0.2}, 0.8}};
        tf.opacity_unit = 3.0;
        camera.eye = {50, -60, 40};
        camera.fov_y_degrees = 40;
        settings.early_termination = 0.0;  // measure the quadrature alone
    }
};

}  // namespace

TEST_F(GpuTest, BlobsMatchReference) {
    expect_blobs_match_reference(
        {"blobs 64^3 96x96 step 0.5", {64, 64, 64}, {1, 1, 1}, {80, -95, 60}, 96, 96, 3e-4, 5e-3});
}

TEST_F(GpuTest, AnisotropicNonCubicVolumeMatchesReference) {
    expect_blobs_match_reference(
        {"blobs 300x20x7 spacing 1,1,3 128x64", {300, 20, 7}, {1, 1, 3}, {120, -260, 150}, 128, 64, 3e-4, 8e-3});
}

TEST_F(GpuTest, ErrorFallsAsStepShrinks) {
    MarschnerLobbCase ml;
    auto& s = ml.settings;
    const Frame ref = reference::render_dvr(ml.camera, ml.tf, s, ml.volume);
    double previous = 1e9;
    std::vector<double> errors;
    for (double step : {0.5, 0.25, 0.125}) {
        s.step = step;
        const auto e = volcast::testing::compare(render(ml.volume, ml.tf, s, ml.camera), ref);
        std::printf("[ figures ] marschner_lobb step %.3f: RMSE %.3g, max %.3g\n", step, e.rmse, e.max_abs);
        EXPECT_LT(e.rmse, previous) << "step " << step;
        previous = e.rmse;
        errors.push_back(e.rmse);
    }
    // Second-order quadrature (measured: 4x per halving): each halving must at least halve the error.
    EXPECT_LT(errors[1], 0.5 * errors[0]);
    EXPECT_LT(errors[2], 0.5 * errors[1]);
}

TEST_F(GpuTest, DefaultEarlyTerminationCostsLessThan1e3) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {64, 64, 64}, {1, 1, 1});
    auto tf = blobs_tf();
    tf.opacity_unit = 0.5;  // dense, so rays do terminate early
    scene::Camera camera;
    camera.eye = {80, -95, 60};
    auto s = settings(64, 64);
    s.background = {0.2, 0.3, 0.4, 1.0};
    const Frame with = render(volume, tf, s, camera);
    s.early_termination = 0.0;
    const Frame without = render(volume, tf, s, camera);
    const auto e = volcast::testing::compare(with, without);
    EXPECT_LT(e.max_abs, 1e-3);
}

TEST_F(GpuTest, ErrorEstimateTracksTheTrueError) {
    // The frame's own estimate (step halving on a probe, Richardson) against the error the CPU
    // reference measures, at three steps: it must follow the true error within a factor of 2.
    MarschnerLobbCase ml;
    auto& s = ml.settings;
    const Frame ref = reference::render_dvr(ml.camera, ml.tf, s, ml.volume);
    for (double step : {1.0, 0.5, 0.25}) {
        s.step = step;
        render::Renderer renderer(context(), ml.volume, ml.tf, s, ml.camera.projection);
        render::ErrorEstimate estimate;
        const Frame frame = renderer.render(ml.camera, nullptr, &estimate);
        const auto truth = volcast::testing::compare(frame, ref);
        std::printf("[ figures ] step %.2f: estimated RMS %.3g max %.3g, true RMS %.3g max %.3g\n", step, estimate.rms,
                    estimate.max, truth.rmse, truth.max_abs);
        EXPECT_EQ(estimate.pixels, 64u);
        EXPECT_GT(estimate.rms, 0.5 * truth.rmse) << "step " << step;
        EXPECT_LT(estimate.rms, 2.0 * truth.rmse) << "step " << step;
        EXPECT_EQ(estimate.early_termination, 0.0);
    }
}

TEST_F(GpuTest, DepthAndTransmittanceAovsMatchClosedForm) {
    // Orthographic rays along +x through a homogeneous 16^3 box entered at x = -8: the accumulated
    // opacity reaches d at t_enter + ln(1 / (1 - d)) / kappa; T_end = exp(-kappa * 16).
    const auto volume = volcast::testing::constant_volume({16, 16, 16}, {1, 1, 1}, 1.0f);
    const double kappa = 0.2;
    const auto tf = constant_tf({1, 1, 1}, 0.5, std::log(2.0) / kappa);
    scene::Camera camera;
    camera.projection = scene::Projection::orthographic;
    camera.eye = {-20, 0, 0};
    camera.target = {0, 0, 0};
    camera.ortho_height = 32;  // half the frame misses the box
    auto s = settings(32, 32);
    s.early_termination = 0.0;
    s.aovs.depth = s.aovs.transmittance = true;
    for (double opacity : {0.5, 0.9}) {
        s.depth_opacity = opacity;
        const Frame f = render(volume, tf, s, camera);
        ASSERT_EQ(f.aovs.count("Z"), 1u);
        ASSERT_EQ(f.aovs.count("T"), 1u);
        const double z = 12.0 + std::log(1.0 / (1.0 - opacity)) / kappa;
        const double t_end = std::exp(-kappa * 16.0);
        for (std::uint32_t py = 0; py < 32; ++py)
            for (std::uint32_t px = 0; px < 32; ++px) {
                const std::size_t i = std::size_t(py) * 32 + px;
                const bool inside = px >= 8 && px < 24 && py >= 8 && py < 24;
                if (inside) {
                    EXPECT_NEAR(f.aovs.at("Z")[i], z, 1e-3) << px << "," << py;
                    EXPECT_NEAR(f.aovs.at("T")[i], t_end, 1e-5);
                } else {
                    EXPECT_TRUE(std::isinf(f.aovs.at("Z")[i]) && f.aovs.at("Z")[i] > 0) << "miss: +inf";
                    EXPECT_EQ(f.aovs.at("T")[i], 1.0f);
                }
            }
    }
}

TEST_F(GpuTest, ExactReconstructionMatchesReferenceInDvrAndAverage) {
    // "exact" blends the 8 texels with float weights itself; lavapipe's filter blends in float too, so
    // here the two agree closely (a GPU with 8-bit sub-texel weights differs by up to ~1e-3).
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {40, 40, 40}, {1, 1, 1.5});
    scene::Camera camera;
    camera.eye = {60, -70, 45};
    camera.fov_y_degrees = 38;
    auto s = settings(48, 48, 0.25);
    s.early_termination = 0.0;
    const auto tf = blobs_tf();
    const Frame ref = reference::render_dvr(camera, tf, s, volume);
    s.reconstruction = scene::Reconstruction::exact;
    const Frame exact = render(volume, tf, s, camera);
    s.reconstruction = scene::Reconstruction::fast;
    const Frame fast = render(volume, tf, s, camera);
    const auto e = volcast::testing::compare(exact, ref);
    const auto between = volcast::testing::compare(exact, fast);
    std::printf("[ figures ] dvr exact reconstruction: RMSE %.3g, max %.3g; against fast: max %.3g\n", e.rmse,
                e.max_abs, between.max_abs);
    EXPECT_LE(e.rmse, 1e-4);
    EXPECT_LE(between.max_abs, 1e-3);

    scene::TransferFunction gray;
    gray.points = {{0.0, {0, 0, 0}, 0.0}, {1.0, {1, 1, 1}, 1.0}};
    s.mode = scene::Mode::average;
    s.early_termination.reset();
    s.reconstruction = scene::Reconstruction::exact;
    const auto average = volcast::testing::compare(
        render(volume, gray, s, camera),
        reference::render_projection(camera, gray, s, reference::Field(volume), reference::ProjectionMode::average));
    std::printf("[ figures ] average exact reconstruction: RMSE %.3g, max %.3g\n", average.rmse, average.max_abs);
    EXPECT_LE(average.max_abs, 2e-3);
}
