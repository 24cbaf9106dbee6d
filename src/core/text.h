#pragma once
// Cutting user text for messages and file names without splitting a UTF-8 character.
#include <cstddef>
#include <string>
#include <string_view>

namespace volcast {

constexpr bool is_utf8_continuation(unsigned char byte) { return (byte & 0xC0) == 0x80; }

// The largest position <= `at` where `text` can be cut between characters (text.size() when at is past it).
constexpr std::size_t utf8_floor(std::string_view text, std::size_t at) {
    if (at >= text.size()) return text.size();
    while (at > 0 && is_utf8_continuation(static_cast<unsigned char>(text[at]))) --at;
    return at;
}

// `text` with A-Z turned to a-z and every other byte kept (file extensions, names, selectors): not the
// locale's idea of case, which may differ between machines.
inline std::string ascii_lowercase(std::string_view text) {
    std::string out(text);
    for (char& c : out) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    return out;
}

}  // namespace volcast
