// A volume its file places off the origin and turned (Volume::centre, rotation): the renderer and the CPU
// reference see it through the camera, light and clip planes brought into the box's frame. Rendered from
// a world scene it must be the unplaced volume rendered from that scene brought into the box's frame by
// hand, R^T (x - centre), and the GPU's frame must match the reference's, lit and clipped, in DVR and iso.
#include <cmath>
#include <numbers>

#include <glm/matrix.hpp>

#include "gpu_test.h"
#include "reference_scene.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

// 25 degrees about (1, 2, 2) / 3, as a rotation matrix (columns: the box axes' world directions).
glm::dmat3 turn() {
    const glm::dvec3 k = glm::dvec3(1, 2, 2) / 3.0;
    const double a = 25.0 * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
    const glm::dmat3 cross(glm::dvec3(0, k.z, -k.y), glm::dvec3(-k.z, 0, k.x), glm::dvec3(k.y, -k.x, 0));
    return c * glm::dmat3(1.0) + s * cross + (1 - c) * glm::outerProduct(k, k);
}

scene::Scene world_scene(scene::Mode mode) {
    scene::Scene s;
    s.transfer_function = volcast::testing::blobs_tf();
    s.camera.eye = {70, -150, 90};
    s.camera.target = {12, -4, 21};
    s.camera.up = {0.2, 0, 1};
    s.camera.fov_y_degrees = 30;
    s.render.mode = mode;
    s.render.width = 48;
    s.render.height = 40;
    s.render.step = 0.25;
    s.render.shading = scene::Shading::phong;
    s.render.light = scene::Light{glm::normalize(glm::dvec3(0.3, -1, 0.6)), scene::LightSpace::world};
    s.render.clip_planes = {{{14, -3, 20}, glm::normalize(glm::dvec3(-1, 0.4, 0.2))}};
    if (mode == scene::Mode::iso) s.render.isosurfaces = {{0.5, std::nullopt, 1.0}};
    return s;
}

// The same scene seen from the box's frame.
scene::Scene in_box_frame(scene::Scene s, glm::dvec3 centre, const glm::dmat3& rotation) {
    const glm::dmat3 to_box = glm::transpose(rotation);
    s.camera.eye = to_box * (s.camera.eye - centre);
    s.camera.target = to_box * (s.camera.target - centre);
    s.camera.up = to_box * s.camera.up;
    s.render.light->direction = to_box * s.render.light->direction;
    for (auto& plane : s.render.clip_planes) plane = {to_box * (plane.point - centre), to_box * plane.normal};
    return s;
}

Frame gpu_frame(const volume::Volume& v, const scene::Scene& s) {
    return GpuTest::render(v, s.transfer_function, s.render, s.camera);
}

class Placement : public GpuTest {};

TEST_F(Placement, ATurnedMovedBoxIsTheSceneBroughtIntoItsFrame) {
    const volume::Volume plain = volume::make_procedural(volume::ProceduralKind::blobs, {40, 36, 30}, {1.0, 1.2, 0.9});
    volume::Volume placed = plain;
    placed.centre = {12, -4, 21};
    placed.rotation = turn();
    for (scene::Mode mode : {scene::Mode::dvr, scene::Mode::iso}) {
        SCOPED_TRACE(scene::to_string(mode));
        const scene::Scene world = world_scene(mode);
        const scene::Scene local = in_box_frame(world, placed.centre, placed.rotation);
        const Frame gpu = gpu_frame(placed, world);
        // The renderer's own transform against the one done here: float rounding of the parameters only.
        const auto same = volcast::testing::compare(gpu, gpu_frame(plain, local));
        EXPECT_LT(same.max_abs, 2e-4);
        // The reference's transform: its exact picture of the placed volume is the plain one's of the
        // scene in the box's frame, and the GPU's frame is that picture to its step's error.
        const Frame exact = reference::render_scene(world, placed);
        const auto reference_same = volcast::testing::compare(exact, reference::render_scene(local, plain));
        EXPECT_LT(reference_same.max_abs, 1e-9);
        const auto error = volcast::testing::compare(gpu, exact);
        EXPECT_LT(error.rmse, 2e-4);
        // And none of it is the world scene on the unplaced volume: the placement shows.
        EXPECT_GT(volcast::testing::compare(gpu_frame(plain, world), exact).max_abs, 0.05);
    }
}

}  // namespace
