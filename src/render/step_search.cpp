#include "render/step_search.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.h"

namespace volcast::render {

bool marches_in_steps(scene::Mode mode) { return mode == scene::Mode::dvr || mode == scene::Mode::average; }

namespace {

// The finest step that no ray of this volume finds too long (find_infeasible), bisected on its own test
// so the two never disagree.
double finest_feasible_step(const volume::Volume& volume, scene::RenderSettings settings) {
    settings.step = kFinestToleranceStep;
    if (!find_infeasible(volume, settings)) return kFinestToleranceStep;
    double lo = kFinestToleranceStep, hi = kCoarsestToleranceStep;
    settings.step = hi;
    if (find_infeasible(volume, settings)) return hi;  // the scene check refuses this volume before we get here
    for (int i = 0; i < 40; ++i) {
        settings.step = 0.5 * (lo + hi);
        (find_infeasible(volume, settings) ? lo : hi) = settings.step;
    }
    return hi;
}

double measured(const ErrorEstimate& e, scene::Tolerance::Measure measure) {
    return measure == scene::Tolerance::Measure::max ? e.max : e.rms;
}

}  // namespace

StepChoice choose_step(Renderer& renderer, const volume::Volume& volume, scene::RenderSettings settings,
                       const scene::Camera& camera, std::int64_t frame) {
    if (!settings.tolerance || !marches_in_steps(settings.mode))
        throw RuntimeError("internal: choose_step needs render.tolerance and a mode that marches in steps");
    const scene::Tolerance tolerance = *settings.tolerance;
    StepChoice choice;
    const double finest = finest_feasible_step(volume, settings);
    const double coarsest = kCoarsestToleranceStep;
    // The largest step known to meet the tolerance, and the smallest known to miss it.
    std::optional<std::pair<double, ErrorEstimate>> meets;
    std::optional<std::pair<double, ErrorEstimate>> misses;
    double step = std::clamp(kFirstToleranceStep, finest, coarsest);
    constexpr int kMaxTrials = 6;
    for (int trial = 0; trial < kMaxTrials; ++trial) {
        settings.step = step;
        renderer.update(settings);
        const ErrorEstimate e = renderer.estimate(camera, frame);
        ++choice.trials;
        const double error = measured(e, tolerance.measure);
        if (error <= tolerance.value) {
            if (!meets || step > meets->first) meets = {step, e};
            // Close enough to the tolerance, or as coarse as allowed: more trials would buy little.
            if (error >= 0.5 * tolerance.value || step >= coarsest) break;
        } else {
            if (!misses || step < misses->first) misses = {step, e};
            if (step <= finest) break;
        }
        // Second order: e(h) ~ C h^2, aimed at 80% of the tolerance; at most 4x coarser or 8x finer a trial.
        const double ratio = error > 0.0 ? std::sqrt(0.8 * tolerance.value / error) : 4.0;
        double next = std::clamp(step * std::clamp(ratio, 0.125, 4.0), finest, coarsest);
        // Inside the bracket: a prediction outside it is wrong about this frame, so halve the bracket instead.
        if (meets && misses && !(next > meets->first && next < misses->first))
            next = std::sqrt(meets->first * misses->first);
        else if (meets && next <= meets->first)
            break;  // it would go finer than a step already known to meet the tolerance
        else if (misses && next >= misses->first)
            next = misses->first * 0.7;
        // A bracket narrower than 5%: the step is as good as it will get.
        if (meets && misses && misses->first < 1.05 * meets->first) break;
        if (std::abs(next - step) <= 1e-3 * step) break;
        step = next;
    }
    if (meets && tolerance.measure == scene::Tolerance::Measure::max) {
        // The trials' max is over the probe's block centres; the frame's also covers each block's pixel of
        // greatest contrast, where the error concentrates, which only a whole frame shows: check the step
        // on one, and go finer while it misses.
        double step = meets->first;
        for (int check = 0; check < 4; ++check) {
            settings.step = step;
            renderer.update(settings);
            const ErrorEstimate e = renderer.estimate(camera, frame, true);
            ++choice.trials;
            if (e.max <= tolerance.value) {
                meets = {step, e};
                break;
            }
            meets.reset();
            misses = {step, e};
            if (step <= finest) break;
            const double ratio = e.max > 0.0 ? std::sqrt(0.8 * tolerance.value / e.max) : 0.5;
            step = std::max(finest, step * std::clamp(ratio, 0.125, 0.9));
        }
    }
    if (meets) {
        choice.step = meets->first;
        choice.error = meets->second;
    } else {
        choice.met = false;
        choice.step = misses ? misses->first : finest;
        choice.error = misses ? misses->second : ErrorEstimate{};
    }
    settings.step = choice.step;
    renderer.update(settings);
    return choice;
}

}  // namespace volcast::render
