#pragma once
// The slices an image stack reads (a folder of them, or a printf pattern), for whoever must know the
// files a volume comes from (the output guard), in the order they are stacked.
#include <filesystem>
#include <vector>

namespace volcast::volume {

// Throws VolumeError naming `source` when it lists no slice, or a pattern's numbers have a gap.
std::vector<std::filesystem::path> image_stack_slices(const std::filesystem::path& source);

}  // namespace volcast::volume
