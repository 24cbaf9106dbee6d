#include "compare/image_compare.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace volcast::compare {
namespace {

// The difference of two stored values: 0 where both are NaN or the same infinity; infinite where only
// one is finite or they are opposite infinities (a non-finite mismatch); else |a - b|.
double difference(float a, float b) {
    if (std::isnan(a) && std::isnan(b)) return 0.0;
    if (std::isinf(a) && std::isinf(b) && (a > 0) == (b > 0)) return 0.0;
    if (!std::isfinite(a) || !std::isfinite(b)) return std::numeric_limits<double>::infinity();
    return std::abs(double(a) - double(b));
}

std::vector<int> channel_indices(const Image& image, const std::vector<std::string>& names, const char* which) {
    std::vector<int> indices;
    for (const std::string& name : names) {
        const auto it = std::find(image.channels.begin(), image.channels.end(), name);
        if (it == image.channels.end()) {
            std::string have;
            for (const auto& c : image.channels) have += (have.empty() ? "" : ",") + c;
            throw InputError(image.path.string() + " (" + which + "): no channel \"" + name + "\" (it has " + have +
                             ")");
        }
        indices.push_back(int(it - image.channels.begin()));
    }
    return indices;
}

// One plane of an image, as doubles (NaN where not finite).
std::vector<double> plane(const Image& image, const std::vector<int>& indices, bool luminance) {
    const std::size_t n = std::size_t(image.width) * std::size_t(image.height);
    const std::size_t stride = image.channels.size();
    std::vector<double> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        const float* px = &image.pixels[i * stride];
        const double v = luminance ? 0.2126 * px[indices[0]] + 0.7152 * px[indices[1]] + 0.0722 * px[indices[2]]
                                   : double(px[indices[0]]);
        out[i] = std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
    }
    return out;
}

// Gaussian blur (11 taps, sigma 1.5) of a plane, 'valid' region only: (w - 10) x (h - 10), or the plain
// mean of everything when the image is smaller than the window. NaN propagates.
std::vector<double> blur(const std::vector<double>& in, int w, int h, int& ow, int& oh) {
    constexpr int kRadius = 5;
    std::array<double, 2 * kRadius + 1> g{};
    double sum = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
        const double k = double(i) - kRadius;
        g[i] = std::exp(-0.5 * k * k / (1.5 * 1.5));
        sum += g[i];
    }
    for (double& v : g) v /= sum;
    if (w < 2 * kRadius + 1 || h < 2 * kRadius + 1) {
        ow = oh = 1;
        double mean = 0.0;
        for (double v : in) mean += v;
        return {mean / double(in.size())};
    }
    ow = w - 2 * kRadius;
    oh = h - 2 * kRadius;
    std::vector<double> rows(std::size_t(ow) * std::size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < ow; ++x) {
            double v = 0.0;
            for (int k = 0; k <= 2 * kRadius; ++k)
                v += g[std::size_t(k)] * in[std::size_t(y) * std::size_t(w) + std::size_t(x + k)];
            rows[std::size_t(y) * std::size_t(ow) + std::size_t(x)] = v;
        }
    std::vector<double> out(std::size_t(ow) * std::size_t(oh));
    for (int y = 0; y < oh; ++y)
        for (int x = 0; x < ow; ++x) {
            double v = 0.0;
            for (int k = 0; k <= 2 * kRadius; ++k)
                v += g[std::size_t(k)] * rows[std::size_t(y + k) * std::size_t(ow) + std::size_t(x)];
            out[std::size_t(y) * std::size_t(ow) + std::size_t(x)] = v;
        }
    return out;
}

// Mean SSIM over the windows whose pixels are all finite (1 when there are none).
double ssim(const std::vector<double>& a, const std::vector<double>& b, int w, int h) {
    const std::size_t n = a.size();
    std::vector<double> aa(n), bb(n), ab(n);
    for (std::size_t i = 0; i < n; ++i) {
        aa[i] = a[i] * a[i];
        bb[i] = b[i] * b[i];
        ab[i] = a[i] * b[i];
    }
    int ow = 0, oh = 0;
    const auto ma = blur(a, w, h, ow, oh), mb = blur(b, w, h, ow, oh);
    const auto saa = blur(aa, w, h, ow, oh), sbb = blur(bb, w, h, ow, oh), sab = blur(ab, w, h, ow, oh);
    constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    double total = 0.0;
    std::size_t windows = 0;
    for (std::size_t i = 0; i < ma.size(); ++i) {
        const double va = saa[i] - ma[i] * ma[i], vb = sbb[i] - mb[i] * mb[i], cov = sab[i] - ma[i] * mb[i];
        const double s =
            ((2 * ma[i] * mb[i] + c1) * (2 * cov + c2)) / ((ma[i] * ma[i] + mb[i] * mb[i] + c1) * (va + vb + c2));
        if (std::isfinite(s)) {
            total += s;
            ++windows;
        }
    }
    return windows ? total / double(windows) : 1.0;
}

}  // namespace

