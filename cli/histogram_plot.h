#pragma once
// `volcast info --histogram out.png [--tf scene.json]`: the volume's histogram as a picture, counts on a log
// scale, with a scene's transfer function drawn over it (its colour as a band along the bottom, its opacity
// as a curve): the transfer-function editor of the GUI peers, as an image a batch user can look at.
#include <optional>

#include "core/frame.h"
#include "scene/scene.h"
#include "volume/statistics.h"

namespace volcast::cli {

inline constexpr std::size_t kPlotBins = 256;  // one bar per two pixels of the plot's width

// The plot as a frame (linear RGB, opaque), kPlotBins bars over [stats.min, stats.max].
Frame plot_histogram(const volume::ValueStatistics& stats, const std::optional<scene::TransferFunction>& tf);

}  // namespace volcast::cli
