#include "scene/camera_path.h"

#include <cmath>
#include <string>
#include <numbers>

#include <glm/geometric.hpp>

#include "core/error.h"

namespace volcast::scene {
namespace {

// Rodrigues' rotation of v by `angle` radians about the unit axis k.
glm::dvec3 rotate(glm::dvec3 v, glm::dvec3 k, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return v * c + glm::cross(k, v) * s + k * glm::dot(k, v) * (1.0 - c);
}

}  // namespace

std::int64_t frame_count(const Scene& scene) { return scene.animation ? scene.animation->frames : 1; }

Camera camera_at(const Scene& scene, std::int64_t frame) {
    Camera camera = scene.camera;
    if (!scene.animation || !scene.animation->orbit) return camera;
    const Orbit& orbit = *scene.animation->orbit;
    const glm::dvec3 axis = glm::normalize(orbit.axis);
    const double angle = orbit.degrees * std::numbers::pi / 180.0 * double(frame) / double(scene.animation->frames);
    camera.eye = scene.camera.target + rotate(scene.camera.eye - scene.camera.target, axis, angle);
    camera.up = rotate(scene.camera.up, axis, angle);
    return camera;
}

void check_camera_path(const Scene& scene) {
    for (std::int64_t f = 0; f < frame_count(scene); ++f) {
        const Camera c = camera_at(scene, f);
        const glm::dvec3 view = glm::normalize(c.target - c.eye);
        if (glm::length(glm::cross(view, glm::normalize(c.up))) < 1e-6)
            throw InputError(scene.source.string() + ": /animation: at frame " + std::to_string(f) +
                             " the camera's up is parallel to its view direction");
    }
}

}  // namespace volcast::scene
