// Image comparison: exact metrics for known perturbations, idiff's thresholds, and clear refusals.
#include <gtest/gtest.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "compare/image_compare.h"
#include "core/error.h"

namespace {

namespace fs = std::filesystem;
using volcast::compare::compare_images;
using volcast::compare::Image;
using volcast::compare::Thresholds;
using volcast::compare::Verdict;

constexpr int kSize = 32;

// A 32x32 RGBA image: a smooth gradient.
Image gradient(const char* name = "a.exr") {
    Image im;
    im.path = name;
    im.width = im.height = kSize;
    im.channels = {"R", "G", "B", "A"};
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            for (float v : {float(x) / kSize, float(y) / kSize, 0.5f, 1.0f}) im.pixels.push_back(v);
    return im;
}

float& at(Image& im, int x, int y, int c) {
    return im.pixels[(std::size_t(y) * kSize + std::size_t(x)) * 4 + std::size_t(c)];
}

TEST(Compare, IdenticalImagesPassWithZeroError) {
    const Image a = gradient(), b = gradient("b.exr");
    const auto c = compare_images(a, b, {}, Thresholds{});
    ASSERT_EQ(c.channels.size(), 4u);
    for (const auto& s : c.channels) {
        EXPECT_EQ(s.rmse, 0.0);
        EXPECT_EQ(s.max_abs, 0.0);
        EXPECT_TRUE(std::isinf(s.psnr));
    }
    EXPECT_EQ(c.failing, 0u);
    EXPECT_DOUBLE_EQ(c.ssim, 1.0);
    EXPECT_EQ(c.verdict, Verdict::pass);
}

TEST(Compare, OnePixelOffByATenthHasExactMetricsAndThresholds) {
    const Image a = gradient();
    Image b = gradient("b.exr");
    at(b, 7, 11, 0) += 0.1f;
    Image original = gradient();
    const double d = double(at(b, 7, 11, 0)) - double(at(original, 7, 11, 0));
    const auto c = compare_images(a, b, {}, Thresholds{});
    EXPECT_DOUBLE_EQ(c.channels[0].max_abs, d);
    EXPECT_EQ(c.channels[0].max_x, 7);
    EXPECT_EQ(c.channels[0].max_y, 11);
    EXPECT_DOUBLE_EQ(c.channels[0].rmse, d / kSize);  // sqrt(d^2 / 1024)
    EXPECT_NEAR(c.channels[0].psnr, -20.0 * std::log10(d / kSize), 1e-9);
    EXPECT_EQ(c.channels[1].max_abs, 0.0);
    EXPECT_EQ(c.failing, 1u);
    EXPECT_EQ(c.max_channel, "R");
    EXPECT_EQ(c.verdict, Verdict::fail);  // idiff's defaults: any pixel past 1e-6
    EXPECT_LT(c.ssim, 1.0);
    Thresholds loose;
    loose.fail = 0.2;
    loose.warn = 0.05;
    EXPECT_EQ(compare_images(a, b, {}, loose).verdict, Verdict::warn);
    loose.warn = 0.2;
    EXPECT_EQ(compare_images(a, b, {}, loose).verdict, Verdict::pass);
    Thresholds percent;
    percent.fail_percent = 0.1;  // 1 pixel of 1024 is 0.098%
    percent.warn_percent = 100;
    EXPECT_EQ(compare_images(a, b, {}, percent).verdict, Verdict::pass);
    percent.hard_fail = 0.05;  // but no pixel may pass this
    EXPECT_EQ(compare_images(a, b, {}, percent).verdict, Verdict::fail);
    // Only the channels asked for are compared.
    EXPECT_EQ(compare_images(a, b, {"G", "B"}, Thresholds{}).verdict, Verdict::pass);
}

TEST(Compare, NanAndInfinitiesMatchOnlyTheirLike) {
    Image a = gradient(), b = gradient("b.exr");
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    at(a, 1, 1, 3) = at(b, 1, 1, 3) = nan;  // equal: both NaN
    at(a, 2, 1, 3) = at(b, 2, 1, 3) = inf;  // equal: the same infinity (Z on a miss)
    auto c = compare_images(a, b, {}, Thresholds{});
    EXPECT_EQ(c.verdict, Verdict::pass);
    EXPECT_EQ(c.channels[3].nonfinite_mismatches, 0u);
    at(b, 3, 1, 3) = nan;   // NaN against a number
    at(b, 2, 1, 3) = -inf;  // opposite infinities
    c = compare_images(a, b, {}, Thresholds{});
    EXPECT_EQ(c.channels[3].nonfinite_mismatches, 2u);
    EXPECT_EQ(c.failing, 2u);
    EXPECT_EQ(c.channels[3].rmse, 0.0);  // the finite pixels agree
    EXPECT_EQ(c.verdict, Verdict::fail);
}

TEST(Compare, AOnePixelShiftShowsAtBothEnds) {
    Image a = gradient(), b = gradient("b.exr");
    for (Image* im : {&a, &b})
        for (float& v : im->pixels) v = 0.0f;
    at(a, 10, 10, 1) = 1.0f;
    at(b, 11, 10, 1) = 1.0f;
    const auto c = compare_images(a, b, {"G"}, Thresholds{});
    EXPECT_EQ(c.channels[0].max_abs, 1.0);
    EXPECT_DOUBLE_EQ(c.channels[0].rmse, std::sqrt(2.0 / 1024.0));
    EXPECT_EQ(c.failing, 2u);
    EXPECT_EQ(c.ssim_of, "G");
}

TEST(Compare, SizeAndChannelMismatchesNameWhat) {
    const Image a = gradient();
    Image small = gradient("small.exr");
    small.width = 16;
    try {
        (void)compare_images(a, small, {}, Thresholds{});
        ADD_FAILURE();
    } catch (const volcast::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("a.exr is 32x32, small.exr is 16x32"), std::string::npos) << e.what();
    }
    try {
        (void)compare_images(a, gradient("b.exr"), {"R", "Z"}, Thresholds{});
        ADD_FAILURE();
    } catch (const volcast::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("no channel \"Z\" (it has R,G,B,A)"), std::string::npos) << e.what();
    }
}

