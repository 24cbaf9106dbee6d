// NIfTI-1 single files (.nii, .nii.gz) holding one 3-D volume. Field offsets follow nifti1.h; every
// header complaint names the byte offset of the field, so a user can check it with a hex dump.
// The affine (qform / sform) is deliberately not applied: the scene contract centres the box on the
// origin and orders voxels by index, so only dims, spacing and scaling matter here.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "volume/registry.h"
#include "volume/volume.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

namespace volcast::volume {
namespace {

constexpr std::size_t header_bytes = 348;         // sizeof(nifti_1_header)
constexpr std::size_t nifti2_header_bytes = 540;  // sizeof(nifti_2_header)
constexpr std::size_t at_sizeof_hdr = 0;          // int32 in both versions: the byte-order mark
constexpr std::size_t at_magic = 344;             // NIfTI-1: char magic[4]
constexpr std::size_t at_magic2 = 4;              // NIfTI-2: char magic[8]

// Where a version keeps the fields we read, and how wide they are: NIfTI-2 (nifti2.h) widened dim and
// vox_offset to int64, the reals to double and the form codes to int32, and moved every field.
struct Layout {
    int version;
    std::size_t header, dim, datatype, pixdim, vox_offset, scl_slope, scl_inter, qform_code, sform_code, quatern_b,
        srow_x;
    std::uint64_t min_vox_offset;  // the header and the 4-byte extension flag
};
constexpr Layout kNifti1{1, header_bytes, 40, 70, 76, 108, 112, 116, 252, 254, 256, 280, 352};
constexpr Layout kNifti2{2, nifti2_header_bytes, 16, 12, 104, 168, 176, 184, 344, 348, 352, 400, 544};

constexpr Endian host_endian = std::endian::native == std::endian::little ? Endian::little : Endian::big;

struct GzCloser {
    void operator()(gzFile_s* f) const { gzclose(f); }
};
using GzFile = std::unique_ptr<gzFile_s, GzCloser>;

// The header's bytes (348 or 540), the byte order they were written in and the version's layout.
struct Header {
    std::array<std::byte, nifti2_header_bytes> bytes{};
    Endian endian = host_endian;
    const Layout* layout = &kNifti1;
    bool pair = false;  // magic "ni1" / "ni2": a .hdr whose voxels are in the .img beside it
    // No magic: an Analyze 7.5 .hdr (NIfTI-1's ancestor: the same sizes, spacing, type and vox_offset, the
    // scale factor where scl_slope is, but no orientation: bytes 252.. hold other fields).
    bool analyze = false;

