// Empty-space skipping drops only steps that would have read an exactly transparent table entry, so
// with it and without it DVR frames must agree bit for bit: on the real head, and on hard cases made
// for the brick grid (lone voxels on brick faces, rays along brick faces, a camera inside the volume).
// Iso jumps whole bricks that cannot change a ray, and must agree to float rounding; MIP and MinIP, which
// also start from the bricks' floor, bit for bit.
#include <cmath>
#include <cstring>
#include <optional>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "gpu_test.h"
#include "support/dense_samples.h"

using namespace volcast;
using volcast::testing::bit_equal;
using volcast::testing::GpuTest;

namespace {

float max_alpha(const Frame& f) {
    float m = 0.0f;
    for (const auto& px : f.rgba) m = std::max(m, px.a);
    return m;
}

struct Pair {
    Frame skipped, dense;
    render::ErrorEstimate skipped_error, dense_error;
    double occupied = 1.0;
    bool skipping = false;
};

Pair render_both(const volume::Volume& v, const scene::TransferFunction& tf, const scene::RenderSettings& s,
                 const scene::Camera& camera) {
    Pair out;
    render::Renderer with(GpuTest::context(), v, tf, s, camera.projection);
    out.skipped = with.render(camera, nullptr, &out.skipped_error);
    out.occupied = with.occupied_fraction();
    out.skipping = with.variant().skip_empty;
    render::RendererOptions off;
    off.empty_space_skipping = false;
    render::Renderer without(GpuTest::context(), v, tf, s, camera.projection, off);
    EXPECT_FALSE(without.variant().skip_empty);
    out.dense = without.render(camera, nullptr, &out.dense_error);
    return out;
}

// The same for several cameras, with one pair of renderers per projection: building a pipeline costs
// more than a small frame.
std::vector<Pair> render_both(const volume::Volume& v, const scene::TransferFunction& tf,
                              const scene::RenderSettings& s, const std::vector<scene::Camera>& cameras) {
    std::vector<Pair> out(cameras.size());
    render::RendererOptions off;
    off.empty_space_skipping = false;
    for (const scene::Projection projection : {scene::Projection::perspective, scene::Projection::orthographic}) {
        std::optional<render::Renderer> with, without;
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            if (cameras[c].projection != projection) continue;
            if (!with) {
                with.emplace(GpuTest::context(), v, tf, s, projection);
                without.emplace(GpuTest::context(), v, tf, s, projection, off);
                EXPECT_FALSE(without->variant().skip_empty);
            }
            out[c].skipped = with->render(cameras[c], nullptr, &out[c].skipped_error);
            out[c].occupied = with->occupied_fraction();
            out[c].skipping = with->variant().skip_empty;
            out[c].dense = without->render(cameras[c], nullptr, &out[c].dense_error);
        }
    }
    return out;
}

scene::RenderSettings settings(std::uint32_t w, std::uint32_t h, double step) {
    scene::RenderSettings s;
    s.width = w;
    s.height = h;
    s.step = step;
    return s;
}

// Zero everywhere but a few voxels on both sides of brick faces (7 | 8, 15 | 16) and in the last,
// partial brick, so a wrong apron or a wrong exit step drops visible light.
volume::Volume lone_voxels() {
    volume::Volume v = volcast::testing::constant_volume({37, 30, 21}, {1.0, 1.25, 1.5}, 0.0f);
    auto* f = reinterpret_cast<float*>(v.voxels.data());
    auto at = [&](int x, int y, int z) -> float& { return f[(std::size_t(z) * 30 + y) * 37 + x]; };
    at(7, 10, 10) = 1.0f;
    at(8, 20, 4) = 1.0f;
    at(16, 15, 15) = 1.0f;
    at(15, 7, 8) = 1.0f;
    at(36, 29, 20) = 1.0f;
    at(24, 0, 0) = 1.0f;
    v.max_value = 1.0f;
    return v;
}

scene::TransferFunction lone_voxel_tf() {
    scene::TransferFunction tf;
    tf.points = {{0.0, {0, 0, 0}, 0.0}, {0.05, {0, 0, 0}, 0.0}, {1.0, {1.0, 0.9, 0.7}, 0.9}};
    tf.opacity_unit = 0.5;
    return tf;
}

