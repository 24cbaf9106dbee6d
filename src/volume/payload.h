#pragma once
// What the text-header formats (NRRD, MetaImage) share: a header of lines read with a bound, voxels that
// follow it in the same file or lie in a detached one beside it, raw or deflated (gzip or zlib), and the
// rules that keep a detached name from escaping the header's folder.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "core/voxel_type.h"
#include "volume/volume.h"

namespace volcast::volume {

// The header's lines (without their line ends) up to and including the one `is_last` accepts (NRRD: the
// blank line; MetaImage: ElementDataFile), and the byte offset just past it. At most 1 MiB of header.
struct TextHeader {
    std::vector<std::string> lines;
    std::uint64_t data_offset = 0;
};
TextHeader read_text_header(const std::filesystem::path& file, bool (*is_last)(const std::string& line),
                            const char* format);

// deflate: a gzip or zlib stream, told by its header; bzip2: a bzip2 stream (NRRD's "bzip2" encoding)
enum class Encoding : std::uint8_t { raw, deflate, bzip2 };

// `bytes` bytes of voxels from `file` at `offset`. Raw: the file must hold exactly offset + bytes (so a
// wrong header fails here, before anything is allocated). Compressed: the stream must decompress to exactly
// `bytes`; the buffer grows only as data arrives, so a header that claims gigabytes costs what the stream
// holds, and one that would inflate beyond `bytes` is refused at that point.
std::vector<std::byte> read_payload(const std::filesystem::path& file, std::uint64_t offset, std::uint64_t bytes,
                                    Encoding encoding, const char* format);

// The detached data file `name` given in the header `header` (for messages: `key`), resolved against the
// header's folder: a plain relative name, no absolute path, no "..", and a regular file (no FIFO or
// device). Throws VolumeError naming the header otherwise.
std::filesystem::path detached_data_file(const std::filesystem::path& header, const std::string& name,
                                         const std::string& key);

// A header value without its surrounding blanks and tabs.
std::string trim_blanks(const std::string& text);

// Whitespace-separated numbers, or nullopt when a word is not one. NRRD writes "nan" for the spacing of a
// non-spatial axis: with `nan_allowed` that word is NaN.
std::optional<std::vector<double>> parse_numbers(const std::string& text, bool nan_allowed = false);

// A whole number >= 0 from one word (a byte skip, a header size); nullopt otherwise.
std::optional<std::uint64_t> parse_count(const std::string& text);

// What a text header says of its voxels, once read and judged by its format.
struct HeaderLayout {
    std::array<std::int64_t, 3> dims{};
    glm::dvec3 spacing{1.0};
    VoxelType type = VoxelType::uint8;
    Endian endian = Endian::little;
    std::filesystem::path data;  // the header itself, or its detached data file
    std::uint64_t offset = 0;    // where the voxels start in `data`
    Encoding encoding = Encoding::raw;
    std::optional<glm::dmat3> frame;         // Volume::frame, when the header states an anatomical one
    std::optional<glm::dvec3> frame_origin;  // Volume::frame_origin (RAS), with the frame
};

// The RAS frame (Volume::frame) of the voxel axes' world directions `axes` (columns) given in a space
// whose x and y run along -R and -A when `flip_x` / `flip_y` (LPS: both; LAS: x): unit columns, or none
// when an axis is zero or the three are degenerate.
std::optional<glm::dmat3> ras_frame(glm::dmat3 axes, bool flip_x, bool flip_y);

// The volume `layout` describes, for header `file` of `format`: sizes checked before anything is
// allocated, the payload read (read_payload), brought into host byte order and finished.
// The header and, when it is another file, its detached data: the files such a volume reads.
std::vector<std::filesystem::path> header_and_data(const std::filesystem::path& header, const HeaderLayout& layout);

// `check` is called with the shape before the payload is read.
Volume read_laid_out_volume(const std::filesystem::path& file, const HeaderLayout& layout, const char* format,
                            const ShapeCheck& check, std::optional<double> nan);

}  // namespace volcast::volume
