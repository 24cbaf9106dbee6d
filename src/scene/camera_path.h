#pragma once
// The camera of each frame of a scene's animation. Pure geometry in double precision.
#include <cstdint>

#include "scene/scene.h"

namespace volcast::scene {

// Frame `frame` (0-based) of the scene; the scene's own camera when it has no animation. Keyframes:
// eye and target on centripetal Catmull-Rom splines (or lines), orientation by shortest-path slerp,
// fov_y and ortho_height linear; before the first and after the last keyframe the camera holds. An
// orbit turns the result about its axis through the target.
Camera camera_at(const Scene& scene, std::int64_t frame);

// The render settings of frame `frame`: step and the first isovalue follow the keyframes linearly.
RenderSettings settings_at(const Scene& scene, std::int64_t frame);

// How many frames the scene has (1 without an animation).
std::int64_t frame_count(const Scene& scene);

// Throws InputError naming the first frame whose camera is degenerate (up parallel to the view).
void check_camera_path(const Scene& scene);

}  // namespace volcast::scene
