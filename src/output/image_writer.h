#pragma once
// Frames to image files through OpenImageIO, written to a temporary name in the target folder and renamed,
// so no half-written image is ever left behind. The format is the job's (core/image_format.h):
//   EXR  linear premultiplied RGBA (half, or float on request) plus AOV planes as float channels;
//   PNG  8-bit (or 16-bit: pixel_type uint16) sRGB, straight (un-premultiplied) alpha.
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/image_format.h"

namespace volcast::output {

struct WriteOptions {
    ImageFormat format = ImageFormat::exr;
    PixelType pixel_type = PixelType::half;  // EXR colour channels
    ExrCompression compression = ExrCompression::zip;
    std::map<std::string, std::string> metadata;  // recorded in the header as "volcast:<key>"
    // EXR: OpenEXR's standard worldToCamera and worldToNDC attributes (row-major, row vectors), so that
    // a compositor can place Z and N without the scene.
    std::optional<std::array<float, 16>> world_to_camera, world_to_ndc;
};

// Throws RuntimeError naming the file when it cannot be written; the target is untouched then.
void write_image(const Frame& frame, const std::filesystem::path& path, const WriteOptions& options);

// Whether `path` is a complete image volcast wrote for `scene_hash` (for --resume): its header names the
// scene, and its pixels, read in full, match the checksum written with them. A truncated file, one whose
// pixels were overwritten, or one written before checksums were, is not: it is rendered again.
bool is_finished_frame(const std::filesystem::path& path, const std::string& scene_hash);

// Removes the temporary files that a killed run left beside `targets` (".NAME.tmp-HOST-PID-N.EXT"): those
// of this machine whose process is gone. Another machine's, or a live process's, may be a write in
// progress and are left. Returns how many were removed.
std::size_t remove_stale_temporaries(const std::vector<std::filesystem::path>& targets);

// The 8-bit and 16-bit sRGB codes of a linear value in [0, 1] (clamped).
unsigned char encode_srgb8(float linear);
std::uint16_t encode_srgb16(float linear);

}  // namespace volcast::output
