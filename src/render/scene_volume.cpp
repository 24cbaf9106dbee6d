#include "render/scene_volume.h"

#include "core/error.h"

namespace volcast::render {

namespace {

volume::Volume load(const scene::VolumeSpec& spec) {
    switch (spec.kind) {
        case scene::VolumeKind::raw:
            return volume::load_raw(spec.file, {spec.dims, spec.type, spec.endian, spec.offset, spec.spacing});
        case scene::VolumeKind::nifti: return volume::load_nifti(spec.file);
        case scene::VolumeKind::procedural: {
            volume::ProceduralKind kind = volume::ProceduralKind::sphere;
            switch (spec.procedural) {
                case scene::Procedural::sphere: kind = volume::ProceduralKind::sphere; break;
                case scene::Procedural::blobs: kind = volume::ProceduralKind::blobs; break;
                case scene::Procedural::marschner_lobb: kind = volume::ProceduralKind::marschner_lobb; break;
            }
            return volume::make_procedural(kind, spec.dims, spec.spacing);
        }
    }
    return {};
}

}  // namespace

volume::Volume load_scene_volume(const scene::Scene& scene) {
    try {
        return load(scene.volume);
    } catch (const InputError& e) {
        throw InputError(scene.source.string() + ": /volume: " + e.what());
    }
}

}  // namespace volcast::render