// Looking down at the lone voxels from outside, with perspective.
scene::Camera oblique_camera() {
    scene::Camera c;
    c.eye = {50, -40, 30};
    c.up = {0, 0, 1};
    c.fov_y_degrees = 40;
    return c;
}

class EmptySpace : public GpuTest {};

TEST_F(EmptySpace, TheHeadIsBitIdenticalWithAndWithoutSkipping) {
    const volume::Volume head = volcast::testing::colin27_head();
    const scene::TransferFunction tf = volcast::testing::colin27_tf();
    scene::Camera camera;
    camera.eye = {230, 470, 150};
    camera.up = {0, 0, 1};
    camera.fov_y_degrees = 36;
    for (const auto classification : {scene::Classification::post, scene::Classification::preintegrated}) {
        auto s = settings(96, 96, classification == scene::Classification::post ? 0.5 : 2.0);
        s.classification = classification;
        const Pair r = render_both(head, tf, s, camera);
        ASSERT_TRUE(r.skipping);
        // Pre-integrated occupancy takes each brick's neighbours in (their ends may lie there).
        EXPECT_LT(r.occupied, classification == scene::Classification::post ? 0.8 : 0.9)
            << "the air around the head should leave bricks empty";
        EXPECT_TRUE(bit_equal(r.skipped, r.dense));
        EXPECT_EQ(r.skipped_error.rms, r.dense_error.rms);
        EXPECT_GT(max_alpha(r.skipped), 0.5f);
    }
}

TEST_F(EmptySpace, LoneVoxelsOnBrickFacesAreNeverSkipped) {
    const volume::Volume v = lone_voxels();
    std::vector<scene::Camera> cameras;
    cameras.push_back(oblique_camera());
    // Orthographic along +x, -y and +z: rays parallel to brick faces, some of them in a face plane.
    for (const glm::dvec3 dir : {glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1)}) {
        scene::Camera ortho;
        ortho.projection = scene::Projection::orthographic;
        ortho.eye = -60.0 * dir;
        ortho.target = {0, 0, 0};
        ortho.up = dir.z != 0 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
        ortho.ortho_height = 48;
        cameras.push_back(ortho);
    }
    scene::Camera inside;
    inside.eye = {1, -2, 0.5};
    inside.target = {10, 8, -4};
    inside.fov_y_degrees = 100;
    cameras.push_back(inside);
    // Pre-integrated steps read both their ends: up to 8 voxels from the centre at step 16, the longest
    // that still skips.
    for (const auto& [classification, step] :
         {std::pair{scene::Classification::post, 0.5}, std::pair{scene::Classification::post, 0.25},
          std::pair{scene::Classification::post, 2.0}, std::pair{scene::Classification::preintegrated, 1.0},
          std::pair{scene::Classification::preintegrated, 16.0}}) {
        auto s = settings(64, 64, step);
        s.classification = classification;
        const std::vector<Pair> pairs = render_both(v, lone_voxel_tf(), s, cameras);
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            const Pair& r = pairs[c];
            ASSERT_TRUE(r.skipping);
            EXPECT_LT(r.occupied, classification == scene::Classification::post ? 0.5 : 0.95);
            EXPECT_TRUE(bit_equal(r.skipped, r.dense))
                << "camera " << c << ", step " << step
                << (s.classification == scene::Classification::post ? "" : ", pre-integrated");
            if (c < 4) {
                EXPECT_GT(max_alpha(r.dense), 0.05f) << "camera " << c << " sees the voxels";
            }
        }
    }
}

TEST_F(EmptySpace, DepthAndTransmittanceAovsAreBitIdenticalToo) {
    const volume::Volume v = lone_voxels();
    const scene::Camera camera = oblique_camera();
    // 1e-8: a depth opacity that rounds the float target 1 - 1e-8 to 1.
    for (const double depth_opacity : {0.5, 0.01, 1e-8}) {
        scene::RenderSettings s = settings(64, 64, 0.5);
        s.aovs.depth = s.aovs.transmittance = true;
        s.depth_opacity = depth_opacity;
        const Pair r = render_both(v, lone_voxel_tf(), s, camera);
        ASSERT_TRUE(r.skipping);
        EXPECT_TRUE(bit_equal(r.skipped, r.dense)) << depth_opacity;
        for (const char* name : {"Z", "T"}) {
            const auto& a = r.skipped.aovs.at(name);
            const auto& b = r.dense.aovs.at(name);
            ASSERT_EQ(a.size(), b.size());
            EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << name << ", " << depth_opacity;
        }
    }
}

