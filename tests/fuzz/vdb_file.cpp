// The OpenVDB loader: every input is a .vdb file, its first byte choosing whether the scene names a grid.
// Its own target: each input is read by a forked child first (src/volume/vdb_loader.cpp), a few hundred
// executions a minute, which would starve the other formats' target (volume_file.cpp).
#include <cstring>

#include "fuzz_target.h"
#include "volume/registry.h"
#include "volume_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    volcast::VolumeOptions options;
    if (data[0] & 1) options.grid = "density";
    const auto path = volcast::fuzz::write_input("v.vdb", data + 1, size - 1, false);
    volcast::fuzz::expect_only_input_errors([&] {
        const volcast::volume::Volume v = volcast::volume::load_file(path, options);
        volcast::fuzz::require(v.sparse && v.voxels.empty() && v.sparse->values.size() == v.sparse->brick_count() * 512,
                               "an OpenVDB grid loaded dense, or with partial bricks");
    });
    return 0;
}
