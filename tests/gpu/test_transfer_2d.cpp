// 2-D transfer functions (transfer_function.shapes: boxes and Gaussians over value and gradient
// magnitude) on the GPU against the CPU reference, and what they are for: showing boundaries, hiding
// interiors, with empty-space skipping still exact.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

// A ball of value 1 whose edge ramps linearly to 0 over `ramp` voxels: gradient magnitude 1 / ramp in the
// shell, 0 inside and outside it.
volume::Volume ramp_ball(double radius, double ramp) {
    volume::Volume v = volcast::testing::constant_volume({32, 32, 32}, {1, 1, 1}, 0.0f);
    auto* f = reinterpret_cast<float*>(v.voxels.data());
    for (int k = 0; k < 32; ++k)
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i) {
                const double r = std::sqrt((i - 15.5) * (i - 15.5) + (j - 15.5) * (j - 15.5) + (k - 15.5) * (k - 15.5));
                f[(std::size_t(k) * 32 + j) * 32 + i] = float(std::clamp((radius - r) / ramp, 0.0, 1.0));
            }
    v.min_value = 0.0;
    v.max_value = 1.0;
    return v;
}

scene::TransferFunction shapes_tf(std::vector<scene::TransferShape> shapes, double unit = 2.0) {
    scene::TransferFunction tf;
    tf.shapes = std::move(shapes);
    tf.opacity_unit = unit;
    return tf;
}

scene::RenderSettings settings(std::uint32_t size, double step) {
    scene::RenderSettings s;
    s.width = s.height = size;
    s.step = step;
    s.early_termination = 0.0;
    return s;
}

}  // namespace

TEST_F(GpuTest, ShapesMatchReference) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {40, 40, 40}, {1, 1, 1});
    scene::Camera camera;
    camera.eye = {60, -70, 45};
    // Two Gaussians: the flanks of the blobs (mid values, steep) in orange, their cores (high values, flat)
    // in blue. Smooth shapes: the march converges at second order.
    const auto tf = shapes_tf({{scene::ShapeKind::gaussian, {0.45, 0.12}, {0.08, 0.04}, {1.0, 0.6, 0.2}, 0.6},
                               {scene::ShapeKind::gaussian, {0.9, 0.1}, {0.0, 0.03}, {0.2, 0.4, 1.0}, 0.4}});
    for (const bool lit : {false, true}) {
        auto s = settings(48, 0.25);
        std::optional<reference::DvrLighting> lighting;
        if (lit) {
            s.shading = scene::Shading::phong;
            s.phong.gradient_threshold = 0.01;
            lighting = reference::DvrLighting{};
            lighting->gradient_threshold = 0.01;
        }
        const Frame gpu = render(volume, tf, s, camera);
        const Frame ref = reference::render_dvr(camera, tf, s, volume, {}, lighting);
        const auto e = volcast::testing::compare(gpu, ref);
        std::printf("[ figures ] 2-D TF on blobs%s, step 0.25: RMSE %.3g, max %.3g\n", lit ? ", lit" : "", e.rmse,
                    e.max_abs);
        EXPECT_EQ(e.nonfinite, 0u);
        EXPECT_LE(e.rmse, 3e-4) << (lit ? "lit" : "unlit");
        EXPECT_LE(e.max_abs, 1e-2) << (lit ? "lit" : "unlit");
    }
}

TEST_F(GpuTest, AHighGradientShapeShowsBoundariesAndHidesInteriors) {
    const auto volume = ramp_ball(11.0, 3.0);  // shell gradient 1/3 per voxel
    scene::Camera camera;
    camera.projection = scene::Projection::orthographic;
    camera.eye = {0, -60, 0};
    camera.ortho_height = 32;
    const auto s = settings(33, 0.25);
    // The same value box, without and with a gradient condition.
    const auto values_only = shapes_tf({{scene::ShapeKind::box, {0.05, 1.0}, {0.0, 1e3}, {1, 1, 1}, 0.3}});
    const auto boundary = shapes_tf({{scene::ShapeKind::box, {0.05, 1.0}, {0.2, 1e3}, {1, 1, 1}, 0.3}});
    const auto interior = shapes_tf({{scene::ShapeKind::box, {0.05, 1.0}, {0.0, 0.05}, {1, 1, 1}, 0.3}});
    const Frame all = render(volume, values_only, s, camera);
    const Frame edges = render(volume, boundary, s, camera);
    const Frame inside = render(volume, interior, s, camera);
    // Through the centre a ray crosses the shell twice (2 x 3 voxels) and the core (~2 x 8 voxels); in
    // optical depth, -ln(1 - alpha), which adds along the ray.
    auto depth = [](const Frame& f, std::uint32_t x) { return -std::log(1.0 - double(f.at(x, 16).a)); };
    std::printf("[ figures ] centre ray optical depth: values only %.3f, high gradients %.3f, low gradients %.3f\n",
                depth(all, 16), depth(edges, 16), depth(inside, 16));
    EXPECT_LT(depth(edges, 16), 0.5 * depth(all, 16)) << "the interior is hidden";
    EXPECT_GT(depth(edges, 16), 0.2) << "the boundary shows";
    EXPECT_GT(depth(inside, 16), depth(edges, 16)) << "the core is longer than the two shell crossings";
    // Off the core a ray crosses only the shell: the boundary shape sees nearly all the values-only one
    // does there (all but the shell's outer rim, where the central difference reaches outside and halves
    // the gradient), the interior shape nothing.
    const std::uint32_t rim = 25;  // 8.7 voxels from the axis: through the ramp, outside the core
    std::printf("[ figures ] shell-only ray optical depth: values only %.3f, high gradients %.3f, low %.3f\n",
                depth(all, rim), depth(edges, rim), depth(inside, rim));
    EXPECT_GT(depth(edges, rim), 0.7 * depth(all, rim));
    EXPECT_LT(depth(inside, rim), 0.05 * depth(all, rim));
    // And the reference agrees on the boundary picture.
    reference::Field field(volume);
    const auto e = volcast::testing::compare(edges, reference::render_dvr(camera, boundary, s, field));
    std::printf("[ figures ] boundary box against the reference: RMSE %.3g, max %.3g\n", e.rmse, e.max_abs);
    EXPECT_LE(e.rmse, 2e-2);  // box edges in gradient: first order at the step
}

