#include "reference_scene.h"

#include <optional>
#include <vector>

#include "reference.h"
#include "render/classification.h"

namespace volcast::reference {

Frame render_scene(const scene::Scene& scene, const volume::Volume& volume) {
    const auto& s = scene.render;
    Field field(volume);
    // The reference's box is centred on the origin: a volume its file places elsewhere (Volume::centre) is
    // seen by the camera, and cut by the crop box and planes, moved by the opposite.
    const glm::dvec3 centre = volume.centre;
    scene::Camera camera = scene.camera;
    camera.eye -= centre;
    camera.target -= centre;
    Clipping clipping = clipping_of(s);
    if (clipping.crop) clipping.crop = std::pair{clipping.crop->first - centre, clipping.crop->second - centre};
    for (auto& plane : clipping.planes) plane.first -= centre;
    field.set_clipping(clipping);
    const Shading shading = shading_of(s);
    switch (s.mode) {
        case scene::Mode::dvr: {
            std::optional<DvrLighting> lighting;
            if (s.shading == scene::Shading::phong) lighting = lighting_of(s, scene.transfer_function, volume.spacing);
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
