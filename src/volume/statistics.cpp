#include "volume/statistics.h"

#include <algorithm>
#include <cmath>

namespace volcast::volume {

namespace {

// A sparse volume's voxels as runs of one value: its bounding box may hold far more voxels than memory
// holds doubles, but its constant cells are one run each.
ValueStatistics sparse_statistics(const Volume& volume, ValueStatistics s) {
    std::vector<std::pair<double, std::uint64_t>> runs;
    std::uint64_t n = 0, at_min = 0;
    const double width = (s.max - s.min) / double(s.histogram.size());
    for_each_value(volume, [&](double value, std::uint64_t count) {
        if (count == 0) return;
        runs.emplace_back(value, count);
        n += count;
        at_min += value == s.min ? count : 0;
        const auto bin = width > 0 ? std::size_t((value - s.min) / width) : 0;
        s.histogram[std::min(bin, s.histogram.size() - 1)] += count;
    });
    if (n == 0) return s;
    s.fraction_at_min = double(at_min) / double(n);
    std::sort(runs.begin(), runs.end());
    for (std::size_t k = 0; k < s.percentiles.size(); ++k) {
        const double rank = std::clamp(std::ceil(ValueStatistics::kPercentiles[k] / 100.0 * double(n)), 1.0, double(n));
        std::uint64_t below = 0;
        for (const auto& [value, count] : runs) {
            below += count;
            if (double(below) >= rank) {
                s.percentiles[k] = value;
                break;
            }
        }
    }
    return s;
}

}  // namespace

ValueStatistics value_statistics(const Volume& volume, std::size_t bins) {
    ValueStatistics s;
    s.min = volume.min_value;
    s.max = volume.max_value;
    const std::size_t n = volume.voxel_count();
    s.histogram.assign(s.max > s.min ? std::max<std::size_t>(bins, 1) : 1, 0);
    if (n == 0) return s;
    if (volume.sparse) return sparse_statistics(volume, std::move(s));
    std::vector<double> values;
    values.reserve(n);
    std::size_t at_min = 0;
    const double width = (s.max - s.min) / double(s.histogram.size());
    for (std::size_t i = 0; i < n; ++i) {
        const double value = volume.scale * volume.stored(i) + volume.offset;
        if (std::isnan(value)) {  // kept for "nan": "transparent": no value to count
            ++s.nan_voxels;
            continue;
        }
        values.push_back(value);
        at_min += value == s.min;
        const auto bin = width > 0 ? std::size_t((value - s.min) / width) : 0;
        ++s.histogram[std::min(bin, s.histogram.size() - 1)];
    }
    const std::size_t counted = values.size();
    if (counted == 0) return s;
    s.fraction_at_min = double(at_min) / double(counted);
    for (std::size_t k = 0; k < s.percentiles.size(); ++k) {
        const double rank = std::ceil(ValueStatistics::kPercentiles[k] / 100.0 * double(counted));
        const std::size_t index = std::size_t(std::clamp(rank, 1.0, double(counted))) - 1;
        std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(index), values.end());
        s.percentiles[k] = values[index];
    }
    return s;
}

}  // namespace volcast::volume
