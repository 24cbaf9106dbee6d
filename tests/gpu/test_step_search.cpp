// render.tolerance: the step search (render/step_search.h) held to the CPU reference, and its trial
// estimates to the frames they stand for.
#include <cstdio>

#include "gpu_test.h"
#include "reference.h"
#include "render/step_search.h"
#include "volume/volume.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

scene::RenderSettings with_tolerance(std::uint32_t width, std::uint32_t height, double rmse) {
    scene::RenderSettings s;
    s.width = width;
    s.height = height;
    s.background = {0.05, 0.05, 0.08, 1.0};
    s.tolerance = scene::Tolerance{scene::Tolerance::Measure::rmse, rmse};
    return s;
}

struct Case {
    const char* name;
    volume::Volume volume;
    scene::TransferFunction tf;
    scene::RenderSettings settings;
    scene::Camera camera;
};

// Renders `c` under its tolerance as the job does (choose the step, then the frame) and returns the
// frame's true RMSE against the reference, with what the search chose.
struct Outcome {
    render::StepChoice choice;
    volcast::testing::ImageError actual;
    render::ErrorEstimate frame_estimate;
};
Outcome render_to_tolerance(const Case& c, const reference::DvrLighting* lighting = nullptr) {
    render::Renderer renderer(GpuTest::context(), c.volume, c.tf, c.settings, c.camera.projection);
    Outcome out;
    out.choice = render::choose_step(renderer, c.volume, c.settings, c.camera, 0);
    const Frame frame = renderer.render(c.camera, nullptr, &out.frame_estimate);
    const Frame ref = lighting ? reference::render_dvr(c.camera, c.tf, c.settings, c.volume, {}, *lighting)
                               : reference::render_dvr(c.camera, c.tf, c.settings, c.volume);
    out.actual = volcast::testing::compare(frame, ref);
    std::printf(
        "[ figures ] %s, tolerance %.3g: step %.4g after %d trials, estimated %.3g, actual RMSE %.3g (max %.3g)\n",
        c.name, c.settings.tolerance->value, out.choice.step, out.choice.trials, out.choice.error.rms, out.actual.rmse,
        out.actual.max_abs);
    return out;
}

Case head_case(double rmse) {
    Case c{"Colin27 head 128x128",
           volcast::testing::colin27_head(),
           volcast::testing::colin27_tf(),
           with_tolerance(128, 128, rmse),
           {}};
    c.camera.eye = {160, 330, 110};
    c.camera.fov_y_degrees = 36;
    return c;
}

Case blobs_case(double rmse) {
    Case c{"blobs 64^3 96x96",
           volume::make_procedural(volume::ProceduralKind::blobs, {64, 64, 64}, {1, 1, 1}),
           volcast::testing::blobs_tf(),
           with_tolerance(96, 96, rmse),
           {}};
    c.camera.eye = {80, -95, 60};
    return c;
}

Case marschner_lobb_case(double rmse) {
    Case c{"Marschner-Lobb 41^3 96x96",
           volume::make_procedural(volume::ProceduralKind::marschner_lobb, {41, 41, 41}, {1, 1, 1}),
           {},
           with_tolerance(96, 96, rmse),
           {}};
    c.tf.points = {{0.0, {0.1, 0.2, 0.8}, 0.0}, {0.5, {0.9, 0.8, 0.2}, 0.3}, {1.0, {1, 0.3, 0.2}, 0.8}};
    c.tf.opacity_unit = 3.0;
    c.camera.eye = {50, -60, 40};
    c.camera.fov_y_degrees = 40;
    return c;
}

// Random voxels in a 7^3 box seen from close by along one axis: the steepest parts of the image (the box's
// edges, the jumps between neighbouring voxels' colours) fall between the probe's block centres.
Case random_faces_case(double max) {
    Case c{"random 7^3 along its faces 64x64",
           volcast::testing::random_uint8({7, 7, 7}, 3),
           {},
           with_tolerance(64, 64, max),
           {}};
    c.settings.tolerance->measure = scene::Tolerance::Measure::max;
    c.tf.points = {{0.0, {0.1, 0.2, 0.9}, 0.0}, {128.0, {0.9, 0.6, 0.2}, 0.5}, {255.0, {1, 1, 1}, 1.0}};
    c.tf.opacity_unit = 2.0;
    c.camera.eye = {0.8, 0.5, 9};
    c.camera.target = {0, 0, 0};
    c.camera.fov_y_degrees = 50;
    return c;
}

}  // namespace

