// The NIfTI loader: the input is the file itself, or (its first byte odd) that file gzip-compressed, as a
// .nii.gz is. The loader must refuse what is not a volume it can hold, within its own limits.
#include "fuzz_target.h"
#include "volume/volume.h"
#include "volume_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    const bool gzip = (data[0] & 1) != 0;
    const auto path = volcast::fuzz::write_input(gzip ? "v.nii.gz" : "v.nii", data + 1, size - 1, gzip);
    volcast::fuzz::expect_only_input_errors([&] {
        const volcast::volume::Volume v = volcast::volume::load_nifti(path);
        volcast::fuzz::require(v.voxels.size() == v.voxel_count() * volcast::voxel_size(v.type),
                               "a loaded volume's bytes do not match its dims and type");
        volcast::fuzz::require(v.min_value <= v.max_value, "a loaded volume's range is reversed");
    });
    return 0;
}
