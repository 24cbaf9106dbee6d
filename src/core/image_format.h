#pragma once
// The image files volcast writes, and the one description of where a job's frames go: decided once from
// the path the user gave (the scene's output.path or --output), then read by every room after it.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/frame_pattern.h"
#include "core/text.h"

namespace volcast {

enum class ImageFormat : std::uint8_t { exr, png };
// EXR colour channels: half or float32; PNG: uint8 or uint16 (sRGB-encoded either way).
enum class PixelType : std::uint8_t { half, float32, uint8, uint16 };
// EXR's lossless compressions (a golden test compares pixels bit for bit, so no lossy one is offered).
// zip is deflate at level 1; none costs no CPU, which on a CPU device is time the next frame's rays get.
enum class ExrCompression : std::uint8_t { none, rle, zips, zip, piz };

// What the path's extension (any case) asks for; nothing for an extension we do not write.
inline std::optional<ImageFormat> image_format_of(const std::filesystem::path& path) {
    const std::string ext = ascii_lowercase(path.extension().string());
    if (ext == ".exr") return ImageFormat::exr;
    if (ext == ".png") return ImageFormat::png;
    return std::nullopt;
}

inline constexpr const char* kImageExtensions = ".exr or .png";

struct OutputTarget {
    FramePattern pattern;                    // each frame's file name
    ImageFormat format = ImageFormat::exr;   // from the pattern's extension
    PixelType pixel_type = PixelType::half;  // EXR colour channels (AOVs are always float); PNG: uint16 or 8-bit
    ExrCompression compression = ExrCompression::zip;  // EXR only
};

}  // namespace volcast