TEST_F(GpuTest, ShapesKeepEmptySpaceSkippingExact) {
    const auto volume = ramp_ball(8.0, 2.0);
    scene::Camera camera;
    camera.eye = {45, -50, 30};
    const auto tf = shapes_tf({{scene::ShapeKind::box, {0.3, 0.7}, {0.2, 1.0}, {1, 0.8, 0.5}, 0.5},
                               {scene::ShapeKind::gaussian, {0.95, 0.02}, {0.0, 0.05}, {0.3, 0.5, 1}, 0.3}});
    const auto s = settings(48, 0.5);
    render::Renderer with(context(), volume, tf, s, camera.projection);
    render::RendererOptions off;
    off.empty_space_skipping = false;
    render::Renderer without(context(), volume, tf, s, camera.projection, off);
    ASSERT_TRUE(with.variant().skip_empty) << "occupied " << with.occupied_fraction();
    EXPECT_LT(with.occupied_fraction(), 0.6);
    const Frame a = with.render(camera), b = without.render(camera);
    EXPECT_TRUE(volcast::testing::bit_equal(a, b));
}

namespace {

// A picture TF: `width` x `height` pixels, alpha rising to the right, colour changing upward (boundaries
// warmer), over values [0, 1.2] and gradient magnitudes [0, 0.2].
scene::TransferFunction picture_tf(std::uint32_t width, std::uint32_t height) {
    scene::TransferImage image;
    image.value_range = {0.0, 1.2};
    image.gradient_range = {0.0, 0.2};
    image.width = width;
    image.height = height;
    for (std::uint32_t row = 0; row < height; ++row)
        for (std::uint32_t i = 0; i < width; ++i) {
            const float x = (i + 0.5f) / float(width), y = (row + 0.5f) / float(height);
            const float alpha = x < 0.2f ? 0.0f : 0.6f * (x - 0.2f) / 0.8f;
            image.pixels.emplace_back(0.3f + 0.7f * y, 0.5f, 1.0f - 0.7f * y, alpha);
        }
    scene::TransferFunction tf;
    tf.image = image;
    tf.opacity_unit = 2.0;
    return tf;
}

}  // namespace

TEST_F(GpuTest, APictureTransferFunctionMatchesReference) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {40, 40, 40}, {1, 1, 1});
    scene::Camera camera;
    camera.eye = {60, -70, 45};
    const auto tf = picture_tf(16, 8);
    const auto s = settings(48, 0.25);
    const Frame gpu = render(volume, tf, s, camera);
    const auto e = volcast::testing::compare(gpu, reference::render_dvr(camera, tf, s, volume));
    std::printf("[ figures ] 16x8 picture TF on blobs, step 0.25: RMSE %.3g, max %.3g\n", e.rmse, e.max_abs);
    EXPECT_EQ(e.nonfinite, 0u);
    EXPECT_LE(e.rmse, 3e-4);
    EXPECT_LE(e.max_abs, 1e-2);
    // Empty-space skipping stays exact with a picture too: the air is left of the picture's first opaque
    // column.
    render::Renderer with(context(), volume, tf, s, camera.projection);
    render::RendererOptions off;
    off.empty_space_skipping = false;
    render::Renderer without(context(), volume, tf, s, camera.projection, off);
    ASSERT_TRUE(with.variant().skip_empty) << "occupied " << with.occupied_fraction();
    const Frame a = with.render(camera), b = without.render(camera);
    EXPECT_TRUE(volcast::testing::bit_equal(a, b));
    EXPECT_TRUE(volcast::testing::bit_equal(a, gpu));
}
