#pragma once
// Image comparison for golden-image tests: two images (EXR, PNG, anything OpenImageIO reads) channel by
// channel, with the thresholds of OpenImageIO's idiff, and a false-colour picture of the difference.
// Values are compared as stored (PNG as its 8-bit codes scaled to [0, 1], not linearized).
#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace volcast::compare {

struct Image {
    std::filesystem::path path;
    int width = 0;
    int height = 0;
    std::vector<std::string> channels;
    std::vector<float> pixels;                    // interleaved, channels.size() per pixel
    std::map<std::string, std::string> metadata;  // the "volcast:*" header entries, keys without the prefix
};

// Throws InputError naming the file when it cannot be read as an image.
Image read_image(const std::filesystem::path& path);

// idiff's rules: a pixel fails where any compared channel differs by more than `fail` (warns past
// `warn`); the comparison fails when more than fail_percent % of the pixels fail, or any pixel differs
// by more than hard_fail; it warns likewise.
struct Thresholds {
    double fail = 1e-6;
    double fail_percent = 0.0;
    double hard_fail = std::numeric_limits<double>::infinity();
    double warn = 1e-6;
    double warn_percent = 0.0;
};

struct ChannelStats {
    std::string name;
    double rmse = 0.0;                                      // over the pixels finite in both
    double psnr = std::numeric_limits<double>::infinity();  // dB against a peak of 1
    double max_abs = 0.0;
    int max_x = 0, max_y = 0;
    std::size_t nonfinite_mismatches = 0;  // NaN or an infinity on one side only, or opposite infinities
};

enum class Verdict { pass, warn, fail };
const char* to_string(Verdict verdict);

struct Comparison {
    int width = 0, height = 0;
    std::vector<ChannelStats> channels;
    // SSIM (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5, peak 1) of the luminance when R, G and B are
    // compared, else of the first channel compared; over the finite pixels.
    double ssim = 1.0;
    std::string ssim_of;
    std::size_t failing = 0;  // pixels past `fail` (a non-finite mismatch is past every threshold)
    std::size_t warning = 0;  // pixels past `warn`
    double max_abs = 0.0;
    int max_x = 0, max_y = 0;
    std::string max_channel;
    Verdict verdict = Verdict::pass;
    std::vector<std::string> notes;  // e.g. the two were rendered on different devices
};

// `channels`: the names to compare, in order; empty: every channel of `a`. Throws InputError when the
// sizes differ or a channel is missing from either image, saying which.
Comparison compare_images(const Image& a, const Image& b, const std::vector<std::string>& channels,
                          const Thresholds& thresholds);

// A false-colour PNG of the per-pixel difference (the largest over the compared channels), from black
// (equal) through purple and orange to white (`scale`, or the largest difference when `scale` <= 0), with a
// colour bar of that range along the right edge; non-finite mismatches are bright green. Returns the scale.
double write_difference_image(const Image& a, const Image& b, const std::vector<std::string>& channels,
                              const std::filesystem::path& path, double scale = 0.0);

}  // namespace volcast::compare
