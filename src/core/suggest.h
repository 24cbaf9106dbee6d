#pragma once
// Did-you-mean hints for names the user typed: keys, enum values, volume generators.
#include <cstddef>
#include <optional>
#include <span>
#include <string_view>

namespace volcast {

// Optimal string alignment distance: Levenshtein plus adjacent transpositions ("unit8" -> "uint8" is 1).
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `word` (compared in lower case) when it is close enough to be a plausible
// typo: at most about a third of its letters differ. Words longer than 64 characters get no hint.
std::optional<std::string_view> closest(std::string_view word, std::span<const std::string_view> candidates);

}  // namespace volcast
