#pragma once
// The scene names a volume source; the loaders know how to read one. This joins the two rooms.
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::render {

// Errors name the scene file and /volume before what the loader says (which names the volume file).
volume::Volume load_scene_volume(const scene::Scene& scene);

}  // namespace volcast::render
