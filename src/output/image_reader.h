#pragma once
// Images read as inputs (a 2-D transfer function's picture) through OpenImageIO.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <glm/vec4.hpp>

namespace volcast::output {

// RGBA, linear colour and straight alpha, rows from the top of the picture down. An image without alpha
// is opaque; a grey one has r = g = b. Colour stored as sRGB (8- and 16-bit PNG, JPEG, TIFF that say so)
// is decoded to linear; float formats (EXR) are taken as linear, and alpha always is. Throws InputError
// naming the file when it cannot be read or is empty.
struct RgbaImage {
    std::uint32_t width = 0, height = 0;
    std::vector<glm::vec4> pixels;  // width * height, row-major, top row first
};
RgbaImage read_rgba_image(const std::filesystem::path& path);

// The linear value of an sRGB-encoded one in [0, 1].
float decode_srgb(float encoded);

}  // namespace volcast::output