    template <class T>
    T get(std::size_t at) const {
        std::array<std::byte, sizeof(T)> field;
        std::memcpy(field.data(), bytes.data() + at, sizeof(T));
        to_host_byte_order(field, sizeof(T), endian);
        T value;
        std::memcpy(&value, field.data(), sizeof(T));
        return value;
    }
    bool wide() const { return layout->version == 2; }
    // dim[n] and pixdim[n] with their byte offsets, and the other fields, whatever the version's widths.
    std::size_t dim_at(int n) const { return layout->dim + (wide() ? 8 : 2) * std::size_t(n); }
    std::int64_t dim(int n) const { return wide() ? get<std::int64_t>(dim_at(n)) : get<std::int16_t>(dim_at(n)); }
    std::size_t pixdim_at(int n) const { return layout->pixdim + (wide() ? 8 : 4) * std::size_t(n); }
    double real(std::size_t at) const { return wide() ? get<double>(at) : double(get<float>(at)); }
    double pixdim(int n) const { return real(pixdim_at(n)); }
    double vox_offset() const {
        return wide() ? double(get<std::int64_t>(layout->vox_offset)) : double(get<float>(layout->vox_offset));
    }
    int form_code(std::size_t at) const { return wide() ? get<std::int32_t>(at) : get<std::int16_t>(at); }
    std::size_t srow_at(int row, int column) const {
        return layout->srow_x + (wide() ? 8 : 4) * std::size_t(4 * row + column);
    }
    std::size_t quatern_at(int i) const { return layout->quatern_b + (wide() ? 8 : 4) * std::size_t(i); }
};

std::optional<VoxelType> voxel_type_from_nifti(std::int16_t code) {
    switch (code) {
        case 2:
            return VoxelType::uint8;
        case 4:
            return VoxelType::int16;
        case 8:
            return VoxelType::int32;
        case 16:
            return VoxelType::float32;
        case 64:
            return VoxelType::float64;
        case 256:
            return VoxelType::int8;
        case 512:
            return VoxelType::uint16;
        case 768:
            return VoxelType::uint32;
        default:
            return std::nullopt;
    }
}

// Names for the NIfTI datatypes we reject, so the message says what the file holds.
const char* nifti_type_name(std::int16_t code) {
    switch (code) {
        case 0:
            return "unknown";
        case 1:
            return "binary";
        case 32:
            return "complex64";
        case 128:
            return "RGB24";
        case 1024:
            return "int64";
        case 1280:
            return "uint64";
        case 1536:
            return "float128";
        case 1792:
            return "complex128";
        case 2048:
            return "complex256";
        case 2304:
            return "RGBA32";
        default:
            return "not a NIfTI-1 datatype";
    }
}

std::string printable(const std::byte* bytes, std::size_t n) {
    std::string text;
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<unsigned char>(bytes[i]);
        if (c >= 0x20 && c < 0x7f && c != '\\' && c != '"') {
            text += static_cast<char>(c);
        } else {
            static constexpr char hex[] = "0123456789abcdef";
            text += "\\x";
            text += hex[c >> 4];
            text += hex[c & 15];
        }
    }
    return text;
}

// Reads from a .nii or .nii.gz (zlib reads plain files transparently) and keeps count of the
// decompressed bytes, because for .gz that count is the only file size there is.
class Reader {
public:
    explicit Reader(const std::filesystem::path& file) : path_(file), name_(file.string()) {
        check_regular_file(file, "NIfTI");
        errno = 0;
        file_.reset(gzopen(name_.c_str(), "rb"));
        if (!file_) {
            throw VolumeError(
                name_, std::nullopt,
                std::string("cannot open: ") + (errno != 0 ? std::generic_category().message(errno) : "out of memory"));
        }
        gzbuffer(file_.get(), 1u << 18);  // fewer, larger reads for big volumes
    }

    // Reads up to n bytes; returns how many arrived (fewer only at the end of the data).
    std::uint64_t read(void* into, std::uint64_t n) {
        auto* out = static_cast<unsigned char*>(into);
        std::uint64_t got = 0;
        while (got < n) {
            constexpr std::uint64_t chunk = 1u << 30;  // gzread counts in unsigned int
            const auto want = static_cast<unsigned>(std::min(n - got, chunk));
            const int r = gzread(file_.get(), out + got, want);
            if (r < 0) {
                position_ += got;
                fail_read();
            }
            got += static_cast<std::uint64_t>(r);
            if (static_cast<unsigned>(r) < want) break;
        }
        position_ += got;
        return got;
    }

    // "is 1000 bytes" or "decompresses to 1000 bytes", for size messages.
    std::string size_phrase(std::uint64_t bytes) const {
        const bool compressed = gzdirect(file_.get()) == 0;
        return (compressed ? "decompresses to " : "is ") + std::to_string(bytes) + " bytes";
    }

    // The length of a plain regular file, known before any voxel is read; none for a .gz (only
    // inflating it tells) or a pipe. Valid once the header has been read: zlib decides then.
    std::optional<std::uint64_t> plain_size() const {
        if (gzdirect(file_.get()) == 0) return std::nullopt;
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path_, ec)) return std::nullopt;
        const std::uintmax_t size = std::filesystem::file_size(path_, ec);
        if (ec) return std::nullopt;
        return size;
    }

    // Reads on to the end of the data and returns how many bytes that was. zlib checks a .gz stream's
    // CRC only on reaching its end, so a corrupt stream that happened to inflate to the right length
    // is still caught here.
    std::uint64_t read_to_end() {
        std::vector<unsigned char> rest(std::size_t{1} << 16);
        std::uint64_t extra = 0;
        for (;;) {
            const int r = gzread(file_.get(), rest.data(), static_cast<unsigned>(rest.size()));
            if (r < 0) fail_read();
            if (r == 0) break;
            extra += static_cast<std::uint64_t>(r);
            position_ += static_cast<std::uint64_t>(r);
        }
        int code = Z_OK;
        gzerror(file_.get(), &code);
        if (code != Z_OK) fail_read();
        return extra;
    }

    std::uint64_t position() const { return position_; }
    const std::string& name() const { return name_; }

    // A read that came up short: if zlib saw a fault (a cut-off or corrupt .gz), say so too.
    std::string fault() const {
        int code = Z_OK;
        const char* message = gzerror(file_.get(), &code);
        if (code == Z_OK) return "";
        return " (" + zlib_message(code, message) + ")";
    }

