#pragma once
// What the text-header formats (NRRD, MetaImage) share: a header of lines read with a bound, voxels that
// follow it in the same file or lie in a detached one beside it, raw or deflated (gzip or zlib), and the
// rules that keep a detached name from escaping the header's folder.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace volcast::volume {

// The header's lines (without their line ends) up to and including the one `is_last` accepts (NRRD: the
// blank line; MetaImage: ElementDataFile), and the byte offset just past it. At most 1 MiB of header.
struct TextHeader {
    std::vector<std::string> lines;
    std::uint64_t data_offset = 0;
};
TextHeader read_text_header(const std::filesystem::path& file, bool (*is_last)(const std::string& line),
                            const char* format);

enum class Encoding : std::uint8_t { raw, deflate };  // deflate: a gzip or zlib stream, told by its header

// `bytes` bytes of voxels from `file` at `offset`. Raw: the file must hold exactly offset + bytes (so a
// wrong header fails here, before anything is allocated). Deflated: the stream must inflate to exactly
// `bytes`; the buffer grows only as data arrives, so a header that claims gigabytes costs what the stream
// holds, and one that would inflate beyond `bytes` is refused at that point.
std::vector<std::byte> read_payload(const std::filesystem::path& file, std::uint64_t offset, std::uint64_t bytes,
                                    Encoding encoding, const char* format);

// The detached data file `name` given in the header `header` (for messages: `key`), resolved against the
// header's folder: a plain relative name, no absolute path, no "..", and a regular file (no FIFO or
// device). Throws VolumeError naming the header otherwise.
std::filesystem::path detached_data_file(const std::filesystem::path& header, const std::string& name,
                                         const std::string& key);

}  // namespace volcast::volume
