#include "output/image_reader.h"

#include <cmath>
#include <memory>
#include <string>

#include <OpenImageIO/imageio.h>

#include "core/error.h"

namespace volcast::output {

float decode_srgb(float encoded) {
    return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

RgbaImage read_rgba_image(const std::filesystem::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw InputError(path.string() + ": cannot read the image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
        throw InputError(path.string() + ": expected a 2-D image with at least one channel");
    const int channels = spec.nchannels;
    std::vector<float> data(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(channels));
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, data.data()))
        throw InputError(path.string() + ": cannot read the image: " + in->geterror());
    // Integer formats carry sRGB unless they say they are linear; float formats are linear.
    const std::string space = spec.get_string_attribute("oiio:ColorSpace", "");
    const bool srgb = !spec.format.is_floating_point() && space != "Linear" && space != "linear";
    const int alpha =
        spec.alpha_channel >= 0 ? spec.alpha_channel : (channels == 4 || channels == 2 ? channels - 1 : -1);
    RgbaImage image;
    image.width = std::uint32_t(spec.width);
    image.height = std::uint32_t(spec.height);
    image.pixels.resize(std::size_t(spec.width) * std::size_t(spec.height));
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        const float* px = data.data() + i * std::size_t(channels);
        const int colour_channels = alpha >= 0 ? channels - 1 : channels;
        glm::vec4 c(0.0f, 0.0f, 0.0f, alpha >= 0 ? px[alpha] : 1.0f);
        for (int k = 0; k < 3; ++k) {
            const float v = px[colour_channels >= 3 ? k : 0];
            c[k] = srgb ? decode_srgb(v) : v;
        }
        if (!(c.a >= 0.0f && c.a <= 1.0f) || !std::isfinite(c.r) || !std::isfinite(c.g) || !std::isfinite(c.b) ||
            c.r < 0.0f || c.g < 0.0f || c.b < 0.0f)
            throw InputError(path.string() + ": pixel (" + std::to_string(i % image.width) + ", " +
                             std::to_string(i / image.width) + ") is not a colour >= 0 with an alpha in [0, 1]");
        image.pixels[i] = c;
    }
    return image;
}

}  // namespace volcast::output