private:
    [[noreturn]] void fail_read() const {
        int code = Z_OK;
        const char* message = gzerror(file_.get(), &code);
        // zlib reports a fault per call, not per byte, so the offset is where the failed read began.
        throw VolumeError(name_, std::nullopt,
                          std::string("cannot read the data after byte ") + std::to_string(position_) + ": " +
                              zlib_message(code, message));
    }

    std::string zlib_message(int code, const char* message) const {
        if (code == Z_ERRNO) return std::generic_category().message(errno);
        std::string text = message ? message : "unknown zlib error";
        // zlib prefixes the path; the caller already names the file.
        if (text.rfind(name_ + ": ", 0) == 0) text.erase(0, name_.size() + 2);
        return text;
    }

    std::filesystem::path path_;
    std::string name_;
    GzFile file_;
    std::uint64_t position_ = 0;
};

// Appends up to `n` bytes from `reader` to `out`, growing it only as data arrives: a header may claim
// gigabytes that a short .nii.gz never delivers, and only inflating tells. Stops early at the end of
// the data. With `size_known` (a plain file whose length was checked) the whole array is reserved
// at once; otherwise capacity doubles, capped at `n`, so a full volume peaks at 1.5 times its size
// while the last doubling copies.
void append_from(Reader& reader, std::vector<std::byte>& out, std::uint64_t n, bool size_known) {
    constexpr std::uint64_t chunk = std::uint64_t{64} << 20;  // 64 MiB: all a lying header can cost
    const std::uint64_t end = out.size() + n;
    if (size_known) out.reserve(static_cast<std::size_t>(end));
    while (out.size() < end) {
        const std::uint64_t want = std::min(chunk, end - out.size());
        const std::size_t at = out.size();
        if (out.capacity() < at + want) {
            const std::uint64_t doubled = std::max<std::uint64_t>(2 * out.capacity(), at + want);
            out.reserve(static_cast<std::size_t>(std::min(end, doubled)));
        }
        out.resize(static_cast<std::size_t>(at + want));
        const std::uint64_t got = reader.read(out.data() + at, want);
        out.resize(static_cast<std::size_t>(at + got));
        if (got < want) return;
    }
}

// Analyze 7.5 has no magic: a 348-byte header without one is taken for it only when named .hdr.
bool is_analyze_name(const std::string& name) {
    std::string lower = ascii_lowercase(name);
    if (lower.ends_with(".gz")) lower.resize(lower.size() - 3);
    return lower.ends_with(".hdr");
}

