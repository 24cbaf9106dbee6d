#include "reference_scene.h"

#include <optional>
#include <utility>
#include <vector>

#include <glm/matrix.hpp>

#include "reference.h"
#include "render/classification.h"

namespace volcast::reference {

Frame render_scene(const scene::Scene& scene, const volume::Volume& volume) {
    const auto& s = scene.render;
    Field field(volume);
    // The reference's box is centred on the origin along its own axes: a volume its file places elsewhere,
    // or turned (Volume::centre, rotation), is seen by the camera, lit by a world light and cut by the crop
    // box and planes brought into its frame (points to R^T (x - centre), directions to R^T d).
    const glm::dmat3 to_box = glm::transpose(volume.rotation);
    auto point = [&](glm::dvec3 x) { return to_box * (x - volume.centre); };
    scene::Camera camera = scene.camera;
    camera.eye = point(camera.eye);
    camera.target = point(camera.target);
    camera.up = to_box * camera.up;
    Clipping clipping = clipping_of(s);
    if (clipping.crop) clipping.crop = std::pair{point(clipping.crop->first), point(clipping.crop->second)};
    for (auto& plane : clipping.planes) plane = {point(plane.first), to_box * plane.second};
    field.set_clipping(clipping);
    auto light_to_box = [&](Shading& shading) {
        if (shading.light && !shading.light->camera_space) shading.light->direction = to_box * shading.light->direction;
    };
    Shading shading = shading_of(s);
    light_to_box(shading);
    switch (s.mode) {
        case scene::Mode::dvr: {
            std::optional<DvrLighting> lighting;
            if (s.shading == scene::Shading::phong) {
                lighting = lighting_of(s, scene.transfer_function, volume.spacing);
                light_to_box(lighting->shading);
            }
            return render_dvr(camera, scene.transfer_function, s, field, {}, lighting);
        }
        case scene::Mode::mip:
        case scene::Mode::minip:
        case scene::Mode::average: {
            const auto mode = s.mode == scene::Mode::mip     ? ProjectionMode::maximum
                              : s.mode == scene::Mode::minip ? ProjectionMode::minimum
                                                             : ProjectionMode::average;
            std::optional<ValueRange> range;
            if (s.value_range) range = ValueRange{s.value_range->x, s.value_range->y};
            return render_projection(camera, scene.transfer_function, s, field, mode, range);
        }
        case scene::Mode::iso: {
            std::vector<IsoSurface> surfaces;
            for (const auto& iso : s.isosurfaces)
                surfaces.push_back(
                    {iso.value,
                     iso.color ? *iso.color
                               : glm::dvec3(render::evaluate_transfer_function(scene.transfer_function, iso.value)),
                     iso.opacity});
            return render_iso(camera, s, field, surfaces, shading).frame;
        }
    }
    return {};
}

}  // namespace volcast::reference
