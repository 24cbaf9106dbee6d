// Lit DVR (render.shading "phong" with mode dvr) on the GPU against the CPU reference's lit integral, and
// the properties the contract promises: the extinction is the unlit one, a flat field is not lit, the
// light's side is the bright side.
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::blobs_tf;
using volcast::testing::GpuTest;

namespace {

scene::RenderSettings lit_settings(std::uint32_t w, std::uint32_t h, double step = 0.5) {
    scene::RenderSettings s;
    s.width = w;
    s.height = h;
    s.step = step;
    s.shading = scene::Shading::phong;
    s.early_termination = 0.0;  // compare the quadrature alone
    return s;
}

struct LitCase {
    const char* name;
    std::optional<scene::Light> light;
    double max_rmse, max_abs;  // 3-5x what lavapipe measures (the figures line)
};

}  // namespace

TEST_F(GpuTest, LitBlobsMatchReference) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {48, 48, 48}, {1, 1, 1});
    const auto tf = blobs_tf();
    scene::Camera camera;
    camera.eye = {70, -80, 50};
    camera.fov_y_degrees = 36;
    const std::vector<LitCase> cases = {
        {"headlight", std::nullopt, 1e-4, 4e-3},
        {"camera-space light from the upper left",
         scene::Light{glm::normalize(glm::dvec3(-1, 1, 1)), scene::LightSpace::camera}, 1e-4, 5e-3},
        {"world light from +x", scene::Light{{1, 0, 0}, scene::LightSpace::world}, 1e-4, 3e-3},
    };
    for (const LitCase& c : cases) {
        auto s = lit_settings(64, 64, 0.25);
        s.light = c.light;
        const Frame gpu = render(volume, tf, s, camera);
        const Frame ref =
            reference::render_dvr(camera, tf, s, volume, {}, reference::lighting_of(s, tf, volume.spacing));
        const auto e = volcast::testing::compare(gpu, ref);
        std::printf("[ figures ] lit blobs, %s, step 0.25: RMSE %.3g, max %.3g\n", c.name, e.rmse, e.max_abs);
        EXPECT_EQ(e.nonfinite, 0u) << c.name;
        EXPECT_LE(e.rmse, c.max_rmse) << c.name;
        EXPECT_LE(e.max_abs, c.max_abs) << c.name;
    }
}

TEST_F(GpuTest, LitErrorFallsAsStepShrinks) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {40, 40, 40}, {1, 1, 1});
    const auto tf = blobs_tf();
    scene::Camera camera;
    camera.eye = {60, -70, 40};
    auto s = lit_settings(48, 48);
    const Frame ref = reference::render_dvr(camera, tf, s, volume, {}, reference::lighting_of(s, tf, volume.spacing));
    std::vector<double> errors;
    for (double step : {1.0, 0.5, 0.25}) {
        s.step = step;
        const auto e = volcast::testing::compare(render(volume, tf, s, camera), ref);
        std::printf("[ figures ] lit blobs step %.2f: RMSE %.3g, max %.3g\n", step, e.rmse, e.max_abs);
        errors.push_back(e.rmse);
    }
    // Midpoint quadrature of a smooth integrand: each halving at least halves the error.
    EXPECT_LT(errors[1], 0.5 * errors[0]);
    EXPECT_LT(errors[2], 0.5 * errors[1]);
}

TEST_F(GpuTest, LightingLeavesAlphaAndAFlatFieldAlone) {
    const auto tf = blobs_tf();
    scene::Camera camera;
    camera.eye = {50, -40, 30};
    // A constant volume has no gradient: lit and unlit are the same image, bit for bit, and finite.
    {
        const auto volume = volcast::testing::constant_volume({12, 12, 12}, {1, 1, 1}, 0.7f);
        auto s = lit_settings(32, 32);
        const Frame lit = render(volume, tf, s, camera);
        s.shading = scene::Shading::none;
        const Frame unlit = render(volume, tf, s, camera);
        const auto e = volcast::testing::compare(lit, unlit);
        EXPECT_EQ(e.nonfinite, 0u);
        EXPECT_EQ(e.max_abs, 0.0);
    }
    // Lighting changes the colour only: alpha (1 - T) is the unlit one exactly.
    const auto volume = volume::make_procedural(volume::ProceduralKind::blobs, {32, 32, 32}, {1, 1, 1});
    auto s = lit_settings(40, 40);
    const Frame lit = render(volume, tf, s, camera);
    s.shading = scene::Shading::none;
    const Frame unlit = render(volume, tf, s, camera);
    double colour_change = 0;
    for (std::size_t i = 0; i < lit.rgba.size(); ++i) {
        ASSERT_EQ(lit.rgba[i].a, unlit.rgba[i].a) << "pixel " << i;
        colour_change = std::max(colour_change, double(std::abs(lit.rgba[i].r - unlit.rgba[i].r)));
    }
    EXPECT_GT(colour_change, 0.05);  // and lighting did something
    // A threshold far above any gradient fades the lighting out: the unlit image within rounding.
    s.shading = scene::Shading::phong;
    s.phong.gradient_threshold = 1e12;
    EXPECT_LT(volcast::testing::compare(render(volume, tf, s, camera), unlit).max_abs, 1e-6);
}