Header read_header(Reader& reader) {
    Header header;
    const std::uint64_t got = reader.read(header.bytes.data(), header_bytes);
    const std::string& name = reader.name();
    if (got < header_bytes) {
        throw VolumeError(name, std::nullopt,
                          std::string("file ") + reader.size_phrase(got) + ", too short for the " +
                              std::to_string(header_bytes) + "-byte NIfTI-1 header" + reader.fault());
    }
    // sizeof_hdr is 348 (NIfTI-1) or 540 (NIfTI-2) in the writer's byte order: the one reliable
    // byte-order mark, and the version.
    const Endian other = host_endian == Endian::little ? Endian::big : Endian::little;
    header.endian = host_endian;
    const auto as_host = header.get<std::int32_t>(at_sizeof_hdr);
    header.endian = other;
    const auto as_other = header.get<std::int32_t>(at_sizeof_hdr);
    const auto is = [](std::int32_t value, std::size_t bytes) { return value == static_cast<std::int32_t>(bytes); };
    if (is(as_host, header_bytes) || is(as_host, nifti2_header_bytes)) {
        header.endian = host_endian;
    } else if (is(as_other, header_bytes) || is(as_other, nifti2_header_bytes)) {
        header.endian = other;
    } else {
        const std::string swapped = as_other == as_host ? "" : " (byte-swapped " + std::to_string(as_other) + ")";
        throw VolumeError(name, at_sizeof_hdr,
                          std::string("sizeof_hdr is ") + std::to_string(as_host) + swapped +
                              ", neither 348 (NIfTI-1) nor 540 (NIfTI-2): not a NIfTI file");
    }
    if (header.get<std::int32_t>(at_sizeof_hdr) == static_cast<std::int32_t>(nifti2_header_bytes)) {
        header.layout = &kNifti2;
        const std::uint64_t rest = nifti2_header_bytes - header_bytes;
        const std::uint64_t more = reader.read(header.bytes.data() + header_bytes, rest);
        if (more < rest) {
            throw VolumeError(name, std::nullopt,
                              std::string("file ") + reader.size_phrase(got + more) + ", too short for the " +
                                  std::to_string(nifti2_header_bytes) + "-byte NIfTI-2 header" + reader.fault());
        }
        const std::byte* magic = header.bytes.data() + at_magic2;
        if (std::memcmp(magic, "n+2\0\r\n\032\n", 8) == 0) return header;
        if (std::memcmp(magic, "ni2\0", 4) == 0) {
            header.pair = true;
            return header;
        }
        throw VolumeError(name, at_magic2,
                          std::string("magic is \"") + printable(magic, 8) +
                              "\", not \"n+2\\x00\\r\\n\\x1a\\n\": not a single-file NIfTI-2 image");
    }

    const std::byte* magic = header.bytes.data() + at_magic;
    if (std::memcmp(magic, "n+1\0", 4) == 0) return header;
    if (std::memcmp(magic, "ni1\0", 4) == 0) {
        header.pair = true;
        return header;
    }
    if (is_analyze_name(reader.name())) {
        header.pair = header.analyze = true;
        return header;
    }
    throw VolumeError(
        name, at_magic,
        std::string("magic is \"") + printable(magic, 4) + "\", not \"n+1\\x00\": not a single-file NIfTI-1 image");
}

// The voxel axes' world directions the header states (NIfTI-1's method 3, the sform, when sform_code > 0;
// else method 2, the qform's quaternion with qfac = pixdim[0]; else none: nifti1.h, "ORIENTATION AND
// LOCATION IN SPACE"). Columns normalized; a degenerate matrix counts as none. `origin`: where the same
// form puts voxel (0, 0, 0) (the sform's fourth column, or qoffset_x, y, z).
std::optional<glm::dmat3> nifti_frame(const Header& header, glm::dvec3& origin) {
    if (header.analyze) return std::nullopt;
    glm::dmat3 frame(0.0);
    if (header.form_code(header.layout->sform_code) > 0) {
        for (int row = 0; row < 3; ++row) {
            for (int a = 0; a < 3; ++a) frame[a][row] = header.real(header.srow_at(row, a));
            origin[row] = header.real(header.srow_at(row, 3));
        }
    } else if (header.form_code(header.layout->qform_code) > 0) {
        const double b = header.real(header.quatern_at(0)), c = header.real(header.quatern_at(1)),
                     d = header.real(header.quatern_at(2));
        const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
        const double qfac = header.pixdim(0) < 0 ? -1.0 : 1.0;
        // The rotation matrix of nifti1.h, its third column times qfac.
        frame[0] = {a * a + b * b - c * c - d * d, 2 * (b * c + a * d), 2 * (b * d - a * c)};
        frame[1] = {2 * (b * c - a * d), a * a + c * c - b * b - d * d, 2 * (c * d + a * b)};
        frame[2] = qfac * glm::dvec3(2 * (b * d + a * c), 2 * (c * d - a * b), a * a + d * d - c * c - b * b);
        for (int i = 0; i < 3; ++i) origin[i] = header.real(header.quatern_at(3 + i));  // qoffset_x, y, z
    } else {
        return std::nullopt;
    }
    for (int a = 0; a < 3; ++a) {
        const double length = glm::length(frame[a]);
        if (!(length > 0) || !std::isfinite(length)) return std::nullopt;
        frame[a] /= length;
    }
    if (!(std::abs(glm::determinant(frame)) > 1e-6)) return std::nullopt;
    return frame;
}

}  // namespace