TEST_F(GpuTest, TheTrialEstimateIsTheFramesOwnBitForBit) {
    Case c = head_case(2e-3);
    c.settings.tolerance.reset();
    c.settings.step = 0.7;
    render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
    const render::ErrorEstimate trial = renderer.estimate(c.camera);
    const render::ErrorEstimate whole = renderer.estimate(c.camera, 0, true);
    render::ErrorEstimate frame;
    (void)renderer.render(c.camera, nullptr, &frame);
    EXPECT_GT(trial.rms, 0.0);
    EXPECT_EQ(trial.rms, frame.rms);
    EXPECT_EQ(trial.pixels, frame.pixels);
    // The trial of the probe's pixels alone has no contrast probe: its max is over the block centres.
    EXPECT_EQ(trial.contrast_pixels, 0u);
    EXPECT_LE(trial.max, frame.max);
    // The whole-frame trial is the frame's estimate.
    EXPECT_EQ(whole.rms, frame.rms);
    EXPECT_EQ(whole.max, frame.max);
    EXPECT_EQ(whole.contrast_pixels, frame.contrast_pixels);
    EXPECT_EQ(frame.contrast_pixels, frame.pixels);  // the head fills the frame's footprint
}

// A trial marches the probe's pixels at its step and at half of it in one dispatch, each with its own
// table and occupancy grid: the frame's estimate all the same, in the variants whose tables depend on the
// step (uniform, adaptive, pre-integrated), with jitter (the lead step), a 2-D TF (its image read at the
// table's base) and in average mode.
TEST_F(GpuTest, TheTrialInOneDispatchIsTheFramesEstimateInEveryMarchingVariant) {
    struct Variant {
        const char* name;
        void (*apply)(Case&);
    };
    const Variant variants[] = {
        {"uniform", [](Case&) {}},
        {"adaptive", [](Case& c) { c.settings.adaptive_steps = true; }},
        {"pre-integrated", [](Case& c) { c.settings.classification = scene::Classification::preintegrated; }},
        {"jittered", [](Case& c) { c.settings.jitter = scene::Jitter{}; }},
        {"2-D TF image",
         [](Case& c) {
             // Alpha and colour rise with the value, fall with the gradient: 4x2 pixels over the head's range.
             scene::TransferImage image;
             image.value_range = {0.0, 255.0};
             image.gradient_range = {0.0, 60.0};
             image.width = 4;
             image.height = 2;
             image.pixels = {{0, 0, 0, 0}, {0.8, 0.5, 0.4, 0.3}, {0.9, 0.7, 0.6, 0.6}, {1, 1, 1, 0.9},
                             {0, 0, 0, 0}, {0.6, 0.4, 0.3, 0.1}, {0.7, 0.6, 0.5, 0.3}, {1, 1, 1, 0.5}};
             c.tf.points.clear();
             c.tf.image = image;
         }},
        {"average", [](Case& c) { c.settings.mode = scene::Mode::average; }},
    };
    for (const Variant& v : variants) {
        Case c = head_case(2e-3);
        c.settings.tolerance.reset();
        c.settings.step = 1.3;
        v.apply(c);
        render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
        const render::ErrorEstimate trial = renderer.estimate(c.camera);
        render::ErrorEstimate frame;
        (void)renderer.render(c.camera, nullptr, &frame);
        EXPECT_GT(trial.rms, 0.0) << v.name;
        EXPECT_EQ(trial.rms, frame.rms) << v.name;
        EXPECT_EQ(trial.pixels, frame.pixels) << v.name;
        // And at a second step, whose tables the trial's pass stages anew.
        c.settings.step = 0.6;
        renderer.update(c.settings);
        const render::ErrorEstimate finer = renderer.estimate(c.camera);
        (void)renderer.render(c.camera, nullptr, &frame);
        EXPECT_EQ(finer.rms, frame.rms) << v.name;
        EXPECT_LT(finer.rms, trial.rms) << v.name;
    }
}

