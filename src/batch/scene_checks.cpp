#include "batch/scene_checks.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vector_relational.hpp>

#include "core/log.h"
#include "render/classification.h"
#include "render/march_params.h"
#include "scene/camera_path.h"
#include "scene/framing.h"
#include "scene/parse.h"
#include "scene/presets.h"

namespace volcast::batch {

namespace {

// The box rays can see: the volume's, within the crop when there is one that overlaps it.
scene::Box visible_box(const scene::Scene& scene, const volume::Volume& volume) {
    // The world's axis-aligned box around the volume's, which its file's frame may turn.
    glm::dvec3 half(0.0);
    for (int a = 0; a < 3; ++a) half += glm::abs(volume.rotation[a]) * (0.5 * volume.extent()[a]);
    scene::Box box{volume.centre - half, volume.centre + half};
    if (const auto& crop = scene.render.crop) {
        const scene::Box cropped{glm::max(box.min, crop->min), glm::min(box.max, crop->max)};
        if (glm::all(glm::lessThan(cropped.min, cropped.max))) return cropped;
    }
    return box;
}

// The largest alpha of the TF over [lo, hi]: piecewise linear, so at the ends or at a point between (both
// sides of a step: the lower one as the limit from below).
double peak_alpha(const scene::TransferFunction& tf, double lo, double hi) {
    double peak = std::max(render::evaluate_transfer_function(tf, lo).a, render::evaluate_transfer_function(tf, hi).a);
    for (const auto& p : tf.points)
        if (p.value >= lo && p.value <= hi) peak = std::max(peak, p.alpha);
    return peak;
}

// False only when no ray of the camera can meet the box: the pixels that may see it (the renderer's own
// footprint of it) are none.
bool box_may_show(const scene::Camera& camera, const scene::Box& box, std::uint32_t width, std::uint32_t height) {
    return !render::box_footprint(camera, width, height, box.min, box.max).empty();
}

}  // namespace

void resolve_for_volume(scene::Scene& scene, const volume::Volume& volume) {
    if (scene.render.crop && volume.rotation != glm::dmat3(1.0))
        throw scene::scene_error(scene, "/render/crop",
                                 "the volume's file places it turned (an oblique frame), and a crop box is "
                                 "axis-aligned in the world: cut it with clip_planes instead, or set "
                                 "\"placement\": \"centred\"");
    const glm::dvec3 spacing = volume.spacing;
    if (scene.transfer_function.preset)
        scene::resolve_preset(scene.transfer_function, volume.min_value, volume.max_value,
                              std::min({spacing.x, spacing.y, spacing.z}));
    if (scene.camera.frame) {
        scene.camera = scene::frame_camera(scene.camera, visible_box(scene, volume),
                                           double(scene.render.width) / double(scene.render.height));
        scene::check_camera_path(scene);
        const auto& c = scene.camera;
        char line[320];
        std::snprintf(line, sizeof line,
                      "camera framed: eye [%.17g, %.17g, %.17g], target [%.17g, %.17g, %.17g], "
                      "up [%.17g, %.17g, %.17g]",
                      c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.up.x, c.up.y, c.up.z);
        std::string text = line;
        if (c.projection == scene::Projection::orthographic) {
            std::snprintf(line, sizeof line, ", ortho_height %.17g", c.ortho_height);
            text += line;
        }
        log::detail(text);
    }
}

void warn_if_nothing_shows(const scene::Scene& scene, const volume::Volume& volume,
                           std::span<const std::int64_t> frames) {
    const double lo = volume.min_value, hi = volume.max_value;
    const auto& tf = scene.transfer_function;
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (scene.render.mode == scene::Mode::dvr) {
        if (!tf.points.empty() && !(peak_alpha(tf, lo, hi) > 0))
            log::warn("the transfer function is transparent over all of the volume's values " + range +
                      ": the image will be background only");
        if (!tf.shapes.empty() && std::none_of(tf.shapes.begin(), tf.shapes.end(), [&](const scene::TransferShape& s) {
                const double a = s.kind == scene::ShapeKind::box ? s.value[0] : s.value[0] - 6 * s.value[1];
                const double b = s.kind == scene::ShapeKind::box ? s.value[1] : s.value[0] + 6 * s.value[1];
                return s.alpha > 0 && b >= lo && a <= hi;
            }))
            log::warn("no shape of the 2-D transfer function meets the volume's values " + range +
                      ": the image will be background only");
    }
    if (scene.render.mode == scene::Mode::iso &&
        std::none_of(scene.render.isosurfaces.begin(), scene.render.isosurfaces.end(),
                     [&](const scene::IsoSurface& s) { return s.value >= lo && s.value <= hi; }))
        log::warn("no isovalue lies within the volume's values " + range + ": the image will be background only");

    const scene::Box box = visible_box(scene, volume);
    std::vector<std::int64_t> unseen;
    for (const std::int64_t f : frames)
        if (!box_may_show(scene::camera_at(scene, f), box, scene.render.width, scene.render.height))
            unseen.push_back(f);
    if (unseen.empty()) return;
    if (unseen.size() == frames.size()) {
        log::warn(std::string("the volume lies outside the view") + (frames.size() > 1 ? " of every frame" : "") +
                  ": no ray meets its box (check camera.eye and camera.target, or use \"frame\": \"auto\")");
        return;
    }
    std::string list;
    for (std::size_t i = 0; i < std::min<std::size_t>(unseen.size(), 8); ++i)
        list += (i ? ", " : "") + std::to_string(unseen[i]);
    if (unseen.size() > 8) list += ", ...";
    log::warn("the volume lies outside the view in " + std::to_string(unseen.size()) + " of " +
              std::to_string(frames.size()) + " frames (" + list + ")");
}

}  // namespace volcast::batch
