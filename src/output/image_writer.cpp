#include "output/image_writer.h"

#include <Imath/half.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "core/hash.h"
#include "core/text.h"

namespace volcast::output {
namespace {

// This machine's name as it goes into temporary names: letters, digits, '.' and '_' only (a '-' would
// make the name ambiguous to read back), at most 32 of them.
std::string host_tag() {
    char name[256] = {};
    if (::gethostname(name, sizeof name - 1) != 0) return "host";
    std::string tag;
    for (const char* c = name; *c && tag.size() < 32; ++c) {
        const bool plain =
            (*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') || *c == '.' || *c == '_';
        tag += plain ? *c : '_';
    }
    return tag.empty() ? "host" : tag;
}

// kMaxTemporaryStem bytes of the target's stem (cut between UTF-8 characters), which leaves room for
// ".tmp-HOST-PID-N" and the extension under the 255-byte name limit of file systems.
std::string temporary_stem(const std::filesystem::path& path) {
    constexpr std::size_t kMaxTemporaryStem = 100;
    std::string stem = path.stem().string();
    stem.resize(utf8_floor(stem, kMaxTemporaryStem));
    return stem;
}

// A sibling of the target, so the final rename never crosses file systems. It keeps the extension
// because OpenImageIO picks the format from it, and names the machine and process writing it, so that a
// later --resume can tell a killed run's leftovers from another shard's write in progress.
std::filesystem::path temporary_sibling(const std::filesystem::path& path) {
    static std::atomic<unsigned> counter{0};
    const std::string name = "." + temporary_stem(path) + ".tmp-" + host_tag() + "-" + std::to_string(::getpid()) +
                             "-" + std::to_string(counter++) + path.extension().string();
    return path.parent_path() / name;
}

// The checksum of an image's pixels as they are stored: EXR channels as float32 after the rounding to
// half that half channels get, PNG as its bytes. Recorded in the header, checked by is_finished_frame.
std::string pixel_checksum(const void* pixels, std::size_t bytes) {
    ContentHash hash;
    hash.add(pixels, bytes);
    return hash.hex();
}

struct Pixels {
    OIIO::ImageSpec spec;
    std::vector<float> floats;         // EXR
    std::vector<unsigned char> bytes;  // PNG, 8-bit
    std::vector<std::uint16_t> words;  // PNG, 16-bit
    // What a checksum and the encoder read: the one vector in use.
    const void* data() const {
        return !floats.empty()  ? static_cast<const void*>(floats.data())
               : !words.empty() ? static_cast<const void*>(words.data())
                                : static_cast<const void*>(bytes.data());
    }
    OIIO::TypeDesc type() const {
        return !floats.empty()  ? OIIO::TypeDesc::FLOAT
               : !words.empty() ? OIIO::TypeDesc::UINT16
                                : OIIO::TypeDesc::UINT8;
    }
};

const char* exr_compression(ExrCompression compression) {
    switch (compression) {
        case ExrCompression::none:
            return "none";
        case ExrCompression::rle:
            return "rle";
        case ExrCompression::zips:
            return "zips";
        case ExrCompression::zip:
            // Deflate at level 1: on a 512x512 RGBA half frame, files 6% larger than the default level's
            // and a third of its time, which on a CPU device is time the next frame's rays do not get.
            return "zip:1";
        case ExrCompression::piz:
            return "piz";
    }
    throw RuntimeError("internal: an EXR compression without a name");
}

Pixels exr_pixels(const Frame& frame, const WriteOptions& options) {
    std::vector<std::string> names = {"R", "G", "B", "A"};
    for (const auto& [name, plane] : frame.aovs) names.push_back(name);
    const std::size_t channels = names.size();
    Pixels px;
    px.spec = OIIO::ImageSpec(int(frame.width), int(frame.height), int(channels),
                              options.pixel_type == PixelType::float32 ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF);
    px.spec.channelnames = names;
    px.spec.alpha_channel = 3;
    // AOVs are measurements (depth, values): always full float.
    std::vector<OIIO::TypeDesc> formats(channels, px.spec.format);
    for (std::size_t c = 4; c < channels; ++c) formats[c] = OIIO::TypeDesc::FLOAT;
    px.spec.channelformats = formats;
    px.spec.attribute("compression", exr_compression(options.compression));
    if (options.world_to_camera)
        px.spec.attribute("worldToCamera", OIIO::TypeMatrix44, options.world_to_camera->data());
    if (options.world_to_ndc) px.spec.attribute("worldToNDC", OIIO::TypeMatrix44, options.world_to_ndc->data());
    const std::size_t n = std::size_t(frame.width) * frame.height;
    px.floats.resize(n * channels);
    // Half floats end at 65504: a brighter finite value is stored as the largest half, not as infinity.
    const float largest = options.pixel_type == PixelType::float32 ? std::numeric_limits<float>::max() : 65504.0f;
    for (std::size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 4; ++c)
            px.floats[i * channels + std::size_t(c)] = std::clamp(frame.rgba[i][c], -largest, largest);
        std::size_t c = 4;
        for (const auto& [name, plane] : frame.aovs) px.floats[i * channels + c++] = plane[i];
    }
    return px;
}

Pixels png_pixels(const Frame& frame, PixelType pixel_type) {
    const bool wide = pixel_type == PixelType::uint16;
    Pixels px;
    px.spec =
        OIIO::ImageSpec(int(frame.width), int(frame.height), 4, wide ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
    px.spec.alpha_channel = 3;
    px.spec.attribute("oiio:ColorSpace", "sRGB");
    // Our values are already straight alpha; without this OpenImageIO would un-premultiply them again.
    px.spec.attribute("oiio:UnassociatedAlpha", 1);
    const std::size_t n = std::size_t(frame.width) * frame.height;
    (wide ? px.words.resize(n * 4) : px.bytes.resize(n * 4));
    for (std::size_t i = 0; i < n; ++i) {
        const glm::vec4 c = frame.rgba[i];
        const float a = std::clamp(c.a, 0.0f, 1.0f);
        // PNG wants straight alpha: undo the premultiplication where there is coverage.
        const float inv = a > 0.0f ? 1.0f / a : 0.0f;
        if (wide) {
            for (int k = 0; k < 3; ++k) px.words[i * 4 + std::size_t(k)] = encode_srgb16(c[k] * inv);
            px.words[i * 4 + 3] = static_cast<std::uint16_t>(std::lround(a * 65535.0f));
        } else {
            for (int k = 0; k < 3; ++k) px.bytes[i * 4 + std::size_t(k)] = encode_srgb8(c[k] * inv);
            px.bytes[i * 4 + 3] = static_cast<unsigned char>(std::lround(a * 255.0f));
        }
    }
    return px;
}

}  // namespace

bool is_finished_frame(const std::filesystem::path& path, const std::string& scene_hash) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false;
    // As written: PNG alpha left straight, so the bytes read are the bytes stored.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path.string(), &config);
    if (!in) {
        (void)OIIO::geterror();  // a broken file is simply not trusted
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    const std::string expected = spec.get_string_attribute("volcast:pixels");
    if (spec.get_string_attribute("volcast:scene_hash") != scene_hash || expected.empty()) return false;
    const bool exr = image_format_of(path) == ImageFormat::exr;
    const std::size_t values = std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels);
    std::string actual;
    bool read = false;
    if (exr) {
        std::vector<float> pixels(values);
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data());
        if (read) actual = pixel_checksum(pixels.data(), pixels.size() * sizeof(float));
    } else if (spec.format == OIIO::TypeDesc::UINT16) {
        std::vector<std::uint16_t> pixels(values);
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT16, pixels.data());
        if (read) actual = pixel_checksum(pixels.data(), pixels.size() * sizeof(std::uint16_t));
    } else {
        std::vector<unsigned char> pixels(values);
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data());
        if (read) actual = pixel_checksum(pixels.data(), pixels.size());
    }
    if (!read) (void)in->geterror();  // truncated or corrupt: render it again
    return read && actual == expected;
}

