#pragma once
// The scene names a volume source; the loaders know how to read one. This joins the two rooms.
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::render {

// Errors name the scene file and /volume before what the loader says (which names the volume file).
// The volume comes placed as the scene says (place_volume).
// `check` judges the volume's shape (after region and downsample) before its voxels are read.
volume::Volume load_scene_volume(const scene::Scene& scene, const volume::ShapeCheck& check = {});

// "region" and "downsample" applied to a volume loaded without them (the one-line render's), with `check`
// judging the shape first; errors name the scene's keys as load_scene_volume's do.
volume::Volume reduce_scene_volume(volume::Volume volume, const scene::Scene& scene,
                                   const volume::ShapeCheck& check = {});

// volume.placement applied to a volume as its file gave it: "file" turns a stated frame to RAS, "centred"
// drops it. Whoever loads a scene's volume by other means (the one-line render reads it before the scene
// exists) places it with this.
void place_volume(volume::Volume& volume, const scene::Scene& scene);

}  // namespace volcast::render