// The .img beside a pair's .hdr (or .img.gz beside .hdr.gz, or either beside either): nifti1.h names
// the two halves alike but for the extension.
std::filesystem::path pair_image(const std::filesystem::path& header) {
    std::string text = header.string();
    const bool gz = text.size() > 3 && text.compare(text.size() - 3, 3, ".gz") == 0;
    if (gz) text.resize(text.size() - 3);
    if (!(text.size() > 4 &&
          (text.compare(text.size() - 4, 4, ".hdr") == 0 || text.compare(text.size() - 4, 4, ".HDR") == 0)))
        throw VolumeError(header.string(), std::nullopt,
                          "a NIfTI pair's header (magic \"ni1\" or \"ni2\") must be named .hdr, so that its "
                          "voxels are found in the .img beside it");
    const std::string stem = text.substr(0, text.size() - 4);
    const bool upper = text.compare(text.size() - 4, 4, ".HDR") == 0;
    for (const std::string& candidate :
         {stem + (upper ? ".IMG" : ".img") + (gz ? ".gz" : ""), stem + (upper ? ".IMG" : ".img") + (gz ? "" : ".gz")}) {
        std::error_code ec;
        if (std::filesystem::exists(candidate, ec)) return candidate;
    }
    throw VolumeError(
        header.string(), std::nullopt,
        "the voxels of this NIfTI pair belong in " + stem + (upper ? ".IMG" : ".img") + ", which does not exist");
}

