#pragma once
// A stable 64-bit content hash (FNV-1a), used for the scene hash recorded in every image so that batch
// tools can tell whether a frame on disk came from the same scene and data.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace volcast {

class ContentHash {
public:
    void add(const void* data, std::size_t size);
    void add(std::string_view text) { add(text.data(), text.size()); }
    std::uint64_t value() const { return state_; }
    std::string hex() const;

private:
    std::uint64_t state_ = 0xcbf29ce484222325ull;
};

}  // namespace volcast