std::size_t remove_stale_temporaries(const std::vector<std::filesystem::path>& targets) {
    // Per folder, the temporary-name prefixes and extensions of its targets.
    std::map<std::filesystem::path, std::set<std::pair<std::string, std::string>>> wanted;
    for (const auto& target : targets)
        wanted[target.parent_path()].insert({"." + temporary_stem(target) + ".tmp-", target.extension().string()});
    const std::string host = host_tag() + "-";
    std::size_t removed = 0;
    for (const auto& [folder, names] : wanted) {
        std::error_code ec;
        std::filesystem::directory_iterator it(folder.empty() ? std::filesystem::path(".") : folder, ec), end;
        for (; !ec && it != end; it.increment(ec)) {
            const std::string name = it->path().filename().string();
            for (const auto& [prefix, extension] : names) {
                if (!name.starts_with(prefix) || !name.ends_with(extension)) continue;
                // HOST-PID-N between them; only this machine's, and only of a process that is gone.
                const std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - extension.size());
                if (!middle.starts_with(host)) continue;
                const std::string pid_and_n = middle.substr(host.size());
                const std::size_t dash = pid_and_n.find('-');
                if (dash == std::string::npos || dash == 0) continue;
                const std::string pid_text = pid_and_n.substr(0, dash);
                if (pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) continue;
                const pid_t pid = pid_t(std::stol(pid_text));
                if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
                std::error_code removed_ec;
                if (std::filesystem::remove(it->path(), removed_ec)) ++removed;
                break;
            }
        }
    }
    return removed;
}

