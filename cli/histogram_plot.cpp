#include "histogram_plot.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>

#include "render/classification.h"

namespace volcast::cli {

Frame plot_histogram(const volume::ValueStatistics& stats, const std::optional<scene::TransferFunction>& tf) {
    constexpr std::uint32_t kWidth = 2 * kPlotBins, kPlotHeight = 200, kBand = 24, kGap = 4;
    Frame f;
    f.width = kWidth;
    f.height = kPlotHeight + (tf ? kGap + kBand : 0);
    f.rgba.assign(std::size_t(f.width) * f.height, glm::vec4(0.02f, 0.02f, 0.03f, 1.0f));
    auto put = [&](std::uint32_t x, std::uint32_t y, glm::vec3 c) {
        if (x < f.width && y < f.height) f.rgba[std::size_t(y) * f.width + x] = glm::vec4(c, 1.0f);
    };
    const std::size_t bins = stats.histogram.size();
    const std::uint64_t most = bins ? *std::max_element(stats.histogram.begin(), stats.histogram.end()) : 0;
    // Bars: log(1 + count) against the fullest bin's.
    for (std::uint32_t x = 0; x < kWidth; ++x) {
        const std::size_t bin = std::min(bins - 1, std::size_t(x) * bins / kWidth);
        const double height =
            most ? std::log1p(double(stats.histogram[bin])) / std::log1p(double(most)) * double(kPlotHeight - 1) : 0.0;
        for (std::uint32_t y = 0; y < std::uint32_t(std::lround(height)); ++y)
            put(x, kPlotHeight - 1 - y, glm::vec3(0.35f, 0.38f, 0.45f));
    }
    if (!tf) return f;
    // The TF across the histogram's values: opacity as a curve over the bars, colour as the band below.
    std::uint32_t previous = kPlotHeight;
    for (std::uint32_t x = 0; x < kWidth; ++x) {
        const double value = stats.min + (stats.max - stats.min) * (double(x) + 0.5) / double(kWidth);
        const glm::dvec4 c = render::evaluate_transfer_function(*tf, value);
        const glm::vec3 rgb = glm::clamp(glm::vec3(glm::dvec3(c)), 0.0f, 1.0f);
        for (std::uint32_t y = kPlotHeight + kGap; y < f.height; ++y) put(x, y, rgb * float(std::max(c.a, 0.15)));
        const auto y = std::uint32_t(std::lround((1.0 - c.a) * double(kPlotHeight - 1)));
        const std::uint32_t lo = std::min(y, x ? previous : y), hi = std::max(y, x ? previous : y);
        for (std::uint32_t yy = lo; yy <= hi; ++yy) put(x, yy, glm::vec3(1.0f, 0.85f, 0.3f));
        previous = y;
    }
    return f;
}

}  // namespace volcast::cli