TEST(Compare, ReadsWhatItWritesAndDrawsTheDifference) {
    const fs::path dir = fs::temp_directory_path() / ("volcast_compare_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    Image a = gradient(), b = gradient();
    at(b, 5, 6, 2) = 0.9f;
    for (auto [image, name] : {std::pair{&a, "a.exr"}, std::pair{&b, "b.exr"}}) {
        auto out = OIIO::ImageOutput::create((dir / name).string());
        OIIO::ImageSpec spec(kSize, kSize, 4, OIIO::TypeDesc::FLOAT);
        spec.attribute("volcast:device", std::string(name) == "a.exr" ? "llvmpipe" : "NVIDIA H100");
        ASSERT_TRUE(out->open((dir / name).string(), spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image->pixels.data()));
        out->close();
    }
    const Image ra = volcast::compare::read_image(dir / "a.exr"), rb = volcast::compare::read_image(dir / "b.exr");
    EXPECT_EQ(ra.pixels, a.pixels);
    const auto c = compare_images(ra, rb, {}, Thresholds{});
    EXPECT_FLOAT_EQ(float(c.channels[2].max_abs), 0.4f);
    ASSERT_EQ(c.notes.size(), 1u);
    EXPECT_NE(c.notes[0].find("different device"), std::string::npos);
    const double scale = volcast::compare::write_difference_image(ra, rb, {}, dir / "diff.png");
    EXPECT_FLOAT_EQ(float(scale), 0.4f);
    auto in = OIIO::ImageInput::open((dir / "diff.png").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, kSize + 16);  // the image, a gap and the colour bar
    std::vector<unsigned char> px(std::size_t(in->spec().width) * kSize * 3);
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    auto pixel = [&](int x, int y) { return &px[(std::size_t(y) * std::size_t(kSize + 16) + std::size_t(x)) * 3]; };
    EXPECT_EQ(pixel(5, 6)[0], 255);  // the largest difference is white
    EXPECT_EQ(pixel(5, 6)[1], 255);
    EXPECT_EQ(pixel(0, 0)[0], 0);  // equal is black
    EXPECT_THROW(volcast::compare::read_image(dir / "none.exr"), volcast::InputError);
    fs::remove_all(dir);
}

}  // namespace
