#include "scene/framing.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

namespace volcast::scene {

ViewDirection view_direction(View view) {
    const glm::dvec3 superior{0.0, 0.0, 1.0}, anterior{0.0, 1.0, 0.0};
    switch (view) {
        case View::front:
            return {anterior, superior};
        case View::back:
            return {-anterior, superior};
        case View::left:
            return {{-1.0, 0.0, 0.0}, superior};
        case View::right:
            return {{1.0, 0.0, 0.0}, superior};
        case View::top:
            return {superior, anterior};
        case View::bottom:
            return {-superior, anterior};
        case View::iso:
            // From the front, the right and above at once, the cube's diagonal: every axis foreshortened alike.
            return {glm::normalize(glm::dvec3(1.0, 1.0, 1.0)), superior};
    }
    return {anterior, superior};
}

std::optional<View> view_named(std::string_view name) {
    for (int v = 0; v <= int(View::iso); ++v)
        if (name == to_string(View(v))) return View(v);
    return std::nullopt;
}

Camera frame_camera(const Camera& request, const Box& box, double aspect) {
    if (!request.frame) return request;
    const AutoFrame& frame = *request.frame;
    Camera out = request;
    glm::dvec3 toward_eye = glm::normalize(request.eye - request.target);
    if (frame.view) {
        const ViewDirection direction = view_direction(*frame.view);
        toward_eye = direction.toward_eye;
        if (!frame.up_given) out.up = direction.up;
    }
    const glm::dvec3 centre = 0.5 * (box.min + box.max);
    // The camera basis of the contract (docs/scene-format.md), with the view direction known before the eye.
    const glm::dvec3 forward = -toward_eye;
    const glm::dvec3 right = glm::normalize(glm::cross(forward, out.up));
    const glm::dvec3 true_up = glm::cross(right, forward);
    const double keep = 1.0 - frame.margin;

    // Each corner in the camera's frame about the centre: across (x, y) and toward the eye (z).
    double most_x = 0.0, most_y = 0.0, nearest_z = -INFINITY, fit_distance = 0.0;
    const double half_fov = request.fov_y_degrees * std::numbers::pi / 360.0;
    const double tan_y = std::tan(half_fov) * keep, tan_x = std::tan(half_fov) * aspect * keep;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 p{(corner & 1) ? box.max.x : box.min.x, (corner & 2) ? box.max.y : box.min.y,
                           (corner & 4) ? box.max.z : box.min.z};
        const glm::dvec3 d = p - centre;
        const double x = std::abs(glm::dot(d, right)), y = std::abs(glm::dot(d, true_up));
        const double z = glm::dot(d, toward_eye);
        most_x = std::max(most_x, x);
        most_y = std::max(most_y, y);
        nearest_z = std::max(nearest_z, z);
        // Perspective: the corner at depth (distance - z) projects inside when x <= tan_x * depth, and
        // likewise for y.
        fit_distance = std::max(fit_distance, z + std::max(x / tan_x, y / tan_y));
    }
    const double diagonal = glm::length(box.max - box.min);
    out.target = centre;
    if (request.projection == Projection::perspective) {
        // The eye stays outside the box even for a box seen edge-on (a corner on the axis of view).
        out.eye = centre + toward_eye * std::max(fit_distance, nearest_z + 1e-3 * diagonal);
    } else {
        out.ortho_height = 2.0 * std::max(most_y, most_x / aspect) / keep;
        out.eye = centre + toward_eye * (nearest_z + diagonal);
    }
    return out;
}

}  // namespace volcast::scene