std::uint16_t encode_srgb16(float linear) {
    if (!(linear > 0.0f)) return 0;  // also NaN
    if (linear >= 1.0f) return 65535;
    const double v = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(double(linear), 1.0 / 2.4) - 0.055;
    return static_cast<std::uint16_t>(std::lround(v * 65535.0));
}

unsigned char encode_srgb8(float linear) {
    if (!(linear > 0.0f)) return 0;  // also NaN
    if (linear >= 1.0f) return 255;
    const double v = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(double(linear), 1.0 / 2.4) - 0.055;
    return static_cast<unsigned char>(std::lround(v * 255.0));
}

namespace {

// Writes `bytes` to `path` and makes sure they reached the file system: every short write, a failed
// flush or close (a full disk often shows only there) is an error.
void write_file(const std::filesystem::path& path, const std::vector<unsigned char>& bytes) {
    std::FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) throw RuntimeError(std::strerror(errno));
    const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
    const bool flushed = std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
    const int saved = errno;
    const bool closed = std::fclose(file) == 0;
    if (!wrote || !flushed || !closed) throw RuntimeError(std::strerror(saved ? saved : errno));
}

}  // namespace

void write_image(const Frame& frame, const std::filesystem::path& path, const WriteOptions& options) {
    // OpenImageIO picks its writer by the name's extension: it must say what the job decided.
    if (image_format_of(path) != options.format)
        throw InputError(path.string() + ": the name does not end in the image format's extension (" +
                         kImageExtensions + ")");
    const bool exr = options.format == ImageFormat::exr;
    std::error_code ec;
    if (!path.parent_path().empty()) {
        std::filesystem::create_directories(path.parent_path(), ec);
        if (ec)
            throw OutputError(path.string(),
                              "cannot create folder " + path.parent_path().string() + ": " + ec.message());
    }

    Pixels px = exr ? exr_pixels(frame, options) : png_pixels(frame, options.pixel_type);
    for (const auto& [key, value] : options.metadata) px.spec.attribute("volcast:" + key, value);
    if (exr) {
        // What a reader gets back: the half channels rounded as OpenEXR stores them (Imath's half, which
        // OpenImageIO converts with). Inline, not one convert_pixel_values call per value: 4 ms instead of
        // 15 ms for a 512x512 RGBA frame on the encoding thread.
        std::vector<float> stored = px.floats;
        const std::size_t channels = px.spec.channelformats.size();
        for (std::size_t c = 0; c < channels; ++c) {
            if (px.spec.channelformats[c] != OIIO::TypeDesc::HALF) continue;
            for (std::size_t i = c; i < stored.size(); i += channels) stored[i] = float(Imath::half(stored[i]));
        }
        px.spec.attribute("volcast:pixels", pixel_checksum(stored.data(), stored.size() * sizeof(float)));
    } else if (!px.words.empty()) {
        px.spec.attribute("volcast:pixels", pixel_checksum(px.words.data(), px.words.size() * sizeof(std::uint16_t)));
    } else {
        px.spec.attribute("volcast:pixels", pixel_checksum(px.bytes.data(), px.bytes.size()));
    }
    px.spec.attribute("Software", "volcast");

    // Encode in memory first: OpenImageIO's PNG writer does not report a full disk, so the bytes go to
    // the file through write_file, which checks every step.
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    auto out = OIIO::ImageOutput::create(path.string());
    auto fail = [&](const std::string& why) { throw OutputError(path.string(), "cannot write image: " + why); };
    if (!out) fail(OIIO::geterror());
    if (!out->supports("ioproxy") || !out->set_ioproxy(&memory)) fail("this OpenImageIO cannot encode to memory");
    if (!out->open(path.string(), px.spec)) fail(out->geterror());
    const bool encoded_ok = out->write_image(px.type(), px.data());
    if (!encoded_ok) fail(out->geterror());
    if (!out->close()) fail(out->geterror());
    out.reset();

    const std::filesystem::path temp = temporary_sibling(path);
    try {
        write_file(temp, encoded);
    } catch (const RuntimeError& e) {
        std::filesystem::remove(temp, ec);
        fail(e.what());
    }
    std::filesystem::rename(temp, path, ec);
    if (ec) {
        const std::string why = ec.message();
        std::filesystem::remove(temp, ec);
        fail(why);
    }
}

}  // namespace volcast::output