Volume load_nifti(const std::filesystem::path& file, std::optional<std::int64_t> index, const ShapeCheck& check,
                  std::optional<double> nan) {
    Reader header_reader(file);
    const Header header = read_header(header_reader);
    // A pair's voxels are read from its .img, from vox_offset on; a single file's follow its header.
    std::optional<Reader> image_reader;
    if (header.pair) image_reader.emplace(pair_image(file));
    Reader& reader = image_reader ? *image_reader : header_reader;
    const std::string& name = header_reader.name();  // messages name the header; size errors, the file read
    const auto field = [&](std::size_t at) { return name + ": byte " + std::to_string(at) + ": "; };

    const Layout& at = *header.layout;
    const std::string version = header.analyze ? std::string("Analyze 7.5") : "NIfTI-" + std::to_string(at.version);
    const auto rank = header.dim(0);
    if (rank < 3 || rank > 7) {
        throw VolumeError(name, header.dim_at(0),
                          std::string("dim[0] is ") + std::to_string(rank) +
                              "; volcast reads single 3-D volumes (dim[0] from 3 to 7, with dim[4..] all 1)");
    }
    std::array<std::int64_t, 3> dims{};
    for (int axis = 0; axis < 3; ++axis) {
        dims[axis] = header.dim(axis + 1);
        // NIfTI-2's int64 could overflow the size arithmetic that follows (NIfTI-1's int16 cannot): its
        // sizes are judged here, NIfTI-1's with the voxel count below.
        if (header.wide() && (dims[axis] < 1 || dims[axis] > (std::int64_t(1) << 40)))
            throw VolumeError(
                name, header.dim_at(axis + 1),
                "dim[" + std::to_string(axis + 1) + "] is " + std::to_string(dims[axis]) + "; it must be at least 1");
    }
    // dim[n] past dim[0] are unused by definition, so only the declared ones count. dim[4] is time (or
    // the volumes of a series): one of them is rendered, chosen by volume.index.
    const std::int64_t volumes = rank >= 4 ? header.dim(4) : 1;
    if (volumes < 1 || volumes > (std::int64_t(1) << 40))
        throw VolumeError(name, header.dim_at(4), "dim[4] is " + std::to_string(volumes) + "; it must be at least 1");
    for (int n = 5; n <= rank; ++n) {
        const auto extra = header.dim(n);
        if (extra != 1) {
            throw VolumeError(
                name, header.dim_at(n),
                std::string("dim[") + std::to_string(n) + "] is " + std::to_string(extra) +
                    "; volcast reads 3-D volumes and 4-D series of them (every dim past dim[4] must be 1)");
        }
    }
    if (volumes > 1 && !index)
        throw OptionError(OptionError::Kind::missing, "index",
                          name + ": a 4-D NIfTI of " + std::to_string(volumes) +
                              " volumes (dim[4]); \"index\" picks the one to render, from 0 to " +
                              std::to_string(volumes - 1));
    if (index && *index >= volumes)
        throw OptionError(
            OptionError::Kind::invalid, "index",
            name + ": index " + std::to_string(*index) + " is past the file's " + std::to_string(volumes) + " volume" +
                (volumes > 1 ? "s (dim[4]): from 0 to " + std::to_string(volumes - 1) : " (a 3-D file: 0 only)"));
    const std::int64_t chosen = index.value_or(0);

    const auto code = header.get<std::int16_t>(at.datatype);
    const std::optional<VoxelType> type = voxel_type_from_nifti(code);
    if (!type) {
        throw VolumeError(name, at.datatype,
                          std::string("datatype ") + std::to_string(code) + " (" + nifti_type_name(code) +
                              ") is not supported; volcast reads uint8, int8, uint16, int16, uint32, int32, "
                              "float32 and float64");
    }
    // bitpix (byte 72) is redundant with datatype and known to be wrong in some writers; ignored.
    const std::size_t width = voxel_size(*type);
    const std::size_t count = checked_voxel_count(dims, width, field(header.dim_at(1)) + "dim[1..3]");
    const std::uint64_t data_bytes = static_cast<std::uint64_t>(count) * width;

    glm::dvec3 spacing{};
    for (int axis = 0; axis < 3; ++axis) {
        const std::size_t where = header.pixdim_at(axis + 1);
        const double p = header.pixdim(axis + 1);
        const double magnitude = std::fabs(p);  // a negative pixdim only flips the affine
        // NIfTI-1's floats are compared as floats, so a writer's 1e-9f (just under 1e-9 as a double) is
        // still in range; false for NaN, so the check rejects it too.
        const bool in_range = header.wide() ? magnitude >= min_spacing && magnitude <= max_spacing
                                            : float(magnitude) >= static_cast<float>(min_spacing) &&
                                                  float(magnitude) <= static_cast<float>(max_spacing);
        if (!in_range) {
            throw VolumeError(name, where,
                              std::string("pixdim[") + std::to_string(axis + 1) + "] is " + number_string(p) +
                                  "; voxel spacing must be from " + number_string(min_spacing) + " to " +
                                  number_string(max_spacing) + " in magnitude (volcast renders in float32)");
        }
        spacing[axis] = magnitude;
    }

    const double vox_offset = header.vox_offset();
    const std::uint64_t min_offset = header.pair ? 0 : at.min_vox_offset;  // into the .img, for a pair
    if (!std::isfinite(vox_offset) || vox_offset < double(min_offset) || vox_offset != std::floor(vox_offset) ||
        vox_offset > double(max_volume_bytes)) {
        throw VolumeError(name, at.vox_offset,
                          std::string("vox_offset is ") + number_string(vox_offset) + "; " +
                              (header.pair ? "a " + version + " pair's .img" : "a single-file " + version) +
                              " needs a whole number of bytes, at least " + std::to_string(min_offset));
    }
    const auto data_start = static_cast<std::uint64_t>(vox_offset);

    // A slope of 0 (or not a number) means the stored values are the data.
    const double slope = header.real(at.scl_slope);
    const double inter = header.real(at.scl_inter);
    double scale = 1.0;
    double offset = 0.0;
    if (std::isfinite(slope) && slope != 0.0) {
        if (!std::isfinite(inter)) {
            throw VolumeError(name, at.scl_inter,
                              std::string("scl_inter is ") + std::to_string(inter) + " while scl_slope is " +
                                  std::to_string(slope) + "; it must be finite");
        }
        scale = slope;
        offset = inter;
    }

    // Only now, with every size known and checked, does the file's length matter. A plain file must
    // hold exactly the header, its extensions and the voxels: NIfTI-1 puts extensions between the
    // header and vox_offset, and nothing after the voxels (nifti1.h, "HEADER EXTENSIONS").
    // At most 2^34 + 2^15 * 2^34: no overflow.
    const std::uint64_t needed = data_start + data_bytes * static_cast<std::uint64_t>(volumes);
    const std::uint64_t before = data_start + data_bytes * static_cast<std::uint64_t>(chosen);
    const std::uint64_t trailing = data_bytes * static_cast<std::uint64_t>(volumes - 1 - chosen);
    const auto wrong_size = [&](std::uint64_t have) {
        const std::string after =
            have > needed ? "; " + version + " allows nothing after the voxels (extensions go before them)" : "";
        return InputError(reader.name() + ": file " + reader.size_phrase(have) + ", but dims " + dims_string(dims) +
                          " of " + std::string(to_string(*type)) + " at vox_offset " + std::to_string(data_start) +
                          " need " + std::to_string(needed) + " bytes" + after + reader.fault());
    };
    // A plain file's length is checked before anything is allocated; a .gz says how long it is only
    // as it inflates, so its voxels arrive in chunks and a short stream costs what it held.
    const std::optional<std::uint64_t> plain_size = reader.plain_size();
    if (plain_size && *plain_size != needed) throw wrong_size(*plain_size);

    if (check) check({dims, *type});
    // Skip the extensions between the header and the voxels, and the volumes before the chosen one.
    std::array<std::byte, 1 << 16> skip;
    while (reader.position() < before) {
        const std::uint64_t want = std::min<std::uint64_t>(skip.size(), before - reader.position());
        if (reader.read(skip.data(), want) < want) throw wrong_size(reader.position());
    }

    Volume volume;
    volume.dims = dims;
    volume.spacing = spacing;
    volume.type = *type;
    volume.scale = scale;
    volume.offset = offset;
    volume.origin = name;
    glm::dvec3 frame_origin(0.0);
    volume.frame = nifti_frame(header, frame_origin);
    if (volume.frame && std::isfinite(frame_origin.x) && std::isfinite(frame_origin.y) && std::isfinite(frame_origin.z))
        volume.frame_origin = frame_origin;
    append_from(reader, volume.voxels, data_bytes, plain_size.has_value());
    if (volume.voxels.size() < data_bytes) throw wrong_size(reader.position());
    if (reader.read_to_end() != trailing) throw wrong_size(reader.position());
    to_host_byte_order(volume.voxels, width, header.endian);
    finish_volume(volume, nan);
    return volume;
}

}  // namespace volcast::volume

