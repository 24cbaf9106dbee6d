#include "core/suggest.h"

#include "core/text.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

namespace volcast {

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
            }
        }
    }
    return d[a.size()][b.size()];
}

// None of our names is anywhere near this long, and the edit distance costs length x candidate length in
// time and memory.
constexpr std::size_t kMaxHintedLength = 64;

std::optional<std::string_view> closest(std::string_view word, std::span<const std::string_view> candidates) {
    std::optional<std::string_view> best;
    if (word.size() > kMaxHintedLength) return best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    const std::string lower = ascii_lowercase(word);
    for (std::string_view candidate : candidates) {
        std::size_t distance = edit_distance(lower, candidate);
        std::size_t allowed = std::max<std::size_t>(1, (candidate.size() + 1) / 3);
        if (distance <= allowed && distance < best_distance) {
            best = candidate;
            best_distance = distance;
        }
    }
    return best;
}

}  // namespace volcast
