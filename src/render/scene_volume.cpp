#include "render/scene_volume.h"

#include <cstdio>

#include "core/error.h"
#include "core/log.h"
#include "scene/parse.h"
#include "volume/registry.h"

namespace volcast::render {

namespace {

void orient_volume(volume::Volume& volume, const scene::Scene& scene) {
    if (!volume.frame) return;
    if (scene.volume.placement == scene::Placement::centred) {
        log::detail("volume placement centred: the file's " + volume::axis_codes(*volume.frame) +
                    " frame is not applied (voxel axes are world axes)");
        volume.frame.reset();
        volume.frame_origin.reset();
        return;
    }
    volume.centre = volume::file_box_centre(volume);
    const volume::Reorientation done = volume::reorient_to_frame(volume);
    volume.frame_origin.reset();  // voxel (0, 0, 0) may have moved; the centre says where the box is
    char centre[160];
    std::snprintf(centre, sizeof centre, ", the box centred at [%.9g, %.9g, %.9g]", volume.centre.x, volume.centre.y,
                  volume.centre.z);
    log::detail("volume placement from the file: its " + done.codes + " voxel axes brought to RAS" + centre);
    if (done.oblique_degrees > 0.0)
        log::detail("the file's frame is oblique by " + volume::number_string(done.oblique_degrees) +
                    " degrees beyond " + done.codes + ": the box is turned by the rest");
}

}  // namespace

void place_volume(volume::Volume& volume, const scene::Scene& scene) {
    orient_volume(volume, scene);
    // After the voxels have moved: the cells are those of the volume as the renderer reads it.
    if (keeps_nan(scene.volume.options.nan)) {
        volume::mark_nan_cells(volume);
        if (volume.nan_cells)
            log::detail("nan transparent: " + std::to_string(volume.nan_cells->nan_voxels) +
                        " NaN voxels; the cells they touch hold no field");
    }
}

namespace {

// Runs `load`, naming the scene's keys in what the volume room throws.
template <class Load>
volume::Volume with_scene_context(const scene::Scene& scene, Load&& load) {
    try {
        return load();
    } catch (const volume::OptionError& e) {
        // The volume room names the scene key it judged; the scene knows where that key was written.
        using Kind = volume::OptionError::Kind;
        const std::string pointer = e.kind == Kind::missing ? "/volume" : "/volume/" + e.option;
        throw scene::scene_error(scene, pointer, e.what(), e.kind == Kind::refused);
    } catch (const InputError& e) {
        // What the loader says names the volume file; the scene file and its key say whose volume it is.
        throw SceneError(scene.source.string(), "/volume", e.what());
    }
}

}  // namespace

volume::Volume load_scene_volume(const scene::Scene& scene, const volume::ShapeCheck& check) {
    const scene::VolumeSpec& spec = scene.volume;
    return with_scene_context(scene, [&] {
        volume::Volume volume = spec.file.empty() ? volume::generate(spec.procedural, spec.options, check)
                                                  : volume::load_file(spec.file, spec.options, check);
        place_volume(volume, scene);
        return volume;
    });
}

volume::Volume reduce_scene_volume(volume::Volume volume, const scene::Scene& scene, const volume::ShapeCheck& check) {
    return with_scene_context(scene, [&] {
        if (check) check(volume::reduced_shape({volume.dims, volume.type}, scene.volume.options));
        return volume::reduce_volume(std::move(volume), scene.volume.options);
    });
}

}  // namespace volcast::render
