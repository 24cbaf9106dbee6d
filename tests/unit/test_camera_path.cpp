#include <gtest/gtest.h>

#include <cmath>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "scene/camera_path.h"

using namespace volcast;

namespace {
scene::Scene orbiting(std::int64_t frames, double degrees, glm::dvec3 axis = {0, 0, 1}) {
    scene::Scene s;
    s.camera.eye = {50, -80, 30};
    s.camera.target = {5, 2, -1};
    s.camera.up = {0, 0, 1};
    s.animation = scene::Animation{frames, scene::Orbit{axis, degrees}};
    return s;
}
}  // namespace

TEST(CameraPath, OrbitFramesAreEvenlySpacedAroundTheTarget) {
    const auto s = orbiting(36, 360);
    ASSERT_EQ(scene::frame_count(s), 36);
    const auto first = scene::camera_at(s, 0);
    EXPECT_EQ(first.eye, s.camera.eye);
    const double radius = glm::length(s.camera.eye - s.camera.target);
    double previous_angle = -1;
    for (std::int64_t f = 1; f < 36; ++f) {
        const auto a = scene::camera_at(s, f - 1), b = scene::camera_at(s, f);
        EXPECT_NEAR(glm::length(b.eye - b.target), radius, 1e-9);
        EXPECT_EQ(b.target, s.camera.target);
        // The angle about the axis (z): between the eye offsets projected onto the xy plane.
        const glm::dvec3 pa = a.eye - a.target, pb = b.eye - b.target;
        const double angle = std::atan2(pa.x * pb.y - pa.y * pb.x, pa.x * pb.x + pa.y * pb.y);
        if (previous_angle >= 0) EXPECT_NEAR(angle, previous_angle, 1e-9) << "frame " << f;
        previous_angle = angle;
        EXPECT_NEAR(b.eye.z, s.camera.eye.z, 1e-9) << "rotation about z keeps the height";
    }
    EXPECT_NEAR(previous_angle, 10.0 * std::acos(-1.0) / 180.0, 1e-9) << "360 degrees over 36 frames";
    // Frame 35 is 10 degrees short of frame 0: a 360-degree orbit does not repeat its first frame.
    const glm::dvec3 pl = scene::camera_at(s, 35).eye - s.camera.target, p0 = first.eye - s.camera.target;
    EXPECT_NEAR(std::atan2(pl.x * p0.y - pl.y * p0.x, pl.x * p0.x + pl.y * p0.y), 10.0 * std::acos(-1.0) / 180.0, 1e-9);
}

TEST(CameraPath, NoAnimationIsOneFrameOfTheSceneCamera) {
    scene::Scene s;
    s.camera.eye = {1, 2, 3};
    EXPECT_EQ(scene::frame_count(s), 1);
    EXPECT_EQ(scene::camera_at(s, 0).eye, s.camera.eye);
    EXPECT_NO_THROW(scene::check_camera_path(s));
}

TEST(CameraPath, ADegenerateFrameIsNamed) {
    // An orbit turns up with the eye, so it keeps frame 0's geometry; a degenerate frame 0 (which the
    // parser already refuses) is still reported by frame.
    auto s = orbiting(4, 90);
    EXPECT_NO_THROW(scene::check_camera_path(s));
    s.camera.up = s.camera.target - s.camera.eye;
    try {
        scene::check_camera_path(s);
        FAIL() << "expected a degenerate frame";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("at frame 0"), std::string::npos) << e.what();
    }
}
