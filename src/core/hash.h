#pragma once
// A stable 64-bit content hash, used for the scene hash recorded in every image (so that batch tools can
// tell whether a frame on disk came from the same scene and data) and for the pixel checksum --resume
// verifies. XXH3 (Debian's libxxhash, header-only here): 8x the byte-wise FNV-1a it replaced, which
// spent 1.3 s of every render of a 1 GiB volume hashing it (bench Hash/256MiB: 0.8 GB/s).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace volcast {

class ContentHash {
public:
    ContentHash();
    ~ContentHash();
    ContentHash(const ContentHash&) = delete;
    ContentHash& operator=(const ContentHash&) = delete;

    void add(const void* data, std::size_t size);
    void add(std::string_view text) { add(text.data(), text.size()); }
    std::uint64_t value() const;
    std::string hex() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace volcast
