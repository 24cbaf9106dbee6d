#include "scene/camera_path.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "core/error.h"

namespace volcast::scene {
namespace {

// Rodrigues' rotation of v by `angle` radians about the unit axis k.
glm::dvec3 rotate(glm::dvec3 v, glm::dvec3 k, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return v * c + glm::cross(k, v) * s + k * glm::dot(k, v) * (1.0 - c);
}

// The camera's orientation: columns right, true up, -forward.
glm::dquat orientation(const Camera& c) {
    const glm::dvec3 f = glm::normalize(c.target - c.eye);
    const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
    const glm::dvec3 u = glm::cross(r, f);
    return glm::normalize(glm::quat_cast(glm::dmat3(r, u, -f)));
}

// Centripetal Catmull-Rom (alpha = 1/2) through p1 -> p2 at u in [0, 1], with neighbours p0 and p3:
// it passes through every point and, unlike the uniform kind, neither cusps nor overshoots where
// points bunch up. Coincident points fall back to a straight line.
glm::dvec3 centripetal(glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2, glm::dvec3 p3, double u) {
    auto knot = [](glm::dvec3 a, glm::dvec3 b) { return std::sqrt(glm::length(b - a)); };
    const double t0 = 0.0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    // Knots closer than this (square roots of distances, so points within 1e-24 world units) would divide
    // by next to nothing below: such points count as one.
    constexpr double kCoincident = 1e-12;
    if (!(t1 - t0 > kCoincident) || !(t2 - t1 > kCoincident) || !(t3 - t2 > kCoincident)) return glm::mix(p1, p2, u);
    const double t = t1 + u * (t2 - t1);
    // Barry and Goldman's pyramid.
    const glm::dvec3 a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1;
    const glm::dvec3 a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2;
    const glm::dvec3 a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3;
    const glm::dvec3 b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2;
    const glm::dvec3 b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3;
    return (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2;
}

struct Segment {
    std::size_t k = 0;  // keyframes k and k + 1
    double u = 0.0;     // position between them
};

Segment segment_of(const std::vector<Keyframe>& keys, std::int64_t frame) {
    if (keys.size() == 1 || frame <= keys.front().frame) return {0, 0.0};
    if (frame >= keys.back().frame) return {keys.size() - 2, 1.0};
    std::size_t k = 0;
    while (keys[k + 1].frame < frame) ++k;
    return {k, double(frame - keys[k].frame) / double(keys[k + 1].frame - keys[k].frame)};
}

// interpolation "orbit": the eye moves about the (linearly) interpolated target in spherical coordinates
// about `pole` (the first keyframe's up): the azimuth the shorter way round, elevation and distance linearly,
// so that a path from the front to the side keeps its distance instead of cutting the corner.
glm::dvec3 orbit_eye(const Camera& c1, const Camera& c2, glm::dvec3 target, double u) {
    const glm::dvec3 pole = glm::normalize(c1.up);
    // Two axes across the pole, from whichever world axis is least parallel to it.
    const glm::dvec3 seed = std::abs(pole.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 a = glm::normalize(glm::cross(pole, seed)), b = glm::cross(pole, a);
    struct Spherical {
        double radius, azimuth, elevation;
        bool on_pole;
    };
    auto spherical = [&](glm::dvec3 offset) {
        const double radius = glm::length(offset);
        const glm::dvec3 d = offset / radius;
        const double x = glm::dot(d, a), y = glm::dot(d, b);
        return Spherical{radius, std::atan2(y, x), std::asin(std::clamp(glm::dot(d, pole), -1.0, 1.0)),
                         std::hypot(x, y) < 1e-9};
    };
    Spherical s1 = spherical(c1.eye - c1.target), s2 = spherical(c2.eye - c2.target);
    if (s1.on_pole) s1.azimuth = s2.azimuth;  // straight above: any azimuth; take the other end's
    if (s2.on_pole) s2.azimuth = s1.azimuth;
    double turn = s2.azimuth - s1.azimuth;
    if (turn > std::numbers::pi) turn -= 2 * std::numbers::pi;
    if (turn < -std::numbers::pi) turn += 2 * std::numbers::pi;
    const double azimuth = s1.azimuth + u * turn, elevation = glm::mix(s1.elevation, s2.elevation, u);
    const double radius = glm::mix(s1.radius, s2.radius, u);
    const glm::dvec3 d =
        std::cos(elevation) * (std::cos(azimuth) * a + std::sin(azimuth) * b) + std::sin(elevation) * pole;
    return target + radius * d;
}

Camera interpolate(const Animation& a, std::int64_t frame) {
    const auto& keys = a.keyframes;
    if (keys.size() == 1) return keys.front().camera;
    const Segment s = segment_of(keys, frame);
    const Camera& c1 = keys[s.k].camera;
    const Camera& c2 = keys[s.k + 1].camera;
    Camera out = c1;
    if (a.interpolation == Interpolation::linear) {
        out.eye = glm::mix(c1.eye, c2.eye, s.u);
        out.target = glm::mix(c1.target, c2.target, s.u);
    } else if (a.interpolation == Interpolation::orbit) {
        out.target = glm::mix(c1.target, c2.target, s.u);
        out.eye = orbit_eye(c1, c2, out.target, s.u);
    } else {
        // Phantom end points mirror the neighbour, so the first and last segments have a tangent.
        auto point = [&](std::ptrdiff_t i, auto member) {
            if (i < 0) return 2.0 * (keys[0].camera.*member) - (keys[1].camera.*member);
            if (std::size_t(i) >= keys.size()) {
                const std::size_t n = keys.size();
                return 2.0 * (keys[n - 1].camera.*member) - (keys[n - 2].camera.*member);
            }
            return keys[std::size_t(i)].camera.*member;
        };
        const auto k = std::ptrdiff_t(s.k);
        out.eye = centripetal(point(k - 1, &Camera::eye), c1.eye, c2.eye, point(k + 2, &Camera::eye), s.u);
        out.target =
            centripetal(point(k - 1, &Camera::target), c1.target, c2.target, point(k + 2, &Camera::target), s.u);
    }
    // Orientation: shortest-path slerp (glm negates one quaternion when their dot is negative, so q and
    // -q give the same rotation, and near-equal ones fall back to a normalized lerp: never NaN). Only
    // its up survives: the view direction comes from eye and target.
    const glm::dquat q = glm::slerp(orientation(c1), orientation(c2), s.u);
    out.up = glm::normalize(q * glm::dvec3(0.0, 1.0, 0.0));
    out.fov_y_degrees = glm::mix(c1.fov_y_degrees, c2.fov_y_degrees, s.u);
    out.ortho_height = glm::mix(c1.ortho_height, c2.ortho_height, s.u);
    return out;
}

template <typename Value>
double setting_at(const Animation& a, std::int64_t frame, double fallback, Value value) {
    const auto& keys = a.keyframes;
    if (keys.empty()) return fallback;
    if (keys.size() == 1) return value(keys.front()).value_or(fallback);
    const Segment s = segment_of(keys, frame);
    return glm::mix(value(keys[s.k]).value_or(fallback), value(keys[s.k + 1]).value_or(fallback), s.u);
}

}  // namespace

std::int64_t frame_count(const Scene& scene) { return scene.animation ? scene.animation->frames : 1; }

Camera camera_at(const Scene& scene, std::int64_t frame) {
    if (!scene.animation) return scene.camera;
    Camera camera = scene.animation->keyframes.empty() ? scene.camera : interpolate(*scene.animation, frame);
    if (!scene.animation->orbit) return camera;
    const Orbit& orbit = *scene.animation->orbit;
    const glm::dvec3 axis = glm::normalize(orbit.axis);
    const double angle = orbit.degrees * std::numbers::pi / 180.0 * double(frame) / double(scene.animation->frames);
    camera.eye = camera.target + rotate(camera.eye - camera.target, axis, angle);
    camera.up = rotate(camera.up, axis, angle);
    return camera;
}

RenderSettings settings_at(const Scene& scene, std::int64_t frame) {
    RenderSettings out = scene.render;
    if (!scene.animation) return out;
    out.step = setting_at(*scene.animation, frame, scene.render.step, [](const Keyframe& k) { return k.step; });
    if (!out.isosurfaces.empty())
        out.isosurfaces[0].value = setting_at(*scene.animation, frame, scene.render.isosurfaces[0].value,
                                              [](const Keyframe& k) { return k.isovalue; });
    return out;
}

void check_camera_path(const Scene& scene) {
    for (std::int64_t f = 0; f < frame_count(scene); ++f) {
        const Camera c = camera_at(scene, f);
        const glm::dvec3 view = c.target - c.eye;
        if (!(glm::length(view) > 0.0) ||
            !(glm::length(glm::cross(glm::normalize(view), glm::normalize(c.up))) >= 1e-6))
            throw SceneError(scene.source.string(), "/animation",
                             "at frame " + std::to_string(f) +
                                 " the camera's up is parallel to its view direction (or the eye meets the target)");
    }
}

}  // namespace volcast::scene