const char* to_string(Verdict verdict) {
    switch (verdict) {
        case Verdict::pass:
            return "PASS";
        case Verdict::warn:
            return "WARNING";
        case Verdict::fail:
            return "FAILURE";
    }
    return "";
}

Image read_image(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(path.string() + ": " + (std::filesystem::exists(path, ec) ? "not a file" : "not found"));
    // PNG alpha as stored: compare what is in the file, not a premultiplied version of it.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path.string(), &config);
    if (!in) throw InputError(path.string() + ": cannot read as an image (" + OIIO::geterror() + ")");
    const OIIO::ImageSpec& spec = in->spec();
    Image image;
    image.path = path;
    image.width = spec.width;
    image.height = spec.height;
    image.channels = spec.channelnames;
    image.pixels.resize(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels));
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
        throw InputError(path.string() + ": cannot read its pixels (" + in->geterror() + ")");
    for (const auto& attribute : spec.extra_attribs) {
        const std::string name = attribute.name().string();
        if (name.rfind("volcast:", 0) == 0) image.metadata[name.substr(8)] = attribute.get_string();
    }
    return image;
}

Comparison compare_images(const Image& a, const Image& b, const std::vector<std::string>& channels,
                          const Thresholds& thresholds) {
    if (a.width != b.width || a.height != b.height)
        throw InputError("the images differ in size: " + a.path.string() + " is " + std::to_string(a.width) + "x" +
                         std::to_string(a.height) + ", " + b.path.string() + " is " + std::to_string(b.width) + "x" +
                         std::to_string(b.height));
    const std::vector<std::string> names = channels.empty() ? a.channels : channels;
    const std::vector<int> ia = channel_indices(a, names, "first"), ib = channel_indices(b, names, "second");
    Comparison c;
    c.width = a.width;
    c.height = a.height;
    const std::size_t n = std::size_t(a.width) * std::size_t(a.height);
    const std::size_t sa = a.channels.size(), sb = b.channels.size();
    std::vector<double> sums(names.size(), 0.0);
    std::vector<std::size_t> finite(names.size(), 0);
    c.channels.resize(names.size());
    for (std::size_t k = 0; k < names.size(); ++k) c.channels[k].name = names[k];
    bool hard = false;
    for (std::size_t i = 0; i < n; ++i) {
        double worst = 0.0;
        for (std::size_t k = 0; k < names.size(); ++k) {
            const float va = a.pixels[i * sa + std::size_t(ia[k])], vb = b.pixels[i * sb + std::size_t(ib[k])];
            const double d = difference(va, vb);
            ChannelStats& s = c.channels[k];
            if (std::isinf(d)) {
                ++s.nonfinite_mismatches;
            } else if (std::isfinite(va) && std::isfinite(vb)) {
                sums[k] += d * d;
                ++finite[k];
            }
            if (d > s.max_abs) {
                s.max_abs = d;
                s.max_x = int(i % std::size_t(a.width));
                s.max_y = int(i / std::size_t(a.width));
            }
            if (d > c.max_abs) {
                c.max_abs = d;
                c.max_x = s.max_x;
                c.max_y = s.max_y;
                c.max_channel = names[k];
            }
            worst = std::max(worst, d);
        }
        c.failing += worst > thresholds.fail;
        c.warning += worst > thresholds.warn;
        hard = hard || worst > thresholds.hard_fail;
    }
    for (std::size_t k = 0; k < names.size(); ++k) {
        ChannelStats& s = c.channels[k];
        s.rmse = finite[k] ? std::sqrt(sums[k] / double(finite[k])) : 0.0;
        s.psnr = s.rmse > 0.0 ? -20.0 * std::log10(s.rmse) : std::numeric_limits<double>::infinity();
    }
    // SSIM of the luminance, or of the first channel.
    constexpr std::array<const char*, 3> kRgb = {"R", "G", "B"};
    const bool rgb = std::all_of(kRgb.begin(), kRgb.end(), [&](const char* name) {
        return std::find(names.begin(), names.end(), name) != names.end();
    });
    const std::vector<std::string> ssim_names =
        rgb ? std::vector<std::string>{"R", "G", "B"} : std::vector<std::string>{names.front()};
    c.ssim_of = rgb ? "luminance" : names.front();
    c.ssim = ssim(plane(a, channel_indices(a, ssim_names, "first"), rgb),
                  plane(b, channel_indices(b, ssim_names, "second"), rgb), a.width, a.height);

    const double percent = n ? 100.0 * double(c.failing) / double(n) : 0.0;
    const double warn_percent = n ? 100.0 * double(c.warning) / double(n) : 0.0;
    c.verdict = hard || percent > thresholds.fail_percent ? Verdict::fail
                : warn_percent > thresholds.warn_percent  ? Verdict::warn
                                                          : Verdict::pass;
    for (const char* key : {"device", "version"}) {
        const auto ka = a.metadata.find(key), kb = b.metadata.find(key);
        if (ka != a.metadata.end() && kb != b.metadata.end() && ka->second != kb->second)
            c.notes.push_back(std::string("rendered with a different ") + key + ": \"" + ka->second + "\" and \"" +
                              kb->second + "\"");
    }
    return c;
}

