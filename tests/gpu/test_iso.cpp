// Isosurfaces on the GPU against the exact CPU reference (tests/reference) and closed forms.
#include <cstdio>
#include <filesystem>
#include <random>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

struct IsoCase {
    scene::RenderSettings settings;
    std::vector<reference::IsoSurface> surfaces;
    reference::Shading shading;
};

IsoCase iso_case(std::uint32_t size, std::vector<scene::IsoSurface> surfaces, bool phong) {
    IsoCase c;
    c.settings.mode = scene::Mode::iso;
    c.settings.width = c.settings.height = size;
    c.settings.isosurfaces = surfaces;
    c.settings.shading = phong ? scene::Shading::phong : scene::Shading::none;
    c.settings.early_termination = 0.0;
    c.settings.aovs.depth = c.settings.aovs.normal = c.settings.aovs.value = true;
    for (const auto& s : surfaces) c.surfaces.push_back({s.value, *s.color, s.opacity});
    c.shading.model = phong ? reference::ShadingModel::phong : reference::ShadingModel::none;
    return c;
}

struct DepthFigures {
    double within = 0.0;         // fraction of pixels both hit whose depth agrees within 1e-2 voxel
    double mask_mismatch = 0.0;  // fraction of all pixels where one hits and the other does not
    double worst = 0.0;          // largest depth difference, voxels
    double rgba_max = 0.0;       // largest RGBA difference
};

DepthFigures compare_iso(const Frame& gpu, const reference::IsoImage& ref, double voxel) {
    DepthFigures f;
    std::size_t both = 0, within = 0, mismatch = 0;
    const auto& z = gpu.aovs.at("Z");
    for (std::size_t i = 0; i < z.size(); ++i) {
        const bool gpu_hit = std::isfinite(z[i]), ref_hit = std::isfinite(ref.depth[i]);
        for (int c = 0; c < 4; ++c) EXPECT_TRUE(std::isfinite(gpu.rgba[i][c])) << "pixel " << i;
        if (gpu_hit != ref_hit) {
            ++mismatch;
            continue;
        }
        if (!gpu_hit) continue;
        ++both;
        const double d = std::abs(double(z[i]) - ref.depth[i]) / voxel;
        within += d <= 1e-2;
        f.worst = std::max(f.worst, d);
    }
    for (std::size_t i = 0; i < gpu.rgba.size(); ++i)
        for (int c = 0; c < 4; ++c)
            f.rgba_max = std::max(f.rgba_max, std::abs(double(gpu.rgba[i][c]) - ref.frame.rgba[i][c]));
    f.within = both ? double(within) / double(both) : 0.0;
    f.mask_mismatch = double(mismatch) / double(z.size());
    return f;
}

// Iso colours here are explicit; the TF only has to exist.
const scene::TransferFunction kAnyTf = {{{0.0, {1, 1, 1}, 1.0}}, 1.0};

// The GPU's iso image of `v` against the reference's, with a figures line for the test log.
DepthFigures iso_against_reference(const volume::Volume& v, const scene::Camera& camera, const IsoCase& c,
                                   const char* what) {
    const Frame gpu = GpuTest::render(v, kAnyTf, c.settings, camera);
    const auto ref = reference::render_iso(camera, c.settings, reference::Field(v), c.surfaces, c.shading);
    const auto f = compare_iso(gpu, ref, 1.0);
    std::printf("[ figures ] %s: %.3f%% of hits within 1e-2 voxel (worst %.3g), mask mismatch %.3f%%, RGBA max %.3g\n",
                what, 100 * f.within, f.worst, 100 * f.mask_mismatch, f.rgba_max);
    return f;
}

}  // namespace

TEST_F(GpuTest, IsoDepthOnASphereDistanceFieldMatchesReference) {
    const auto v = volume::make_procedural(volume::ProceduralKind::sphere, {48, 40, 36}, {1, 1, 1.5});
    scene::Camera camera;
    camera.eye = {70, -80, 50};
    camera.fov_y_degrees = 35;
    const auto f =
        iso_against_reference(v, camera, iso_case(96, {{2.0, glm::dvec3(0.9, 0.7, 0.5), 1.0}}, true), "sphere iso");
    EXPECT_GE(f.within, 0.995);
    EXPECT_LT(f.mask_mismatch, 0.005);
    EXPECT_LT(f.rgba_max, 1e-2);
}

TEST_F(GpuTest, IsoUnderADirectionalLightMatchesReference) {
    const auto v = volume::make_procedural(volume::ProceduralKind::sphere, {40, 40, 40}, {1, 1, 1});
    scene::Camera camera;
    camera.eye = {70, -80, 50};
    camera.fov_y_degrees = 35;
    for (const bool camera_space : {true, false}) {
        IsoCase c = iso_case(64, {{2.0, glm::dvec3(0.9, 0.7, 0.5), 1.0}}, true);
        const glm::dvec3 toward(-0.5, 0.8, 0.6);
        c.settings.light = scene::Light{toward / 1.118033988749895,
                                        camera_space ? scene::LightSpace::camera : scene::LightSpace::world};
        c.shading.light = reference::Light{toward, camera_space};
        const auto f =
            iso_against_reference(v, camera, c, camera_space ? "sphere iso, camera light" : "sphere iso, world light");
        EXPECT_GE(f.within, 0.995);
        EXPECT_LT(f.rgba_max, 1e-2);
    }
}

