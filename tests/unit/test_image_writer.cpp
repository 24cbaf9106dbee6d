#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "output/image_writer.h"

namespace fs = std::filesystem;
using namespace volcast;

namespace {

fs::path fresh_dir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("volcast-writer-" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

Frame test_frame() {
    Frame f;
    f.width = 3;
    f.height = 2;
    f.rgba = {{0.25f, 0.5f, 0.125f, 0.5f}, {0, 0, 0, 0}, {1, 1, 1, 1}, {2, 0, 0, 1},
              {0.1f, 0.2f, 0.3f, 0.75f},   {0, 0, 0, 1}};
    f.aovs["T"] = {0.5f, 1.0f, 0.0f, 0.0f, 0.25f, 0.0f};
    return f;
}

}  // namespace

TEST(ImageWriter, ExrIsLinearPremultipliedWithMetadataAndAovs) {
    const fs::path path = fresh_dir("exr") / "sub" / "frame.exr";  // missing folders are created
    output::WriteOptions options;
    options.pixel_type = PixelType::float32;
    options.metadata = {{"scene_hash", "0123abcd"}, {"device", "llvmpipe"}};
    output::write_image(test_frame(), path, options);

    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    ASSERT_EQ(spec.nchannels, 5);
    EXPECT_EQ(spec.channelnames[3], "A");
    EXPECT_EQ(spec.channelnames[4], "T");
    EXPECT_EQ(spec.get_string_attribute("volcast:scene_hash"), "0123abcd");
    EXPECT_EQ(spec.get_string_attribute("volcast:device"), "llvmpipe");
    std::vector<float> px(3 * 2 * 5);
    ASSERT_TRUE(in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, px.data()));
    EXPECT_FLOAT_EQ(px[0], 0.25f);
    EXPECT_FLOAT_EQ(px[3], 0.5f);
    EXPECT_FLOAT_EQ(px[4], 0.5f);
    EXPECT_FLOAT_EQ(px[3 * 5 + 0], 2.0f);  // HDR values survive
    EXPECT_FLOAT_EQ(px[4 * 5 + 4], 0.25f);
    in->close();
    for (const auto& entry : fs::directory_iterator(path.parent_path()))
        EXPECT_EQ(entry.path().filename(), "frame.exr") << "temporary file left behind";
}

TEST(ImageWriter, HalfIsTheDefaultExrPixelType) {
    const fs::path path = fresh_dir("half") / "frame.exr";
    output::write_image(test_frame(), path, {});
    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().channelformat(0), OIIO::TypeDesc::HALF);
    EXPECT_EQ(in->spec().channelformat(4), OIIO::TypeDesc::FLOAT);  // AOVs stay float
}

TEST(ImageWriter, ExrCompressionIsTheOneAskedForAndLossless) {
    // Large and noisy enough for every codec to encode something (piz and zip work in blocks of rows).
    Frame frame;
    frame.width = 67;
    frame.height = 41;
    std::uint32_t state = 12345u;
    auto next = [&] {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) * (1.0f / 16777216.0f);
    };
    for (std::uint32_t i = 0; i < frame.width * frame.height; ++i) {
        const float a = next();
        frame.rgba.push_back({next() * a, next() * a, next() * a, a});
        frame.aovs["T"].push_back(next() * 1e3f);
    }
    for (const auto& [compression, name] : {std::pair{ExrCompression::zip, "zip"},
                                            {ExrCompression::none, "none"},
                                            {ExrCompression::rle, "rle"},
                                            {ExrCompression::zips, "zips"},
                                            {ExrCompression::piz, "piz"}}) {
        const fs::path path = fresh_dir(std::string("compression-") + name) / "frame.exr";
        output::WriteOptions options;
        options.pixel_type = PixelType::float32;
        options.compression = compression;
        output::write_image(frame, path, options);
        auto in = OIIO::ImageInput::open(path.string());
        ASSERT_TRUE(in) << name;
        EXPECT_EQ(in->spec().get_string_attribute("compression"), name);
        std::vector<float> pixels(std::size_t(frame.width) * frame.height * 5);
        ASSERT_TRUE(in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, pixels.data())) << name;
        std::size_t differ = 0;
        for (std::size_t i = 0; i < frame.rgba.size(); ++i) {
            for (int c = 0; c < 4; ++c) differ += pixels[i * 5 + std::size_t(c)] != frame.rgba[i][c] ? 1 : 0;
            differ += pixels[i * 5 + 4] != frame.aovs.at("T")[i] ? 1 : 0;  // the AOV plane too
        }
        EXPECT_EQ(differ, 0u) << name;
    }
}

TEST(ImageWriter, PngIsSrgbWithStraightAlpha) {
    const fs::path path = fresh_dir("png") / "frame.png";
    output::WriteOptions png;
    png.format = ImageFormat::png;
    output::write_image(test_frame(), path, png);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // read the stored bytes, not premultiplied ones
    auto in = OIIO::ImageInput::open(path.string(), &config);
    ASSERT_TRUE(in);
    std::vector<unsigned char> px(3 * 2 * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
    // Pixel 0: premultiplied (0.25, 0.5, 0.125) at alpha 0.5 -> straight (0.5, 1.0, 0.25).
    EXPECT_EQ(px[0], output::encode_srgb8(0.5f));
    EXPECT_EQ(px[1], 255);
    EXPECT_EQ(px[2], output::encode_srgb8(0.25f));
    EXPECT_EQ(px[3], 128);
    EXPECT_EQ(px[4 + 3], 0);  // empty pixel
    EXPECT_EQ(px[12], 255);   // 2.0 clamps
}

TEST(ImageWriter, SrgbEncodingMatchesTheStandardCurve) {
    EXPECT_EQ(output::encode_srgb8(0.0f), 0);
    EXPECT_EQ(output::encode_srgb8(1.0f), 255);
    EXPECT_EQ(output::encode_srgb8(0.5f), 188);  // 0.7354 * 255
    EXPECT_EQ(output::encode_srgb8(0.001f), 3);  // linear segment: 12.92 * 0.001 * 255
    EXPECT_EQ(output::encode_srgb8(-1.0f), 0);
}

TEST(ImageWriter, FailedWriteNamesTheFileAndLeavesNothing) {
    const fs::path dir = fresh_dir("fail");
    std::ofstream(dir / "not-a-folder") << "x";
    const fs::path path = dir / "not-a-folder" / "frame.exr";
    try {
        output::write_image(test_frame(), path, {});
        FAIL() << "expected an error";
    } catch (const RuntimeError& e) {
        EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_THROW(output::write_image(test_frame(), dir / "frame.tiff", {}), InputError);
    EXPECT_THROW(output::write_image(test_frame(), dir / "frame.png", {}), InputError)
        << "the name must say the format the job decided (EXR here)";
}

TEST(ImageWriter, ANameNearTheFileSystemLimitStillGetsATemporarySibling) {
    // 250 bytes of stem + ".exr" = 254, a legal name; the temporary name must not pass 255.
    const fs::path path = fresh_dir("long") / (std::string(250, 'n') + ".exr");
    output::write_image(test_frame(), path, {});
    EXPECT_TRUE(fs::exists(path));
    for (const auto& entry : fs::directory_iterator(path.parent_path()))
        EXPECT_EQ(entry.path(), path) << "left behind: " << entry.path();
}
