#pragma once
// Automatic framing (camera.frame = "auto"): the camera that shows a whole box, from a named view or a
// given direction, for a perspective or orthographic projection and any aspect ratio. Pure geometry: it
// knows boxes, not volumes; batch hands it the volume's box once the volume is loaded.
#include <optional>
#include <string_view>

#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace volcast::scene {

// The direction of a named view: where the eye sits as seen from the box's centre, and the image's up.
// The axes are the volume's world axes read as RAS (x toward the right, y anterior, z superior): front
// looks at the face (from +y), left from the subject's left (-x), top down from +z with anterior up.
struct ViewDirection {
    glm::dvec3 toward_eye{0.0};  // unit length
    glm::dvec3 up{0.0, 0.0, 1.0};
};
ViewDirection view_direction(View view);
std::optional<View> view_named(std::string_view name);
constexpr const char* kViewNames = "\"front\", \"back\", \"left\", \"right\", \"top\", \"bottom\", \"iso\"";

struct Box {
    glm::dvec3 min{0.0}, max{0.0};
};

// The camera `request` asks for, its frame resolved against `box`: the target the box's centre, the
// eye along the view (the named one, else the request's eye - target), as near as lets every corner of
// the box project inside the image shrunk by `margin` on each side (perspective: the fov kept, the
// distance fitted; orthographic: ortho_height fitted, the eye a box diagonal outside). `aspect` = W/H.
// A request without a frame is returned as it is.
Camera frame_camera(const Camera& request, const Box& box, double aspect);

}  // namespace volcast::scene