TEST_F(GpuTest, IsoDepthOnTheHeadMatchesReference) {
    const auto v = volcast::testing::colin27_head();
    scene::Camera camera;
    camera.eye = {230, 470, 150};
    camera.fov_y_degrees = 36;
    const auto f = iso_against_reference(
        v, camera,
        iso_case(96, {{45.0, glm::dvec3(0.95, 0.75, 0.65), 0.35}, {110.0, glm::dvec3(1.0, 0.98, 0.9), 1.0}}, true),
        "head iso (2 surfaces)");
    EXPECT_GE(f.within, 0.995);
    EXPECT_LT(f.mask_mismatch, 0.005);
}

TEST_F(GpuTest, IsoFindsAShellThinnerThanTheStep) {
    // One plane of voxels at 1, the rest 0: above 0.95 only within 0.05 voxel of the plane's centres, a
    // shell 0.1 voxel thick. Every ray that crosses the plane inside the box must hit it.
    volume::Volume v = volcast::testing::constant_volume({12, 12, 17}, {1, 1, 1}, 0.0f);
    auto* voxels = reinterpret_cast<float*>(v.voxels.data());
    for (std::size_t i = 12 * 12 * 8; i < 12 * 12 * 9; ++i) voxels[i] = 1.0f;
    v.max_value = 1.0;
    scene::Camera camera;
    camera.eye = {9, -14, 17};
    camera.fov_y_degrees = 50;
    auto c = iso_case(64, {{0.95, glm::dvec3(1, 1, 1), 1.0}}, false);
    c.settings.step = 1.0;
    const Frame gpu = render(v, kAnyTf, c.settings, camera);
    int crossing = 0, hit = 0;
    for (std::uint32_t py = 0; py < 64; ++py)
        for (std::uint32_t px = 0; px < 64; ++px) {
            const auto ray = reference::pixel_ray(camera, 64, 64, px, py);
            const auto chord = reference::box_chord(ray, v.extent());
            if (chord.empty()) continue;
            // The plane z = 0 (voxel layer 8's centres): does the chord cross it, away from the side walls?
            const double t = -ray.origin.z / ray.direction.z;
            const glm::dvec3 at = ray.origin + t * ray.direction;
            if (!(t > chord.t0 && t < chord.t1) || std::abs(at.x) > 5.4 || std::abs(at.y) > 5.4) continue;
            ++crossing;
            hit += gpu.at(px, py).a == 1.0f;
        }
    std::printf("[ figures ] thin shell: %d of %d crossing rays hit\n", hit, crossing);
    EXPECT_GT(crossing, 500);
    EXPECT_EQ(hit, crossing);
}

TEST_F(GpuTest, IsoStaysFiniteWhereTheIsovalueEqualsVoxelValues) {
    volume::Volume v;
    v.dims = {10, 9, 8};
    v.type = VoxelType::uint8;
    v.voxels.resize(10 * 9 * 8);
    std::mt19937 rng(3);
    for (auto& b : v.voxels) b = std::byte((rng() % 3) * 64);  // 0, 64, 128 only
    v.max_value = 128;
    v.origin = "levels";
    scene::Camera camera;
    camera.eye = {-3, 2, 1};  // inside
    camera.target = {10, 5, -3};
    for (double value : {0.0, 64.0, 128.0}) {
        auto c = iso_case(32, {{value, glm::dvec3(1, 0.5, 0.2), 0.7}}, true);
        const Frame f = render(v, kAnyTf, c.settings, camera);
        for (std::size_t i = 0; i < f.rgba.size(); ++i) {
            for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(f.rgba[i][k])) << "isovalue " << value;
            for (const char* n : {"N.X", "N.Y", "N.Z"}) ASSERT_TRUE(std::isfinite(f.aovs.at(n)[i]));
        }
    }
    const auto constant = volcast::testing::constant_volume({6, 6, 6}, {1, 1, 1}, 5.0f);
    auto c = iso_case(16, {{5.0, glm::dvec3(1, 1, 1), 1.0}}, true);
    const Frame f = render(constant, kAnyTf, c.settings, camera);
    for (const auto& px : f.rgba) EXPECT_EQ(px.a, 0.0f) << "a field equal to the isovalue crosses nothing";
}

TEST_F(GpuTest, NestedTransparentSpheresCompositeInRayOrder) {
    const auto v = volume::make_procedural(volume::ProceduralKind::sphere, {40, 40, 40}, {1, 1, 1});
    scene::Camera camera;
    camera.eye = {0, -70, 0};
    camera.fov_y_degrees = 40;
    // Outer (value 2) translucent red, inner (value 9) translucent blue: seen through both, red first.
    auto c = iso_case(64, {{9.0, glm::dvec3(0, 0, 1), 0.5}, {2.0, glm::dvec3(1, 0, 0), 0.5}}, false);
    const Frame gpu = render(v, kAnyTf, c.settings, camera);
    const auto ref = reference::render_iso(camera, c.settings, reference::Field(v), c.surfaces, c.shading);
    const auto f = compare_iso(gpu, ref, 1.0);
    std::printf("[ figures ] nested spheres: RGBA max %.3g\n", f.rgba_max);
    EXPECT_LT(f.rgba_max, 1e-4);
    // The centre ray meets outer, inner, inner, outer: rgb = 0.5 red + 0.25 blue + 0.125 blue + 0.0625 red.
    const glm::vec4 centre = gpu.at(32, 32);
    EXPECT_NEAR(centre.r, 0.5 + 0.0625, 1e-5);
    EXPECT_NEAR(centre.b, 0.25 + 0.125, 1e-5);
    EXPECT_NEAR(centre.a, 1.0 - 0.0625, 1e-5);
}
