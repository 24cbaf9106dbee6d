#include "volume/payload.h"

#include <bzlib.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <system_error>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "core/error.h"
#include "core/text.h"

namespace volcast::volume {
namespace {

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

File open_for_reading(const std::filesystem::path& file, const char* format) {
    check_regular_file(file, format);
    File f(std::fopen(file.c_str(), "rb"));
    if (!f) throw VolumeError(file.string(), std::nullopt, "cannot open: " + std::generic_category().message(errno));
    return f;
}

}  // namespace

TextHeader read_text_header(const std::filesystem::path& file, bool (*is_last)(const std::string& line),
                            const char* format) {
    File f = open_for_reading(file, format);
    TextHeader header;
    std::string line;
    std::uint64_t position = 0;
    for (int c = 0;;) {
        c = std::fgetc(f.get());
        if (c == EOF) break;
        ++position;
        if (position > kMaxHeaderBytes)
            throw VolumeError(file.string(), std::nullopt,
                              std::string("no end of the ") + format + " header within its first 1 MiB");
        if (c != '\n') {
            line += char(c);
            continue;
        }
        if (!line.empty() && line.back() == '\r') line.pop_back();
        header.lines.push_back(line);
        const bool last = is_last(line);
        line.clear();
        if (last) {
            header.data_offset = position;
            return header;
        }
    }
    // The end of the file ends the header too (a detached header needs no blank line after its last field).
    if (!line.empty()) header.lines.push_back(line);
    header.data_offset = position;
    return header;
}

std::vector<std::byte> read_payload(const std::filesystem::path& file, std::uint64_t offset, std::uint64_t bytes,
                                    Encoding encoding, const char* format) {
    const std::string name = file.string();
    File f = open_for_reading(file, format);
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(file, ec);
    if (ec) throw VolumeError(name, std::nullopt, "cannot read its size: " + ec.message());
    if (offset > size)
        throw VolumeError(name, std::nullopt,
                          "the data should start at byte " + std::to_string(offset) + ", past the end of the " +
                              std::to_string(size) + "-byte file");
    if (fseeko(f.get(), static_cast<off_t>(offset), SEEK_SET) != 0)
        throw VolumeError(name, offset, "cannot seek: " + std::generic_category().message(errno));

    std::vector<std::byte> out;
    if (encoding == Encoding::raw) {
        if (size - offset != bytes)
            throw VolumeError(name, offset,
                              "the header's voxels need " + std::to_string(bytes) +
                                  " bytes of data here, the file has " + std::to_string(size - offset));
        out.resize(static_cast<std::size_t>(bytes));
        if (std::fread(out.data(), 1, out.size(), f.get()) != out.size())
            throw VolumeError(name, offset, "the file ended early (read error)");
        return out;
    }

    // A stream decoded into a buffer that grows as data arrives, with one byte of room past the expected
    // size so that a stream that would decode beyond it shows itself.
    std::vector<unsigned char> in(std::size_t{1} << 16);
    constexpr std::uint64_t kGrowth = std::uint64_t{64} << 20;
    const auto refill = [&](std::size_t produced) {
        const std::size_t got = std::fread(in.data(), 1, in.size(), f.get());
        if (got == 0)
            throw VolumeError(name, offset,
                              "the compressed data ends after decompressing to " + std::to_string(produced) + " of " +
                                  std::to_string(bytes) + " bytes (cut off?)");
        return got;
    };
    const auto grow = [&]() {
        const std::size_t at = out.size();
        if (at > bytes)
            throw VolumeError(name, offset,
                              "the compressed data decompresses beyond the " + std::to_string(bytes) +
                                  " bytes the header's voxels need");
        // Doubling from 1 MiB, in steps of at most 64 MiB: a lying header costs about what the stream holds.
        const std::uint64_t more =
            std::min<std::uint64_t>({kGrowth, std::max<std::uint64_t>(std::uint64_t{1} << 20, at), bytes + 1 - at});
        out.resize(at + static_cast<std::size_t>(more));
        return std::pair{out.data() + at, static_cast<std::size_t>(more)};
    };
    const auto check_size = [&](std::uint64_t produced) {
        if (produced != bytes)
            throw VolumeError(name, offset,
                              produced > bytes ? "the compressed data decompresses beyond the " +
                                                     std::to_string(bytes) + " bytes the header's voxels need"
                                               : "the compressed data decompresses to " + std::to_string(produced) +
                                                     " bytes, but the header's voxels need " + std::to_string(bytes));
        out.resize(static_cast<std::size_t>(bytes));
    };

    if (encoding == Encoding::bzip2) {
        bz_stream b{};
        if (BZ2_bzDecompressInit(&b, 0, 0) != BZ_OK)
            throw VolumeError(name, offset, "cannot start decompressing bzip2: out of memory");
        struct End {
            bz_stream* b;
            ~End() { BZ2_bzDecompressEnd(b); }
        } end{&b};
        const auto total = [&] { return (std::uint64_t(b.total_out_hi32) << 32) | b.total_out_lo32; };
        for (int status = BZ_OK; status != BZ_STREAM_END;) {
            if (b.avail_in == 0) {
                b.avail_in = static_cast<unsigned>(refill(std::size_t(total())));
                b.next_in = reinterpret_cast<char*>(in.data());
            }
            if (b.avail_out == 0) {
                const auto [room, length] = grow();
                b.next_out = reinterpret_cast<char*>(room);
                b.avail_out = static_cast<unsigned>(length);
            }
            status = BZ2_bzDecompress(&b);
            if (status != BZ_OK && status != BZ_STREAM_END)
                throw VolumeError(name, offset + ((std::uint64_t(b.total_in_hi32) << 32) | b.total_in_lo32),
                                  "corrupt bzip2 data (libbz2 error " + std::to_string(status) + ")");
        }
        check_size(total());
        return out;
    }

    z_stream z{};
    if (inflateInit2(&z, 15 + 32) != Z_OK) throw VolumeError(name, offset, "cannot start inflating: out of memory");
    struct End {
        z_stream* z;
        ~End() { inflateEnd(z); }
    } end{&z};
    for (int status = Z_OK; status != Z_STREAM_END;) {
        if (z.avail_in == 0) {
            z.avail_in = static_cast<uInt>(refill(std::size_t(z.total_out)));
            z.next_in = in.data();
        }
        if (z.avail_out == 0) {
            const auto [room, length] = grow();
            z.next_out = reinterpret_cast<Bytef*>(room);
            z.avail_out = static_cast<uInt>(length);
        }
        status = inflate(&z, Z_NO_FLUSH);
        if (status != Z_OK && status != Z_STREAM_END && status != Z_BUF_ERROR)
            throw VolumeError(name, offset + z.total_in,
                              std::string("corrupt compressed data: ") + (z.msg ? z.msg : "inflate failed"));
    }
    check_size(z.total_out);
    return out;
}

std::filesystem::path detached_data_file(const std::filesystem::path& header, const std::string& name,
                                         const std::string& key) {
    const std::filesystem::path relative(name);
    auto refuse = [&](const std::string& why) {
        throw VolumeError(header.string(), std::nullopt, key + " \"" + name + "\": " + why);
    };
    if (name.empty()) refuse("an empty file name");
    if (relative.is_absolute()) refuse("an absolute path; a detached data file must lie beside its header");
    for (const auto& part : relative)
        if (part == "..") refuse("\"..\" would leave the header's folder");
    std::filesystem::path file = header.parent_path() / relative;
    std::error_code ec;
    const auto status = std::filesystem::status(file, ec);
    if (status.type() == std::filesystem::file_type::not_found) refuse("no such file beside the header");
    if (status.type() != std::filesystem::file_type::regular) refuse("not a regular file (a folder, FIFO or device)");
    // A symbolic link beside the header may point anywhere: what it reaches must lie in the folder too.
    const auto folder =
        std::filesystem::weakly_canonical(header.parent_path().empty() ? "." : header.parent_path(), ec);
    const auto target = std::filesystem::weakly_canonical(file, ec);
    const auto [mismatch, rest] = std::mismatch(folder.begin(), folder.end(), target.begin(), target.end());
    if (ec || mismatch != folder.end()) refuse("it leads out of the header's folder (a symbolic link)");
    return file;
}

std::string trim_blanks(const std::string& text) {
    const auto first = text.find_first_not_of(" \t");
    if (first == std::string::npos) return "";
    return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

std::optional<std::vector<double>> parse_numbers(const std::string& text, bool nan_allowed) {
    std::istringstream in(text);
    std::vector<double> out;
    for (std::string word; in >> word;) {
        if (nan_allowed && ascii_lowercase(word) == "nan") {
            out.push_back(NAN);
            continue;
        }
        double v = 0;
        const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
        if (ec != std::errc() || end != word.data() + word.size()) return std::nullopt;
        out.push_back(v);
    }
    return out;
}

std::optional<std::uint64_t> parse_count(const std::string& text) {
    const auto v = parse_numbers(text);
    if (!v || v->size() != 1 || !((*v)[0] >= 0) || (*v)[0] != std::floor((*v)[0]) || (*v)[0] >= 1.8e19)
        return std::nullopt;
    return std::uint64_t((*v)[0]);
}

std::vector<std::filesystem::path> header_and_data(const std::filesystem::path& header, const HeaderLayout& layout) {
    std::vector<std::filesystem::path> files{header};
    if (layout.data != header) files.push_back(layout.data);
    return files;
}

Volume read_laid_out_volume(const std::filesystem::path& file, const HeaderLayout& layout, const char* format,
                            const ShapeCheck& check, std::optional<double> nan) {
    const std::string name = file.string();
    check_spacing(layout.spacing, name);
    const std::size_t width = voxel_size(layout.type);
    const std::size_t count = checked_voxel_count(layout.dims, width, name);
    if (check) check({layout.dims, layout.type});
    Volume volume;
    volume.dims = layout.dims;
    volume.spacing = layout.spacing;
    volume.type = layout.type;
    volume.origin = name;
    volume.voxels = read_payload(layout.data, layout.offset, std::uint64_t(count) * width, layout.encoding, format);
    to_host_byte_order(volume.voxels, width, layout.endian);
    volume.frame = layout.frame;
    if (layout.frame) volume.frame_origin = layout.frame_origin;
    finish_volume(volume, nan);
    return volume;
}

std::optional<glm::dmat3> ras_frame(glm::dmat3 axes, bool flip_x, bool flip_y) {
    for (int a = 0; a < 3; ++a) {
        if (flip_x) axes[a].x = -axes[a].x;
        if (flip_y) axes[a].y = -axes[a].y;
        const double length = glm::length(axes[a]);
        if (!(length > 0.0) || !std::isfinite(length)) return std::nullopt;
        axes[a] /= length;
    }
    if (!(std::abs(glm::determinant(axes)) > 1e-6)) return std::nullopt;
    return axes;
}

}  // namespace volcast::volume
