#pragma once
// The reference's picture of a whole scene's frame 0: what the golden tests hold their images to and
// what bench/compare-vtk.sh measures every renderer against.
#include "core/frame.h"
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::reference {

// Frame 0 of `scene` with everything it asks for that changes the exact answer: lighting, clipping, the
// TF (points, shapes or picture). Step, jitter, classification and reconstruction only change how a
// march approximates it, and are ignored.
Frame render_scene(const scene::Scene& scene, const volume::Volume& volume);

}  // namespace volcast::reference