TEST_F(GpuTest, LitSphereIsBrightestFacingTheLight) {
    const auto volume = volume::make_procedural(volume::ProceduralKind::sphere, {32, 32, 32}, {1, 1, 1});
    scene::TransferFunction tf;
    // The field is the signed distance to the sphere (positive inside): opaque from just inside its surface.
    tf.points = {{-1.0, {1, 1, 1}, 0.0}, {0.0, {1, 1, 1}, 1.0}};
    tf.opacity_unit = 0.2;
    scene::Camera camera;
    camera.eye = {0, -80, 0};
    camera.up = {0, 0, 1};
    camera.fov_y_degrees = 30;  // image x runs along world +x
    auto s = lit_settings(48, 48);
    s.phong.ks = 0.0;
    s.phong.gradient_threshold = 0.1;  // the distance field's gradient is 1
    for (double side : {1.0, -1.0}) {
        // From the camera's side and to the right (or left): two-sided lighting lights both limbs alike, so
        // the light must come from the front for one side of the visible surface to face it.
        s.light = scene::Light{glm::normalize(glm::dvec3(side, -1, 0)), scene::LightSpace::world};
        const Frame frame = render(volume, tf, s, camera);
        double brightest = -1;
        std::uint32_t at_x = 0;
        for (std::uint32_t x = 0; x < s.width; ++x) {
            const double r = frame.at(x, s.height / 2).r;
            if (r > brightest) brightest = r, at_x = x;
        }
        // The brightest pixel of the middle row is where the normal faces the light: right of centre when
        // it comes from +x, left of it from -x.
        if (side > 0)
            EXPECT_GT(at_x, s.width / 2 + 4) << "light from +x";
        else
            EXPECT_LT(at_x, s.width / 2 - 4) << "light from -x";
    }
}

namespace {

// A volume whose faces are as lit as its inside: a tilted ramp, opaque from its lowest values, seen
// close enough that the half-voxel shell outside the outer voxel centres fills many pixels.
volume::Volume tilted_ramp(std::int64_t n) {
    volume::Volume v;
    v.dims = {n, n, n};
    v.type = VoxelType::float32;
    v.voxels.resize(std::size_t(n * n * n) * sizeof(float));
    auto* f = reinterpret_cast<float*>(v.voxels.data());
    for (std::int64_t z = 0; z < n; ++z)
        for (std::int64_t y = 0; y < n; ++y)
            for (std::int64_t x = 0; x < n; ++x)
                f[(z * n + y) * n + x] = float(x + 2 * y + 3 * z) + 0.3f * float((x * 7 + y * 3 + z * 5) % 4);
    v.min_value = 0.0;
    v.max_value = 6.0 * double(n - 1) + 0.9;
    v.origin = "tilted ramp";
    return v;
}

}  // namespace

TEST_F(GpuTest, TheGradientTextureChangesLitImagesOnlyByRounding) {
    // The padded texture of central differences must give the six-fetch gradient everywhere, the outer
    // half-voxel shell included (render/gpu_volume.h), lit and with a 2-D TF that reads |gradient|.
    const auto ramp = tilted_ramp(12);
    scene::TransferFunction lit_tf;
    lit_tf.points = {{0, {0.9, 0.6, 0.3}, 0.3}, {70, {0.3, 0.6, 0.9}, 0.3}};
    lit_tf.opacity_unit = 2.0;
    scene::TransferFunction shapes_tf = lit_tf;
    shapes_tf.points.clear();
    // Its alpha follows |gradient| (about 3.7 inside, half that at the faces): the shell shows in it.
    shapes_tf.shapes = {
        scene::TransferShape{scene::ShapeKind::gaussian, {35.0, 25.0}, {3.7, 1.0}, {1.0, 0.8, 0.4}, 0.6}};
    scene::Camera camera;
    camera.eye = {14, -16, 11};
    camera.fov_y_degrees = 50;
    struct Case {
        const char* name;
        const scene::TransferFunction* tf;
        bool lit;
    };
    for (const Case& c :
         {Case{"phong", &lit_tf, true}, Case{"2-D TF", &shapes_tf, false}, Case{"2-D TF, phong", &shapes_tf, true}}) {
        auto s = lit_settings(64, 64, 0.25);
        if (!c.lit) s.shading = scene::Shading::none;
        render::RendererOptions direct;
        direct.gradient_texture = false;
        render::Renderer with_texture(context(), ramp, *c.tf, s, camera.projection);
        render::Renderer six_fetches(context(), ramp, *c.tf, s, camera.projection, direct);
        ASSERT_TRUE(with_texture.variant().gradient_texture) << c.name;
        ASSERT_FALSE(six_fetches.variant().gradient_texture) << c.name;
        const auto e = volcast::testing::compare(with_texture.render(camera), six_fetches.render(camera));
        std::printf("[ figures ] gradient texture against six fetches, %s: RMSE %.3g, max %.3g\n", c.name, e.rmse,
                    e.max_abs);
        EXPECT_LE(e.max_abs, 2e-5) << c.name;
    }
}
