#pragma once
// Frames to image files through OpenImageIO, written to a temporary name in the target folder and renamed,
// so no half-written image is ever left behind. The format is the job's (core/image_format.h):
//   EXR  linear premultiplied RGBA (half, or float on request) plus AOV planes as float channels;
//   PNG  8-bit sRGB, straight (un-premultiplied) alpha.
#include <filesystem>
#include <map>
#include <string>

#include "core/frame.h"
#include "core/image_format.h"

namespace volcast::output {

struct WriteOptions {
    ImageFormat format = ImageFormat::exr;
    PixelType pixel_type = PixelType::half;       // EXR colour channels
    std::map<std::string, std::string> metadata;  // recorded in the header as "volcast:<key>"
};

// Throws RuntimeError naming the file when it cannot be written; the target is untouched then.
void write_image(const Frame& frame, const std::filesystem::path& path, const WriteOptions& options);

// The "volcast:<key>" metadata of an image volcast wrote; empty when the file is missing, unreadable
// or has no such entry (for --resume, which re-renders anything it cannot trust).
std::string read_metadata(const std::filesystem::path& path, const std::string& key);

// The 8-bit sRGB code of a linear value in [0, 1] (clamped).
unsigned char encode_srgb8(float linear);

}  // namespace volcast::output