// The contrast probe runs in the error probe's dispatch, after its rows: where the box fills part of the
// frame, its blocks outside the box's footprint are skipped, and the whole-frame trial still is the frame.
TEST_F(GpuTest, TheContrastProbeSkipsTheBlocksThatCannotSeeTheBox) {
    Case c = blobs_case(1e-3);
    c.settings.tolerance.reset();
    c.settings.step = 0.8;
    c.settings.width = c.settings.height = 256;  // 4x4 workgroups of blocks, the footprint's unit
    c.camera.eye *= 4.0;                         // the box in the middle of the frame
    render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
    const render::ErrorEstimate whole = renderer.estimate(c.camera, 0, true);
    render::ErrorEstimate frame;
    (void)renderer.render(c.camera, nullptr, &frame);
    EXPECT_GT(frame.contrast_pixels, 0u);
    EXPECT_LT(frame.contrast_pixels, frame.pixels / 2);
    EXPECT_GT(frame.max, 0.0);
    EXPECT_EQ(whole.rms, frame.rms);
    EXPECT_EQ(whole.max, frame.max);
    EXPECT_EQ(whole.contrast_pixels, frame.contrast_pixels);
}

TEST_F(GpuTest, TheFramesMaxIsFoundWhereItsContrastIs) {
    Case c = random_faces_case(1e-2);
    c.settings.tolerance.reset();
    // And orthographic rays along the box's faces.
    scene::Camera along;
    along.projection = scene::Projection::orthographic;
    along.eye = {0, 0, 20};
    along.target = {0, 0, 0};
    along.up = {0, 1, 0};
    along.ortho_height = 8;
    for (const scene::Camera& camera : {c.camera, along}) {
        c.camera = camera;
        const Frame ref = reference::render_dvr(c.camera, c.tf, c.settings, c.volume);
        for (const double step : {1.0, 0.5}) {
            c.settings.step = step;
            render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
            const render::ErrorEstimate centres = renderer.estimate(c.camera);
            render::ErrorEstimate estimate;
            const Frame frame = renderer.render(c.camera, nullptr, &estimate);
            const auto truth = volcast::testing::compare(frame, ref);
            std::printf(
                "[ figures ] step %.2f: max at the block centres %.3g, with the contrast probe %.3g; true max %.3g "
                "(RMS estimated %.3g, true %.3g)\n",
                step, centres.max, estimate.max, truth.max_abs, estimate.rms, truth.rmse);
            EXPECT_GT(estimate.contrast_pixels, 0u);
            EXPECT_GE(estimate.max, 0.5 * truth.max_abs) << "step " << step;
            EXPECT_LE(estimate.max, 2.0 * truth.max_abs) << "step " << step;
        }
    }
}

// The contrast probe reads its frame's pixels as texels where they fit the device's texel buffers and
// from the storage buffer past them: the same pixels chosen, the same estimate, bit for bit.
TEST_F(GpuTest, TheContrastProbeChoosesTheSamePixelsFromTexelsAndFromTheStorageBuffer) {
    Case c = random_faces_case(1e-2);
    c.settings.tolerance.reset();
    c.settings.step = 0.7;
    auto render_with = [&](bool frame_texels, render::ErrorEstimate& estimate, render::ErrorEstimate& centres) {
        render::RendererOptions options;
        options.frame_texels = frame_texels;
        render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection, options);
        EXPECT_EQ(renderer.frame_texels(), frame_texels);  // 64x64 fits every device's texel buffers
        centres = renderer.estimate(c.camera);
        return renderer.render(c.camera, nullptr, &estimate);
    };
    render::ErrorEstimate texels, buffer, centres, buffer_centres;
    const Frame a = render_with(true, texels, centres);
    const Frame b = render_with(false, buffer, buffer_centres);
    EXPECT_TRUE(volcast::testing::bit_equal(a, b));
    EXPECT_GT(texels.contrast_pixels, 0u);
    EXPECT_EQ(texels.contrast_pixels, buffer.contrast_pixels);
    EXPECT_EQ(texels.rms, buffer.rms);
    EXPECT_EQ(texels.max, buffer.max);
    // The pixels it chose are not the block centres: its max is above theirs on this case.
    EXPECT_GT(texels.max, 1.2 * centres.max);  // measured: 0.098 against 0.071
}

