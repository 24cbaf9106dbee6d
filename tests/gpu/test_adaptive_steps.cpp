// Adaptive steps (render.adaptive_steps; glsl/kernels/dvr.comp, step_multiple): where the transmittance
// has fallen below 1/8, 1/64, 1/512 the march takes 2, 4, 8 base steps at once. What it promises: the
// steps before the first coarse one are the uniform march's, bit for bit (so a medium that never dims a
// ray that far renders the same image); a homogeneous medium stays exact; skipping still changes nothing;
// and on real data it takes markedly fewer steps for an error close to the uniform march's.
#include <cstring>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::bit_equal;
using volcast::testing::GpuTest;

namespace {

class AdaptiveSteps : public GpuTest {};

scene::RenderSettings settings(std::uint32_t size, double step, bool adaptive) {
    scene::RenderSettings s;
    s.width = s.height = size;
    s.step = step;
    s.adaptive_steps = adaptive;
    return s;
}

struct Rendered {
    Frame frame;
    std::uint64_t samples = 0;
    bool adaptive = false;
};

Rendered march(const volume::Volume& v, const scene::TransferFunction& tf, const scene::RenderSettings& s,
               const scene::Camera& camera, bool skipping = true) {
    render::RendererOptions options;
    options.empty_space_skipping = skipping;
    render::Renderer r(GpuTest::context(), v, tf, s, camera.projection, options);
    r.submit(render::FrameRequest{0, camera, false});
    render::RenderedFrame out = r.collect();
    return {std::move(out.frame), out.samples_taken, r.variant().adaptive_steps};
}

scene::Camera head_camera() {
    scene::Camera camera;
    camera.eye = {230, 470, 150};
    camera.up = {0, 0, 1};
    camera.fov_y_degrees = 36;
    return camera;
}

TEST_F(AdaptiveSteps, OnlyWhenAskedOrWithATolerance) {
    scene::RenderSettings s = settings(8, 0.5, false);
    s.adaptive_steps.reset();
    EXPECT_FALSE(render::adaptive_steps(s)) << "a scene's step means that step";
    s.tolerance = scene::Tolerance{scene::Tolerance::Measure::rmse, 0.01};
    EXPECT_TRUE(render::adaptive_steps(s)) << "with a tolerance the step is volcast's to choose";
    s.adaptive_steps = false;
    EXPECT_FALSE(render::adaptive_steps(s));
    s.adaptive_steps = true;
    s.classification = scene::Classification::preintegrated;
    EXPECT_FALSE(render::adaptive_steps(s)) << "a pre-integrated table holds one step length";
    s.classification = scene::Classification::post;
    s.mode = scene::Mode::mip;
    EXPECT_FALSE(render::adaptive_steps(s));
}

// A faint medium never dims a ray below 1/8: every step is a base step, and the image is the uniform
// march's bit for bit.
TEST_F(AdaptiveSteps, AFaintMediumKeepsTheUniformMarchBitForBit) {
    const volume::Volume v = volume::make_procedural(volume::ProceduralKind::blobs, {40, 36, 32}, {1.0, 1.0, 1.0});
    scene::TransferFunction faint = volcast::testing::blobs_tf();
    faint.opacity_unit = 20.0;
    scene::Camera camera;
    camera.eye = {60, -50, 40};
    camera.up = {0, 0, 1};
    camera.fov_y_degrees = 40;
    const Rendered uniform = march(v, faint, settings(48, 0.5, false), camera);
    const Rendered adaptive = march(v, faint, settings(48, 0.5, true), camera);
    ASSERT_TRUE(adaptive.adaptive);
    ASSERT_FALSE(uniform.adaptive);
    float darkest = 1.0f;
    for (const auto& px : adaptive.frame.rgba) darkest = std::min(darkest, 1.0f - px.a);
    ASSERT_GT(darkest, 0.125f) << "the test needs a medium no ray sees through at under 1/8";
    ASSERT_LT(darkest, 0.9f) << "... and one that absorbs something";
    EXPECT_TRUE(bit_equal(adaptive.frame, uniform.frame));
    EXPECT_EQ(adaptive.samples, uniform.samples);
}

// Through a homogeneous medium a step of any length is exact (the tables hold exp(-kappa m h) for each
// m), so coarse steps keep the closed form while taking fewer steps.
TEST_F(AdaptiveSteps, AHomogeneousBoxStaysExact) {
    const volume::Volume v = volcast::testing::constant_volume({24, 20, 16}, {1, 1, 1}, 1.0f);
    const glm::dvec3 rgb(0.9, 0.6, 0.3);
    scene::TransferFunction tf;
    tf.points = {{0.0, rgb, 0.5}, {2.0, rgb, 0.5}};
    tf.opacity_unit = std::log(2.0) / 0.6;  // kappa = 0.6: rays through the box fall to T ~ 1e-5
    scene::Camera camera;
    camera.eye = {34, -26, 18};
    camera.fov_y_degrees = 40;
    scene::RenderSettings s = settings(48, 0.5, true);
    s.early_termination = 0.0;  // so that the coarse steps run to the far side
    const Rendered adaptive = march(v, tf, s, camera);
    s.adaptive_steps = false;
    const Rendered uniform = march(v, tf, s, camera);
    const double worst = volcast::testing::homogeneous_box_error(adaptive.frame, camera, v.extent(), rgb, 0.6);
    const double uniform_worst = volcast::testing::homogeneous_box_error(uniform.frame, camera, v.extent(), rgb, 0.6);
    EXPECT_LT(worst, 2e-5) << "float rounding only (the uniform march's: " << uniform_worst << ")";
    EXPECT_LT(double(adaptive.samples), 0.7 * double(uniform.samples));
}

// Skipping drops only transparent steps at the chord ends, and the coarse steps never end by where it
// stops: with adaptive steps, jittered or not, the frames agree bit for bit.
TEST_F(AdaptiveSteps, SkippingStillChangesNothing) {
    const volume::Volume head = volcast::testing::colin27_head();
    const scene::TransferFunction tf = volcast::testing::colin27_tf();
    for (const bool jittered : {false, true}) {
        scene::RenderSettings s = settings(64, 1.0, true);
        if (jittered) s.jitter = scene::Jitter{7u};
        const Rendered skipped = march(head, tf, s, head_camera(), true);
        const Rendered dense = march(head, tf, s, head_camera(), false);
        EXPECT_TRUE(bit_equal(skipped.frame, dense.frame)) << (jittered ? "jittered" : "");
        EXPECT_LT(skipped.samples, dense.samples);
    }
}

// On the head, whose skin and tissue dim rays fast, a third fewer steps for an error within a tenth of the
// uniform march's (against the exact CPU reference).
TEST_F(AdaptiveSteps, TheHeadTakesFewerStepsForAboutTheSameError) {
    const volume::Volume head = volcast::testing::colin27_head();
    const scene::TransferFunction tf = volcast::testing::colin27_tf();
    const scene::Camera camera = head_camera();
    const Frame exact = reference::render_dvr(camera, tf, settings(64, 1.0, false), head);
    for (const double step : {0.5, 2.0}) {
        const Rendered uniform = march(head, tf, settings(64, step, false), camera);
        const Rendered adaptive = march(head, tf, settings(64, step, true), camera);
        const double uniform_error = volcast::testing::compare(uniform.frame, exact).rmse;
        const double adaptive_error = volcast::testing::compare(adaptive.frame, exact).rmse;
        EXPECT_LT(adaptive_error, 1.1 * uniform_error) << "step " << step;
        EXPECT_LT(double(adaptive.samples), 0.8 * double(uniform.samples)) << "step " << step;
        EXPECT_FALSE(bit_equal(adaptive.frame, uniform.frame)) << "step " << step << ": no step grew";
    }
}

// The 2-D TF classifies in the kernel at each step's length: a homogeneous medium under a box shape stays
// exact too.
TEST_F(AdaptiveSteps, ATwoDimensionalTransferFunctionScalesItsSteps) {
    const volume::Volume v = volcast::testing::constant_volume({24, 20, 16}, {1, 1, 1}, 1.0f);
    const glm::dvec3 rgb(0.3, 0.8, 0.5);
    scene::TransferFunction tf;
    scene::TransferShape box;
    box.value = {0.5, 1.5};
    box.gradient = {0.0, 1.0};
    box.rgb = rgb;
    box.alpha = 0.5;
    tf.shapes = {box};
    tf.opacity_unit = std::log(2.0) / 0.6;
    scene::Camera camera;
    camera.eye = {34, -26, 18};
    camera.fov_y_degrees = 40;
    scene::RenderSettings s = settings(48, 0.5, true);
    s.early_termination = 0.0;
    const Rendered adaptive = march(v, tf, s, camera);
    s.adaptive_steps = false;
    const Rendered uniform = march(v, tf, s, camera);
    EXPECT_LT(volcast::testing::homogeneous_box_error(adaptive.frame, camera, v.extent(), rgb, 0.6), 2e-5);
    EXPECT_LT(double(adaptive.samples), 0.7 * double(uniform.samples));
}

}  // namespace
