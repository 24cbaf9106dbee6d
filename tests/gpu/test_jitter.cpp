// Jittered ray starts (render.jitter): deterministic per seed and frame, exact where the medium is
// homogeneous, and unbiased: the mean of many seeds converges on the exact integral.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::bit_equal;
using volcast::testing::blobs_tf;
using volcast::testing::GpuTest;

namespace {

scene::RenderSettings jittered(std::uint32_t size, double step, std::uint32_t seed) {
    scene::RenderSettings s;
    s.width = s.height = size;
    s.step = step;
    s.early_termination = 0.0;
    s.jitter = scene::Jitter{seed};
    return s;
}

}  // namespace

TEST_F(GpuTest, JitterIsDeterministicPerSeedAndFrame) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {32, 32, 32}, {1, 1, 1});
    scene::Camera camera;
    camera.eye = {50, -60, 35};
    for (const auto classification : {scene::Classification::post, scene::Classification::preintegrated}) {
        auto s = jittered(48, 2.0, 7);
        s.classification = classification;
        render::Renderer renderer(context(), volume, blobs_tf(), s, camera.projection);
        renderer.submit({0, camera, false});
        const Frame first = renderer.collect().frame;
        renderer.submit({0, camera, false});
        const Frame again = renderer.collect().frame;
        renderer.submit({1, camera, false});
        const Frame next_frame = renderer.collect().frame;
        EXPECT_TRUE(bit_equal(first, again)) << "same seed, same frame";
        EXPECT_FALSE(bit_equal(first, next_frame)) << "each frame has its own pattern";
        s.jitter->seed = 8;
        EXPECT_FALSE(bit_equal(first, render(volume, blobs_tf(), s, camera))) << "another seed";
        s.jitter.reset();
        EXPECT_FALSE(bit_equal(first, render(volume, blobs_tf(), s, camera))) << "jitter does something";
    }
}

TEST_F(GpuTest, JitteredHomogeneousBoxIsExact) {
    // Lead step, full steps and last step are each homogeneous: no offset can change the integral.
    const auto volume = volcast::testing::constant_volume({16, 16, 16}, {1, 1, 1}, 1.0f);
    scene::TransferFunction tf;
    tf.points = {{0.0, {0.9, 0.6, 0.3}, 0.5}, {2.0, {0.9, 0.6, 0.3}, 0.5}};
    tf.opacity_unit = 3.0;
    const double kappa = std::log(2.0) / tf.opacity_unit;
    scene::Camera camera;
    camera.eye = {30, -22, 14};
    camera.fov_y_degrees = 40;
    for (const double step : {0.7, 3.0}) {
        const auto s = jittered(40, step, 3);
        const double worst = volcast::testing::homogeneous_box_error(render(volume, tf, s, camera), camera,
                                                                     volume.extent(), {0.9, 0.6, 0.3}, kappa);
        EXPECT_LE(worst, 1e-4) << "step " << step;
    }
}

TEST_F(GpuTest, JitterAveragesToTheExactIntegral) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::marschner_lobb, {41, 41, 41}, {1, 1, 1});
    scene::TransferFunction tf;
    tf.points = {{0.0, {0.1, 0.2, 0.8}, 0.0}, {0.5, {0.9, 0.8, 0.2}, 0.3}, {1.0, {1, 0.3, 0.2}, 0.8}};
    tf.opacity_unit = 3.0;
    scene::Camera camera;
    camera.eye = {50, -60, 40};
    camera.fov_y_degrees = 40;
    auto s = jittered(48, 2.0, 0);
    const Frame ref = reference::render_dvr(camera, tf, s, volume);
    // 32 frames of one renderer: each frame's jitter is another hash of pixel, frame and seed.
    const int seeds = 32;
    Frame mean = ref;
    for (auto& px : mean.rgba) px = glm::vec4(0.0f);
    double single = 0;
    render::Renderer renderer(context(), volume, tf, s, camera.projection);
    for (int k = 0; k < seeds; ++k) {
        renderer.submit({k, camera, false});
        const Frame f = renderer.collect().frame;
        if (k == 0) single = volcast::testing::compare(f, ref).rmse;
        for (std::size_t i = 0; i < f.rgba.size(); ++i) mean.rgba[i] += f.rgba[i] / float(seeds);
    }
    s.jitter.reset();
    const double fixed = volcast::testing::compare(render(volume, tf, s, camera), ref).rmse;
    const double averaged = volcast::testing::compare(mean, ref).rmse;
    // The signed error over the image: a bias would show here, noise averages out.
    double signed_error = 0;
    for (std::size_t i = 0; i < mean.rgba.size(); ++i) signed_error += double(mean.rgba[i].a) - double(ref.rgba[i].a);
    signed_error /= double(mean.rgba.size());
    std::printf(
        "[ figures ] marschner_lobb step 2: RMSE unjittered %.3g, one jittered %.3g, mean of %d jittered frames %.3g; "
        "mean signed alpha error %.2g\n",
        fixed, single, seeds, averaged, signed_error);
    EXPECT_LT(averaged, single / 3);  // noise falls as 1/sqrt(seeds) (1/5.7) while nothing biases it
    EXPECT_LT(averaged, fixed);
}