TEST_F(EmptySpace, AKeyframedStepKeepsTheGridTrue) {
    const volume::Volume v = lone_voxels();
    const scene::Camera camera = oblique_camera();
    render::Renderer renderer(context(), v, lone_voxel_tf(), settings(48, 48, 0.5), camera.projection);
    ASSERT_TRUE(renderer.variant().skip_empty);
    for (double step : {0.3, 1.7, 0.5}) {
        renderer.update(settings(48, 48, step));
        const Frame f = renderer.render(camera);
        render::RendererOptions off;
        off.empty_space_skipping = false;
        render::Renderer dense(context(), v, lone_voxel_tf(), settings(48, 48, step), camera.projection, off);
        EXPECT_TRUE(bit_equal(f, dense.render(camera))) << "step " << step;
    }
}

// Iso, MIP and MinIP walk cells; skipping jumps a brick that cannot change the ray in one step. The
// cells after the jump are the ones the walk would have reached, entered at the same face crossing,
// so the frames (and their AOVs) agree to float rounding.
struct ModeCase {
    const char* name;
    scene::RenderSettings settings;
};

std::vector<ModeCase> cell_walk_modes(double iso_a, double iso_b) {
    std::vector<ModeCase> cases;
    scene::RenderSettings iso = settings(80, 80, 0.5);
    iso.mode = scene::Mode::iso;
    iso.isosurfaces = {{iso_a, glm::dvec3(0.9, 0.7, 0.6), 0.4}, {iso_b, glm::dvec3(1, 1, 1), 1.0}};
    iso.aovs.depth = iso.aovs.normal = true;
    cases.push_back({"iso", iso});
    for (const auto mode : {scene::Mode::mip, scene::Mode::minip}) {
        scene::RenderSettings m = settings(80, 80, 0.5);
        m.mode = mode;
        m.aovs.value = true;
        cases.push_back({mode == scene::Mode::mip ? "mip" : "minip", m});
    }
    return cases;
}

// AOVs agree to 1e-4 relative or 1e-5 of `value_span` (the cubic's rounding reaches a few 1e-6 of the
// value range: MinIP of air finds -3e-4 instead of 0 on the head's 0-255 data, in some cells and not
// others, so skipping a cell can move it within that noise).
void expect_frames_agree(const Frame& a, const Frame& b, const std::string& what, double value_span) {
    double worst = 0.0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        for (int c = 0; c < 4; ++c) worst = std::max(worst, double(std::abs(a.rgba[i][c] - b.rgba[i][c])));
    EXPECT_LE(worst, 1e-5) << what;
    for (const auto& [name, plane] : a.aovs) {
        const auto& other = b.aovs.at(name);
        std::size_t differ = 0;
        for (std::size_t i = 0; i < plane.size(); ++i) {
            const float x = plane[i], y = other[i];
            const bool same = (std::isnan(x) && std::isnan(y)) || x == y ||
                              std::abs(x - y) <= std::max(1e-4 * std::abs(x), 1e-5 * value_span);
            if (!same && differ < 5)
                ADD_FAILURE() << what << ", AOV " << name << " pixel " << i << ": " << x << " vs " << y;
            differ += same ? 0 : 1;
        }
        EXPECT_EQ(differ, 0u) << what << ", AOV " << name;
    }
}

TEST_F(EmptySpace, IsoAndProjectionsOfTheHeadAgreeWithAndWithoutSkipping) {
    const volume::Volume head = volcast::testing::colin27_head();
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0}, {255, {1, 1, 1}, 1}};
    std::vector<scene::Camera> cameras(2);
    cameras[0].eye = {230, 470, 150};
    cameras[0].up = {0, 0, 1};
    cameras[0].fov_y_degrees = 36;
    cameras[1].projection = scene::Projection::orthographic;
    cameras[1].eye = {0, 0, 400};
    cameras[1].up = {0, 1, 0};
    cameras[1].ortho_height = 230;
    for (const ModeCase& m : cell_walk_modes(40, 110))
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            const Pair r = render_both(head, tf, m.settings, cameras[c]);
            ASSERT_TRUE(r.skipping) << m.name;
            expect_frames_agree(r.skipped, r.dense, std::string(m.name) + ", camera " + std::to_string(c), 255.0);
            // A projection passes only cells that cannot beat what it holds (from the bricks' floor on): the
            // image is the walk's without, bit for bit.
            if (m.settings.mode != scene::Mode::iso) {
                EXPECT_TRUE(bit_equal(r.skipped, r.dense)) << m.name << ", camera " << c;
            }
            if (m.settings.mode != scene::Mode::minip) {
                EXPECT_GT(max_alpha(r.dense), 0.3f) << m.name << ", camera " << c;
            }
        }
}

