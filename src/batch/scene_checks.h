#pragma once
// What a scene can only be judged on once its volume is loaded: the parts it leaves to the volume (a
// preset's points, a framed camera), and whether anything will show at all.
#include <cstdint>
#include <span>

#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::batch {

// A preset's points (from the value range) and a framed camera (from the box, within the crop).
// prepare_job does it; so must anyone who renders a parsed scene without prepare_job.
void resolve_for_volume(scene::Scene& scene, const volume::Volume& volume);

// Warnings (log::warn) for a render that would show nothing but background, and why: a transfer function
// transparent over all of the volume's values, no isovalue within them, or a box outside the view of
// every selected frame (or of some, named). A render goes on after them: an empty image may be wanted.
void warn_if_nothing_shows(const scene::Scene& scene, const volume::Volume& volume,
                           std::span<const std::int64_t> frames);

}  // namespace volcast::batch