namespace volcast::volume {
namespace {

// The first four bytes of a magic, the last a NUL (nifti1.h, nifti2.h): single files ("n+") and .hdr
// halves of pairs ("ni") are both recognised, so that the loader can say which one a file is.
bool has_magic(const FileHead& head, std::size_t at, char version) {
    const auto is = [&](const char* magic) {
        return head.bytes.size() >= at + 4 && std::memcmp(head.bytes.data() + at, magic, 3) == 0 &&
               head.bytes[at + 3] == std::byte{0};
    };
    const char single[] = {'n', '+', version, '\0'}, pair[] = {'n', 'i', version, '\0'};
    return is(single) || is(pair);
}
bool is_nifti1(const FileHead& head) { return has_magic(head, at_magic, '1'); }   // at byte 344
bool is_nifti2(const FileHead& head) { return has_magic(head, at_magic2, '2'); }  // at byte 4
// sizeof_hdr 348 in either byte order and no NIfTI magic (the loader then requires the .hdr name).
bool is_analyze(const FileHead& head) {
    if (head.bytes.size() < header_bytes || is_nifti1(head)) return false;
    std::int32_t size = 0;
    std::memcpy(&size, head.bytes.data(), 4);
    return size == 348 || std::int32_t(__builtin_bswap32(std::uint32_t(size))) == 348;
}

// A pair's .hdr reads its .img too.
std::vector<std::filesystem::path> nifti_files(const std::filesystem::path& file) {
    Reader reader(file);
    if (read_header(reader).pair) return {file, pair_image(file)};
    return {file};
}

Volume load_nifti_file(const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check) {
    return load_nifti(file, options.index, check, options.nan);
}

}  // namespace

// One loader reads both versions (the header says which); two entries, so that `info` and the messages
// name the version a file is.
extern const FileFormat nifti2_format{
    .name = "NIfTI-2",
    .extensions = {".nii", ".nii.gz"},
    .recognised_by = "NIfTI-2 magic (\"n+2\" at byte 4)",
    .sniff = is_nifti2,
    .options = {"index", "nan"},
    .why_no_options = "dims, type and spacing come from the NIfTI header",
    .load = load_nifti_file,
    .files = nifti_files,
};

extern const FileFormat analyze_format{
    .name = "Analyze 7.5",
    .extensions = {".hdr"},
    .recognised_by = "Analyze 7.5 header (sizeof_hdr 348 at byte 0, no NIfTI magic)",
    .sniff = is_analyze,
    .options = {"nan"},
    .why_no_options = "dims, type and spacing come from the Analyze header",
    .load = load_nifti_file,
    .files = nifti_files,
};

extern const FileFormat nifti_format{
    .name = "NIfTI-1",
    .extensions = {".nii", ".nii.gz"},
    .recognised_by = "NIfTI magic (\"n+1\" at byte 344)",
    .sniff = is_nifti1,
    .options = {"index", "nan"},
    .why_no_options = "dims, type and spacing come from the NIfTI header",
    .load = load_nifti_file,
    .files = nifti_files,
};

}  // namespace volcast::volume