TEST_F(EmptySpace, IsoAndProjectionsOfLoneVoxelsAgreeWithAndWithoutSkipping) {
    const volume::Volume v = lone_voxels();
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0}, {1, {1, 1, 1}, 1}};
    std::vector<scene::Camera> cameras;
    for (const glm::dvec3 dir :
         {glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1), glm::dvec3(2, -1.5, 1)}) {
        scene::Camera ortho;
        ortho.projection = scene::Projection::orthographic;
        ortho.eye = -60.0 * glm::normalize(dir);
        ortho.up = dir.z != 0 && dir.x == 0 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
        ortho.ortho_height = 48;
        cameras.push_back(ortho);
    }
    for (const ModeCase& m : cell_walk_modes(0.2, 0.5))
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            const Pair r = render_both(v, tf, m.settings, cameras[c]);
            expect_frames_agree(r.skipped, r.dense, std::string(m.name) + ", camera " + std::to_string(c), 1.0);
            if (m.settings.mode != scene::Mode::iso) {
                EXPECT_TRUE(bit_equal(r.skipped, r.dense)) << m.name << ", camera " << c;
            }
            if (m.settings.mode != scene::Mode::minip) {
                EXPECT_GT(max_alpha(r.dense), 0.05f) << m.name << ", camera " << c << " sees the voxels";
            }
        }
}

// The kernels count the samples they take: every step of every chord when nothing is skipped or
// terminated (the host's count of the same chords), fewer with skipping, none for rays that miss.
TEST_F(EmptySpace, SamplesTakenCountWhatTheKernelDid) {
    const volume::Volume v = lone_voxels();
    const scene::Camera camera = oblique_camera();
    scene::RenderSettings s = settings(64, 64, 0.5);
    s.early_termination = 0.0;  // off: every step of every chord is taken
    scene::TransferFunction opaque_everywhere = lone_voxel_tf();
    opaque_everywhere.points[0].alpha = opaque_everywhere.points[1].alpha = 0.001;
    auto taken = [&](const scene::TransferFunction& tf, bool skip) {
        render::RendererOptions o;
        o.empty_space_skipping = skip;
        render::Renderer r(context(), v, tf, s, camera.projection, o);
        r.submit(camera);
        const std::uint64_t n = r.collect().samples_taken;
        return std::pair{n, bench::dense_sample_count(camera, s, v.extent(), r.step_world())};
    };
    const auto [all, chords] = taken(opaque_everywhere, true);
    EXPECT_GT(all, 10000u);
    // The kernel's steps (float) and the host's (double) may differ on a chord whose length is a whole
    // number of steps to rounding: a few in ten thousand.
    EXPECT_NEAR(double(all), double(chords), 1e-3 * double(chords));
    const auto [skipped, same_chords] = taken(lone_voxel_tf(), true);
    const auto [dense, unused] = taken(lone_voxel_tf(), false);
    EXPECT_EQ(dense, all) << "the same chords and steps, whatever the TF, without skipping";
    EXPECT_LT(skipped, dense / 2) << "most of this volume is empty";
    EXPECT_GT(skipped, 0u);
    (void)same_chords;
    (void)unused;
}

TEST_F(EmptySpace, ATransferFunctionWithoutTransparencyCompilesSkippingOut) {
    const volume::Volume v = lone_voxels();
    scene::TransferFunction tf = lone_voxel_tf();
    tf.points[0].alpha = tf.points[1].alpha = 0.01;
    const scene::Camera camera = oblique_camera();
    render::Renderer renderer(context(), v, tf, settings(16, 16, 0.5), camera.projection);
    EXPECT_FALSE(renderer.variant().skip_empty);
    EXPECT_EQ(renderer.occupied_fraction(), 1.0);
}

}  // namespace
