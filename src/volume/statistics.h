#pragma once
// What a volume's values look like, for designing a transfer function (volcast info): range, percentiles,
// how much of it sits at the minimum (background), and a histogram. Data units throughout.
#include <array>
#include <cstdint>
#include <vector>

#include "volume/volume.h"

namespace volcast::volume {

struct ValueStatistics {
    double min = 0.0, max = 0.0;
    // Nearest-rank percentiles: the smallest value with at least p% of the voxels at or below it.
    static constexpr std::array<double, 3> kPercentiles = {1.0, 50.0, 99.0};
    std::array<double, 3> percentiles{};
    double fraction_at_min = 0.0;          // of the voxels with a value (NaN ones aside)
    std::uint64_t nan_voxels = 0;          // kept NaN voxels ("nan": "transparent"): in no figure above
    std::vector<std::uint64_t> histogram;  // equal-width bins over [min, max]; one bin when min == max
};

ValueStatistics value_statistics(const Volume& volume, std::size_t bins = 64);

}  // namespace volcast::volume
