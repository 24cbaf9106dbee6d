// Pre-integrated classification (render.classification "preintegrated") on the GPU against the exact
// integral of the CPU reference, and against post-classification where a narrow TF feature decides.
#include <cmath>
#include <cstdio>

#include "gpu_test.h"
#include "reference.h"
#include "render/preintegration.h"

using namespace volcast;
using volcast::testing::blobs_tf;
using volcast::testing::GpuTest;
using volcast::testing::spike_tf;

namespace {

scene::RenderSettings dvr_settings(std::uint32_t size, double step, bool preintegrated) {
    scene::RenderSettings s;
    s.width = s.height = size;
    s.step = step;
    s.early_termination = 0.0;  // the quadrature alone
    s.classification = preintegrated ? scene::Classification::preintegrated : scene::Classification::post;
    return s;
}

}  // namespace

TEST(Preintegration, HomogeneousAndSteppedLinesAreExact) {
    scene::TransferFunction tf;
    tf.points = {{0.0, {0.2, 0.4, 0.8}, 0.3},
                 {1.0, {0.2, 0.4, 0.8}, 0.3},
                 {1.0, {1.0, 0.5, 0.1}, 0.9},
                 {2.0, {0.6, 0.6, 0.6}, 0.6}};
    tf.opacity_unit = 2.0;
    // front == back: rgb (1 - e^-tau), tau = kappa h, on both sides of the step and exactly at it (the
    // later point wins, as the TF is right-continuous).
    for (const auto& [value, alpha, rgb] :
         {std::tuple{0.5, 0.3, glm::dvec3(0.2, 0.4, 0.8)}, std::tuple{1.0, 0.9, glm::dvec3(1.0, 0.5, 0.1)}}) {
        const double h = 1.7;
        const double tau = -std::log(1 - alpha) / tf.opacity_unit * h;
        const glm::dvec4 e = render::integrate_linear_step(tf, value, value, h);
        EXPECT_NEAR(e.w, tau, 1e-14 * tau) << value;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(e[c], rgb[c] * -std::expm1(-tau), 1e-14) << value;
    }
    // Across the step: the line 0.5 -> 1.5 spends its first half at the lower medium, then rises from
    // the upper point at 1.0: against 2^16 homogeneous slices of it, each composited front to back.
    for (const auto& [front, back] : {std::pair{0.5, 1.5}, std::pair{1.5, 0.5}}) {
        const double h = 3.0;
        const glm::dvec4 e = render::integrate_linear_step(tf, front, back, h);
        glm::dvec3 radiance(0.0);
        double tau = 0.0;
        const int slices = 1 << 16;
        for (int k = 0; k < slices; ++k) {
            const double v = front + (back - front) * (k + 0.5) / slices;
            const glm::dvec4 c = render::evaluate_transfer_function(tf, v);
            const double d = -std::log(1 - c.a) / tf.opacity_unit * h / slices;
            radiance += std::exp(-tau) * glm::dvec3(c) * -std::expm1(-d);
            tau += d;
        }
        EXPECT_TRUE(std::isfinite(e.r) && std::isfinite(e.w));
        EXPECT_NEAR(e.w, tau, 1e-9 * tau) << front << " -> " << back;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(e[c], radiance[c], 1e-8) << front << " -> " << back;
    }
}

TEST_F(GpuTest, PreintegratedHomogeneousBoxIsExactAtAnyStep) {
    const auto volume = volcast::testing::constant_volume({16, 16, 16}, {1, 1, 1}, 1.0f);
    scene::TransferFunction tf;
    tf.points = {{0.0, {0.9, 0.6, 0.3}, 0.5}, {2.0, {0.9, 0.6, 0.3}, 0.5}};
    tf.opacity_unit = 4.0;
    const double kappa = std::log(2.0) / tf.opacity_unit;
    scene::Camera camera;
    camera.eye = {30, -22, 14};
    camera.fov_y_degrees = 40;
    for (double step : {0.5, 1.7, 4.0, 9.0}) {
        const auto s = dvr_settings(48, step, true);
        const double worst = volcast::testing::homogeneous_box_error(render(volume, tf, s, camera), camera,
                                                                     volume.extent(), {0.9, 0.6, 0.3}, kappa);
        EXPECT_LE(worst, 1e-4) << "step " << step;
    }
}

TEST_F(GpuTest, PreintegratedBlobsMatchReferenceAndConvergeAtSecondOrder) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {48, 48, 48}, {1, 1, 1});
    const auto tf = blobs_tf();
    scene::Camera camera;
    camera.eye = {70, -80, 50};
    auto s = dvr_settings(64, 1.0, true);
    const Frame ref = reference::render_dvr(camera, tf, s, volume);
    std::vector<double> errors;
    for (double step : {2.0, 1.0, 0.5}) {
        s.step = step;
        const auto e = volcast::testing::compare(render(volume, tf, s, camera), ref);
        s.classification = scene::Classification::post;
        const auto post = volcast::testing::compare(render(volume, tf, s, camera), ref);
        s.classification = scene::Classification::preintegrated;
        std::printf("[ figures ] blobs step %.1f: pre-integrated RMSE %.3g (max %.3g), post %.3g (max %.3g)\n", step,
                    e.rmse, e.max_abs, post.rmse, post.max_abs);
        EXPECT_EQ(e.nonfinite, 0u);
        errors.push_back(e.rmse);
    }
    EXPECT_LT(errors[1], 0.5 * errors[0]);
    EXPECT_LT(errors[2], 0.5 * errors[1]);
    EXPECT_LT(errors[2], 2e-4);
}

TEST_F(GpuTest, PreintegrationAtStep1BeatsPostClassificationAtStepQuarterOnASpike) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {48, 48, 48}, {1, 1, 1});
    const auto tf = spike_tf();
    scene::Camera camera;
    camera.eye = {70, -80, 50};
    auto s = dvr_settings(64, 1.0, true);
    const Frame ref = reference::render_dvr(camera, tf, s, volume);
    const auto pre = volcast::testing::compare(render(volume, tf, s, camera), ref);
    s = dvr_settings(64, 0.25, false);
    const auto post = volcast::testing::compare(render(volume, tf, s, camera), ref);
    std::printf("[ figures ] spike: pre-integrated step 1 RMSE %.3g (max %.3g), post step 0.25 RMSE %.3g (max %.3g)\n",
                pre.rmse, pre.max_abs, post.rmse, post.max_abs);
    EXPECT_LT(pre.rmse, post.rmse);
}
