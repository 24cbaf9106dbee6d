#pragma once
// The scene names a volume source; the loaders know how to read one. This joins the two rooms.
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::render {

volume::Volume load_scene_volume(const scene::VolumeSpec& spec);

}  // namespace volcast::render
