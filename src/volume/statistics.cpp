#include "volume/statistics.h"

#include <algorithm>
#include <cmath>

namespace volcast::volume {

ValueStatistics value_statistics(const Volume& volume, std::size_t bins) {
    ValueStatistics s;
    s.min = volume.min_value;
    s.max = volume.max_value;
    const std::size_t n = volume.voxel_count();
    s.histogram.assign(s.max > s.min ? std::max<std::size_t>(bins, 1) : 1, 0);
    if (n == 0) return s;
    std::vector<double> values(n);
    std::size_t at_min = 0;
    const double width = (s.max - s.min) / double(s.histogram.size());
    for (std::size_t i = 0; i < n; ++i) {
        const double value = volume.scale * volume.stored(i) + volume.offset;
        values[i] = value;
        at_min += value == s.min;
        const auto bin = width > 0 ? std::size_t((value - s.min) / width) : 0;
        ++s.histogram[std::min(bin, s.histogram.size() - 1)];
    }
    s.fraction_at_min = double(at_min) / double(n);
    for (std::size_t k = 0; k < s.percentiles.size(); ++k) {
        const double rank = std::ceil(ValueStatistics::kPercentiles[k] / 100.0 * double(n));
        const std::size_t index = std::size_t(std::clamp(rank, 1.0, double(n))) - 1;
        std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(index), values.end());
        s.percentiles[k] = values[index];
    }
    return s;
}

}  // namespace volcast::volume
