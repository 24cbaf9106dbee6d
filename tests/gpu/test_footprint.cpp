// The box footprint (render/march_params.h, box_footprint): only the workgroups that may see the box run
// the kernel, the others its miss-only variant. Both write what the kernel writes for a ray that misses,
// so frames, AOVs and error estimates must be bit for bit those of the full dispatch, for every mode and
// for cameras that put the box across each image edge, in a corner, off the image, behind the eye, or
// around the eye.
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "gpu_test.h"

using namespace volcast;
using volcast::testing::bit_equal;
using volcast::testing::GpuTest;

namespace {

struct Case {
    std::string name;
    scene::Camera camera;
};

scene::Camera looking(glm::dvec3 eye, glm::dvec3 target) {
    scene::Camera c;
    c.eye = eye;
    c.target = target;
    c.fov_y_degrees = 30.0;
    return c;
}

std::vector<Case> cases() {
    const glm::dvec3 eye{20.0, -150.0, 25.0};
    std::vector<Case> out = {
        {"centred", looking(eye, {0, 0, 0})},
        {"across the right edge", looking(eye, {-30, 0, 0})},
        {"across the left edge", looking(eye, {33, 0, 4})},
        {"across the top", looking(eye, {0, 0, -30})},
        {"in the bottom-left corner", looking(eye, {30, 0, 27})},
        {"off the image", looking(eye, {150, 0, 0})},
        {"behind the eye", looking(eye, 2.0 * eye)},
        {"around the eye", looking({3, 2, 1}, {10, 6, 4})},
        {"far and narrow", looking({0, -4e6, 1e5}, {0, 0, 0})},
    };
    out.back().camera.fov_y_degrees = 0.0004;
    scene::Camera ortho = looking({0, -150, 0}, {14, 0, 9});
    ortho.projection = scene::Projection::orthographic;
    ortho.ortho_height = 40.0;
    out.push_back({"orthographic, across two edges", ortho});
    return out;
}

bool planes_equal(const Frame& a, const Frame& b) {
    if (a.aovs.size() != b.aovs.size()) return false;
    for (const auto& [name, plane] : a.aovs) {
        const auto other = b.aovs.find(name);
        if (other == b.aovs.end() || other->second.size() != plane.size() ||
            std::memcmp(plane.data(), other->second.data(), plane.size() * sizeof(float)) != 0)
            return false;
    }
    return true;
}

void expect_same_with_footprint(const scene::RenderSettings& s, const scene::TransferFunction& tf) {
    // Not a multiple of the 8x8 workgroups, so partial groups sit at the image's edges.
    const volume::Volume v = volume::make_procedural(volume::ProceduralKind::blobs, {40, 36, 30}, {1.0, 1.2, 0.9});
    // One pair of renderers per projection (building a pipeline costs more than these frames).
    render::RendererOptions full;
    full.box_footprint = false;
    std::optional<render::Renderer> with[2], without[2];
    for (const Case& c : cases()) {
        SCOPED_TRACE(c.name);
        const int p = c.camera.projection == scene::Projection::orthographic ? 1 : 0;
        if (!with[p]) {
            with[p].emplace(GpuTest::context(), v, tf, s, c.camera.projection);
            without[p].emplace(GpuTest::context(), v, tf, s, c.camera.projection, full);
        }
        render::ErrorEstimate e_with, e_without;
        const Frame a = with[p]->render(c.camera, nullptr, &e_with);
        const Frame b = without[p]->render(c.camera, nullptr, &e_without);
        EXPECT_TRUE(bit_equal(a, b));
        EXPECT_TRUE(planes_equal(a, b));
        EXPECT_EQ(e_with.rms, e_without.rms);
        EXPECT_EQ(e_with.max, e_without.max);
        EXPECT_EQ(e_with.pixels, e_without.pixels);
    }
}

scene::RenderSettings settings(scene::Mode mode) {
    scene::RenderSettings s;
    s.width = 61;
    s.height = 45;
    s.step = 0.7;
    s.mode = mode;
    s.background = {0.1, 0.2, 0.3, 0.75};
    return s;
}

class Footprint : public GpuTest {};

TEST_F(Footprint, DvrWithAovsAndJitterIsTheFullDispatchBitForBit) {
    scene::RenderSettings s = settings(scene::Mode::dvr);
    s.aovs.depth = s.aovs.transmittance = true;
    s.jitter = scene::Jitter{7};
    expect_same_with_footprint(s, volcast::testing::blobs_tf());
}

TEST_F(Footprint, IsoWithNormalsIsTheFullDispatchBitForBit) {
    scene::RenderSettings s = settings(scene::Mode::iso);
    s.isosurfaces = {{0.5, std::nullopt, 1.0}};
    s.aovs.depth = s.aovs.normal = true;
    expect_same_with_footprint(s, volcast::testing::blobs_tf());
}

TEST_F(Footprint, ProjectionsAreTheFullDispatchBitForBit) {
    for (scene::Mode mode : {scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        SCOPED_TRACE(scene::to_string(mode));
        scene::RenderSettings s = settings(mode);
        s.aovs.value = true;
        expect_same_with_footprint(s, volcast::testing::blobs_tf());
    }
}

}  // namespace
