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
        if (previous_angle >= 0) {
            EXPECT_NEAR(angle, previous_angle, 1e-9) << "frame " << f;
        }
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

namespace {
scene::Camera cam(glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up = {0, 0, 1}, double fov = 36) {
    scene::Camera c;
    c.eye = eye;
    c.target = target;
    c.up = up;
    c.fov_y_degrees = fov;
    return c;
}
bool finite(const scene::Camera& c) {
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(c.eye[i]) || !std::isfinite(c.target[i]) || !std::isfinite(c.up[i])) return false;
    return std::isfinite(c.fov_y_degrees);
}
}  // namespace

TEST(CameraPath, OrbitInterpolationKeepsTheDistanceAndTurnsTheShorterWay) {
    // The path: from the front to the side and up a little, about the origin.
    scene::Scene s;
    s.camera = cam({0, 450, 0}, {0, 0, 0});
    s.animation = scene::Animation{};
    s.animation->frames = 11;
    s.animation->interpolation = scene::Interpolation::orbit;
    s.animation->keyframes = {{0, cam({0, 450, 0}, {0, 0, 0}), {}, {}}, {10, cam({450, 0, 100}, {0, 0, 0}), {}, {}}};
    const double r0 = 450, r1 = std::sqrt(450.0 * 450 + 100 * 100);
    double previous_azimuth = std::atan2(450.0, 0.0);
    for (std::int64_t f = 0; f <= 10; ++f) {
        const auto c = scene::camera_at(s, f);
        EXPECT_NEAR(glm::length(c.eye), r0 + (r1 - r0) * double(f) / 10, 1e-9) << "frame " << f << ": no zoom in";
        const double azimuth = std::atan2(c.eye.y, c.eye.x);
        EXPECT_LE(azimuth, previous_azimuth + 1e-12) << "the shorter way: from +y toward +x";
        previous_azimuth = azimuth;
        EXPECT_NEAR(std::asin(c.eye.z / glm::length(c.eye)), std::asin(100 / r1) * double(f) / 10, 1e-9);
    }
    // The middle frame of the linear path, for contrast, comes in to 0.71 of the distance.
    s.animation->interpolation = scene::Interpolation::linear;
    EXPECT_LT(glm::length(scene::camera_at(s, 5).eye), 0.75 * r0);
}

TEST(CameraPath, KeyframesArePassedThroughExactly) {
    for (auto interpolation :
         {scene::Interpolation::smooth, scene::Interpolation::linear, scene::Interpolation::orbit}) {
        scene::Scene s;
        s.camera = cam({100, 0, 0}, {0, 0, 0});
        s.animation = scene::Animation{};
        s.animation->frames = 61;
        s.animation->interpolation = interpolation;
        s.animation->keyframes = {{0, cam({100, 0, 0}, {0, 0, 0}, {0, 0, 1}, 30), {}, 0.5},
                                  {20, cam({0, 100, 20}, {5, 0, 0}, {0, 0, 1}, 40), {}, 1.0},
                                  {45, cam({-80, 10, 0}, {0, 5, 0}, {0, 0.2, 1}, 50), {}, {}},
                                  {60, cam({0, -90, -10}, {0, 0, 0}, {0, 0, 1}, 36), {}, 0.25}};
        for (const auto& k : s.animation->keyframes) {
            const auto c = scene::camera_at(s, k.frame);
            EXPECT_NEAR(glm::length(c.eye - k.camera.eye), 0.0, 1e-9) << "frame " << k.frame;
            EXPECT_NEAR(glm::length(c.target - k.camera.target), 0.0, 1e-9);
            EXPECT_NEAR(c.fov_y_degrees, k.camera.fov_y_degrees, 1e-12);
            // The same orientation: up lies in the keyframe's (true_up, forward) plane, facing the same way.
            const glm::dvec3 f = glm::normalize(k.camera.target - k.camera.eye);
            const glm::dvec3 r = glm::normalize(glm::cross(f, k.camera.up));
            EXPECT_NEAR(glm::dot(c.up, r), 0.0, 1e-9);
            EXPECT_GT(glm::dot(c.up, k.camera.up), 0.0);
        }
        // Numeric settings follow linearly; a keyframe without a step takes the scene's (0.5 by default).
        EXPECT_NEAR(scene::settings_at(s, 10).step, 0.75, 1e-12);
        EXPECT_NEAR(scene::settings_at(s, 45).step, 0.5, 1e-12);
        for (std::int64_t f = 0; f < 61; ++f) EXPECT_TRUE(finite(scene::camera_at(s, f))) << f;
        EXPECT_NO_THROW(scene::check_camera_path(s));
    }
}

TEST(CameraPath, OneKeyframeAndOneFrameAndAntipodalOrientationsStayFinite) {
    scene::Scene s;
    s.camera = cam({0, 0, 50}, {0, 0, 0}, {0, 1, 0});
    s.animation = scene::Animation{};
    s.animation->frames = 1;
    s.animation->keyframes = {{0, s.camera, {}, {}}};
    EXPECT_TRUE(finite(scene::camera_at(s, 0)));
    // Two keyframes a half turn apart about the view (roll by 180 degrees): their quaternions sit at w = 0,
    // where q and -q are one rounding apart. Every frame between them must stay finite.
    s.animation->frames = 11;
    s.animation->keyframes = {{0, cam({0, 0, 50}, {0, 0, 0}, {0, 1, 0}), {}, {}},
                              {10, cam({0, 0, 50}, {0, 0, 0}, {0, -1, 1e-12}), {}, {}}};
    for (std::int64_t f = 0; f <= 10; ++f) {
        const auto c = scene::camera_at(s, f);
        EXPECT_TRUE(finite(c)) << f;
        EXPECT_NEAR(glm::length(c.up), 1.0, 1e-9);
    }
    // The very same orientation twice, once from a camera whose basis rounds to -q.
    s.animation->keyframes = {{0, cam({0, 0, 50}, {0, 0, 0}, {-1, 0, 0}), {}, {}},
                              {10, cam({0, 0, 50}, {0, 0, 0}, {-1, 1e-15, 0}), {}, {}}};
    for (std::int64_t f = 0; f <= 10; ++f) {
        const auto c = scene::camera_at(s, f);
        EXPECT_TRUE(finite(c)) << f;
        EXPECT_NEAR(c.up.x, -1.0, 1e-6) << "no flip between equal orientations, frame " << f;
    }
}
