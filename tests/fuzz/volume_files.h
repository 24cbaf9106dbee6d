#pragma once
// The loaders read files: each input becomes one, in a folder of this process's own (in /dev/shm when
// there is one, so the fuzzer's millions of writes cost no disk).
#include <unistd.h>
#include <zlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_target.h"

namespace volcast::fuzz {

inline const std::filesystem::path& scratch_folder() {
    static const std::filesystem::path folder = [] {
        const std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
        std::string pattern = (base / "volcast-fuzz-XXXXXX").string();
        if (!::mkdtemp(pattern.data())) std::abort();
        const std::filesystem::path made = pattern;
        std::atexit([] { std::filesystem::remove_all(scratch_folder()); });
        return made;
    }();
    return folder;
}

// Writes `size` bytes to scratch/name, gzip-compressed when `gzip`.
inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data, std::size_t size,
                                         bool gzip) {
    const std::filesystem::path path = scratch_folder() / name;
    if (gzip) {
        gzFile out = gzopen(path.c_str(), "wb1");
        if (!out) std::abort();
        if (size) gzwrite(out, data, unsigned(size));
        gzclose(out);
    } else {
        std::ofstream(path, std::ios::binary | std::ios::trunc)
            .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    }
    return path;
}

}  // namespace volcast::fuzz