TEST_F(GpuTest, AMaxToleranceIsMetWhereTheFramesContrastIs) {
    for (const double max : {2e-2, 5e-3}) {
        const Case c = random_faces_case(max);
        const Outcome o = render_to_tolerance(c);
        std::printf("[ figures ] max tolerance %.3g: estimated max %.3g over %u + %u pixels, true max %.3g\n", max,
                    o.frame_estimate.max, o.frame_estimate.pixels, o.frame_estimate.contrast_pixels, o.actual.max_abs);
        EXPECT_TRUE(o.choice.met);
        EXPECT_LE(o.frame_estimate.max, max);
        EXPECT_EQ(o.frame_estimate.max, o.choice.error.max);  // the frame carries what the search accepted
        EXPECT_LE(o.actual.max_abs, max) << "step " << o.choice.step;
    }
}

TEST_F(GpuTest, ToleranceIsMetAgainstTheReferenceOnThreeScenes) {
    for (const double tolerance : {4e-3, 1e-3}) {
        for (const Case& c : {head_case(tolerance), blobs_case(tolerance), marschner_lobb_case(tolerance)}) {
            const Outcome o = render_to_tolerance(c);
            EXPECT_TRUE(o.choice.met) << c.name;
            EXPECT_LE(o.choice.error.rms, tolerance) << c.name;
            // The frame carries the estimate the search accepted.
            EXPECT_EQ(o.frame_estimate.rms, o.choice.error.rms) << c.name;
            EXPECT_LE(o.actual.rmse, tolerance) << c.name << ": step " << o.choice.step;
            EXPECT_EQ(o.actual.nonfinite, 0u) << c.name;
        }
    }
}

TEST_F(GpuTest, ToleranceOfLitDvrIsMetAgainstTheReference) {
    Case c = head_case(2e-3);
    c.settings.shading = scene::Shading::phong;
    const reference::DvrLighting lighting = reference::lighting_of(c.settings, c.tf, c.volume.spacing);
    const Outcome o = render_to_tolerance(c, &lighting);
    EXPECT_TRUE(o.choice.met);
    EXPECT_LE(o.actual.rmse, 2e-3) << "step " << o.choice.step;
}

TEST_F(GpuTest, ALooserToleranceTakesACoarserStepAndATighterOneAFinerStep) {
    double previous = 1e9;
    for (const double tolerance : {1e-2, 2e-3, 4e-4}) {
        const Case c = blobs_case(tolerance);
        render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
        const render::StepChoice choice = render::choose_step(renderer, c.volume, c.settings, c.camera, 0);
        EXPECT_LT(choice.step, previous) << "tolerance " << tolerance;
        // Not needlessly fine: the estimate lands within a factor 10 of what was allowed, or the step is
        // the coarsest the search takes.
        EXPECT_TRUE(choice.error.rms >= 0.1 * tolerance || choice.step == render::kCoarsestToleranceStep)
            << "tolerance " << tolerance << ": step " << choice.step << ", estimate " << choice.error.rms;
        previous = choice.step;
    }
}

TEST_F(GpuTest, AViewOfNothingTakesTheCoarsestStep) {
    Case c = blobs_case(1e-3);
    c.camera.target = c.camera.eye + c.camera.eye;  // looking away
    render::Renderer renderer(context(), c.volume, c.tf, c.settings, c.camera.projection);
    const render::StepChoice choice = render::choose_step(renderer, c.volume, c.settings, c.camera, 0);
    EXPECT_EQ(choice.step, render::kCoarsestToleranceStep);
    EXPECT_EQ(choice.error.rms, 0.0);
    EXPECT_LE(choice.trials, 2);
}
