#include "render/scene_volume.h"

#include "core/error.h"
#include "scene/parse.h"
#include "volume/registry.h"

namespace volcast::render {

volume::Volume load_scene_volume(const scene::Scene& scene) {
    const scene::VolumeSpec& spec = scene.volume;
    try {
        return spec.file.empty() ? volume::generate(spec.procedural, spec.options)
                                 : volume::load_file(spec.file, spec.options);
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

}  // namespace volcast::render
