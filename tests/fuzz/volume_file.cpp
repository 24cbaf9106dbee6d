// The volume registry and the raw loader: the first 16 bytes choose the file's name and the scene's
// volume options (dims, type, endian, offset, spacing, each given or not); the rest is the file. The
// registry sniffs the format, the raw loader checks the layout against the file.
#include <array>
#include <cstring>

#include "fuzz_target.h"
#include "volume/registry.h"
#include "volume_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    constexpr std::size_t kHeader = 16;
    if (size < kHeader) return 0;
    static constexpr const char* kNames[] = {"v.raw", "v.nii", "v.nii.gz", "v.bin", "v"};
    const std::uint8_t* h = data;
    volcast::VolumeOptions options;
    const unsigned given = h[0];
    auto u16 = [&](int at) { return std::int64_t(h[at] | (h[at + 1] << 8)); };
    // Dims are signed on purpose (negative and zero are errors to report) and kept small enough that a
    // layout the file cannot fill is the error, not memory.
    if (given & 1) options.dims = std::array<std::int64_t, 3>{u16(2) - 8, u16(4) - 8, u16(6) - 8};
    if (given & 2) options.type = static_cast<volcast::VoxelType>(h[8] % 8);
    if (given & 4) options.endian = (h[9] & 1) ? volcast::Endian::big : volcast::Endian::little;
    if (given & 8) options.offset = std::uint64_t(u16(10));
    if (given & 16) {
        const double spacing[] = {1.0, 0.5, 2.0, 1e-9, 1e9, 0.0, -1.0, 1e300};
        options.spacing = glm::dvec3(spacing[h[12] % 8], spacing[(h[12] >> 3) % 8], spacing[h[13] % 8]);
    }
    const char* name = kNames[h[14] % 5];
    // OpenVDB files have their own target (vdb_file.cpp): each is read by a forked child first, which at
    // a few executions a second would starve every other format here.
    static constexpr std::uint8_t kVdbMagic[4] = {0x20, 0x42, 0x44, 0x56};
    if (size >= kHeader + 4 && std::memcmp(data + kHeader, kVdbMagic, 4) == 0) return 0;
    const bool gzip = std::strstr(name, ".gz") != nullptr && (h[15] & 1);
    const auto path = volcast::fuzz::write_input(name, data + kHeader, size - kHeader, gzip);
    volcast::fuzz::expect_only_input_errors([&] {
        const volcast::volume::Volume v = volcast::volume::load_file(path, options);
        volcast::fuzz::require(v.voxels.size() == v.voxel_count() * volcast::voxel_size(v.type),
                               "a loaded volume's bytes do not match its dims and type");
    });
    return 0;
}
