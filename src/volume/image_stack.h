#pragma once
// The slices an image stack reads (a folder of them, or a printf pattern), for whoever must know the
// files a volume comes from (the output guard), in the order they are stacked.
#include <filesystem>
#include <vector>

namespace volcast::volume {

// Throws VolumeError naming `source` when it lists no slice, or a pattern's numbers have a gap.
std::vector<std::filesystem::path> image_stack_slices(const std::filesystem::path& source);

// Whether `file`, existing or not, is one the stack at `source` would read next time: a slice-named file
// in its folder, or a name its pattern matches there. A frame written there would join the stack.
bool image_stack_would_read(const std::filesystem::path& source, const std::filesystem::path& file);

}  // namespace volcast::volume