double write_difference_image(const Image& a, const Image& b, const std::vector<std::string>& channels,
                              const std::filesystem::path& path, double scale) {
    const std::vector<std::string> names = channels.empty() ? a.channels : channels;
    const std::vector<int> ia = channel_indices(a, names, "first"), ib = channel_indices(b, names, "second");
    const std::size_t n = std::size_t(a.width) * std::size_t(a.height);
    std::vector<double> d(n, 0.0);
    double largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < names.size(); ++k)
            d[i] = std::max(d[i], difference(a.pixels[i * a.channels.size() + std::size_t(ia[k])],
                                             b.pixels[i * b.channels.size() + std::size_t(ib[k])]));
        if (std::isfinite(d[i])) largest = std::max(largest, d[i]);
    }
    if (!(scale > 0.0)) scale = largest > 0.0 ? largest : 1.0;
    // black -> purple -> orange -> white, by t in [0, 1]
    auto colour = [](double t) {
        static constexpr std::array<std::array<double, 3>, 4> stops = {
            {{0.0, 0.0, 0.0}, {0.45, 0.1, 0.6}, {1.0, 0.55, 0.1}, {1.0, 1.0, 1.0}}};
        t = std::clamp(t, 0.0, 1.0) * 3.0;
        const std::size_t s = std::min<std::size_t>(std::size_t(t), 2);
        const double f = t - double(s);
        std::array<unsigned char, 3> rgb{};
        for (int c = 0; c < 3; ++c)
            rgb[std::size_t(c)] = static_cast<unsigned char>(
                std::lround(255.0 * (stops[s][std::size_t(c)] * (1.0 - f) + stops[s + 1][std::size_t(c)] * f)));
        return rgb;
    };
    constexpr int kBar = 12, kGap = 4;
    const int width = a.width + kGap + kBar, height = a.height;
    std::vector<unsigned char> pixels(std::size_t(width) * std::size_t(height) * 3, 40);
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            const double v = d[std::size_t(y) * std::size_t(a.width) + std::size_t(x)];
            const std::array<unsigned char, 3> rgb =
                std::isinf(v) ? std::array<unsigned char, 3>{0, 255, 0} : colour(v / scale);
            std::copy(rgb.begin(), rgb.end(), &pixels[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3]);
        }
    for (int y = 0; y < height; ++y) {
        const auto rgb = colour(height > 1 ? 1.0 - double(y) / double(height - 1) : 1.0);  // 0 at the bottom
        for (int x = a.width + kGap; x < width; ++x)
            std::copy(rgb.begin(), rgb.end(), &pixels[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3]);
    }
    // Written beside the target and renamed over it: no half-written picture is ever left.
    const std::filesystem::path temporary =
        path.parent_path() /
        ("." + path.stem().string() + ".tmp-" + std::to_string(::getpid()) + path.extension().string());
    auto out = OIIO::ImageOutput::create(temporary.string());
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("volcast:difference_scale", std::to_string(scale));
    const bool written = out && out->open(temporary.string(), spec) &&
                         out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) && out->close();
    std::error_code ec;
    if (written) std::filesystem::rename(temporary, path, ec);
    if (!written || ec) {
        const std::string why = !written ? (out ? out->geterror() : OIIO::geterror()) : ec.message();
        std::filesystem::remove(temporary, ec);
        throw OutputError(path.string(), "cannot write the difference image: " + why);
    }
    return scale;
}

}  // namespace volcast::compare
