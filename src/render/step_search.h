#pragma once
// render.tolerance: the step of each frame is the largest whose estimated error meets the tolerance.
//
// The search asks Renderer::estimate() (the frame's own error estimate, from the probe's pixels only,
// about 1/20 of a frame each) and models the march's error as second order in the step, e(h) ~ C h^2:
// from a trial at h the next is h sqrt(0.8 tolerance / e(h)), bracketed by the largest step known to meet
// the tolerance and the smallest known to miss it. It starts from the same step for every frame (the
// coarsest, whose trial costs least and is often the answer), so a
// frame's step depends on that frame alone: shards and resumed runs render the frames a single process
// would, bit for bit. The frame then renders at the step chosen, and its estimate is the one the search
// accepted (the same pixels, the same kernels).
//
// What it bounds is what the estimate measures: the probe's RGBA error at one pixel in every 8x8 block,
// against Richardson's extrapolation of the march (a statistic of the frame's RMSE), plus at most a
// quarter of the tolerance dropped by early termination. A max tolerance is held over those pixels and
// each block's pixel of greatest contrast (Renderer, the contrast probe), which a trial of the probe's
// pixels cannot see: the step found is checked on whole-frame trials, and made finer while they miss (a
// max-tolerance frame costs at least one frame more than an rmse one).
#include <cstdint>

#include "render/renderer.h"
#include "scene/scene.h"

namespace volcast::render {

struct StepChoice {
    double step = 0.0;    // in units of the smallest voxel spacing
    ErrorEstimate error;  // the estimate at that step
    int trials = 0;       // estimates the search asked for
    bool met = true;      // false: even the finest step allowed misses the tolerance (its error is reported)
};

// Steps the search may take, in units of the smallest voxel spacing: no finer than 1/16 voxel (or what the
// volume's longest ray allows, find_infeasible), no coarser than 4 voxels, past which a march misses
// features the estimate cannot see.
constexpr double kFinestToleranceStep = 1.0 / 16.0;
constexpr double kCoarsestToleranceStep = 4.0;
constexpr double kFirstToleranceStep = kCoarsestToleranceStep;

// Whether the mode marches in steps at all (dvr, average); the cell walks (mip, minip, iso) are exact and
// have no step to choose: a tolerance asks nothing of them, and their frames report their estimate.
bool marches_in_steps(scene::Mode mode);

// Chooses the step for `camera` (frame number `frame`) under `settings` (whose tolerance is set, for a mode
// that marches in steps) and leaves `renderer` updated to it. `volume` gives the finest feasible step.
StepChoice choose_step(Renderer& renderer, const volume::Volume& volume, scene::RenderSettings settings,
                       const scene::Camera& camera, std::int64_t frame);

}  // namespace volcast::render
