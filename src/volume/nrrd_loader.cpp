// NRRD (Teem's nearly raw raster data): a text header of "field: value" lines, then the voxels, in the
// same file after a blank line (.nrrd) or in the file its "data file" field names (.nhdr). Raw and gzip
// encodings, both byte orders, every scalar type volcast stores, spacing from "spacings" or the lengths
// of "space directions", and a leading axis of size 1 (a one-component vector axis) dropped. In an
// anatomical "space" (RAS, LAS, LPS), the directions are the volume's frame (Volume::frame).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "core/text.h"
#include "volume/payload.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

std::optional<VoxelType> nrrd_type(std::string name) {
    name = ascii_lowercase(name);
    static const std::map<std::string, VoxelType> kTypes{{"signed char", VoxelType::int8},
                                                         {"int8", VoxelType::int8},
                                                         {"int8_t", VoxelType::int8},
                                                         {"uchar", VoxelType::uint8},
                                                         {"unsigned char", VoxelType::uint8},
                                                         {"uint8", VoxelType::uint8},
                                                         {"uint8_t", VoxelType::uint8},
                                                         {"short", VoxelType::int16},
                                                         {"short int", VoxelType::int16},
                                                         {"signed short", VoxelType::int16},
                                                         {"signed short int", VoxelType::int16},
                                                         {"int16", VoxelType::int16},
                                                         {"int16_t", VoxelType::int16},
                                                         {"ushort", VoxelType::uint16},
                                                         {"unsigned short", VoxelType::uint16},
                                                         {"unsigned short int", VoxelType::uint16},
                                                         {"uint16", VoxelType::uint16},
                                                         {"uint16_t", VoxelType::uint16},
                                                         {"int", VoxelType::int32},
                                                         {"signed int", VoxelType::int32},
                                                         {"int32", VoxelType::int32},
                                                         {"int32_t", VoxelType::int32},
                                                         {"uint", VoxelType::uint32},
                                                         {"unsigned int", VoxelType::uint32},
                                                         {"uint32", VoxelType::uint32},
                                                         {"uint32_t", VoxelType::uint32},
                                                         {"float", VoxelType::float32},
                                                         {"double", VoxelType::float64}};
    const auto it = kTypes.find(name);
    if (it == kTypes.end()) return std::nullopt;
    return it->second;
}

bool ends_header(const std::string& line) { return line.empty(); }

// NRRD's numbers: "nan" is one (the spacing of a non-spatial axis).
std::optional<std::vector<double>> numbers(const std::string& text) { return parse_numbers(text, true); }

// "(1,0,0) (0,1.5,0) none": one vector per axis, or none for a non-spatial one.
std::optional<std::vector<std::optional<glm::dvec3>>> directions(const std::string& text) {
    std::vector<std::optional<glm::dvec3>> out;
    std::size_t at = 0;
    while ((at = text.find_first_not_of(" \t", at)) != std::string::npos) {
        if (text.compare(at, 4, "none") == 0) {
            out.emplace_back(std::nullopt);
            at += 4;
            continue;
        }
        if (text[at] != '(') return std::nullopt;
        const std::size_t close = text.find(')', at);
        if (close == std::string::npos) return std::nullopt;
        std::string inner = text.substr(at + 1, close - at - 1);
        std::replace(inner.begin(), inner.end(), ',', ' ');
        const auto v = numbers(inner);
        if (!v || v->size() != 3) return std::nullopt;
        out.emplace_back(glm::dvec3((*v)[0], (*v)[1], (*v)[2]));
        at = close + 1;
    }
    return out;
}

}  // namespace

namespace {

// What the header says of the voxels, judged; the payload is not read.
HeaderLayout nrrd_layout(const std::filesystem::path& file) {
    const std::string name = file.string();
    const TextHeader header = read_text_header(file, ends_header, "NRRD");
    if (header.lines.empty() || header.lines[0].rfind("NRRD000", 0) != 0)
        throw VolumeError(name, 0, "not a NRRD file: the first line is not \"NRRD000N\"");
    std::map<std::string, std::string> fields;
    for (std::size_t i = 1; i < header.lines.size(); ++i) {
        const std::string& line = header.lines[i];
        if (line.empty() || line[0] == '#') continue;
        if (line.find(":=") != std::string::npos) continue;  // key/value pairs: comments to us
        const std::size_t colon = line.find(": ");
        if (colon == std::string::npos)
            throw VolumeError(name, std::nullopt,
                              "header line " + std::to_string(i + 1) + " \"" + line.substr(0, utf8_floor(line, 60)) +
                                  "\" is not \"field: value\"");
        fields[ascii_lowercase(trim_blanks(line.substr(0, colon)))] = trim_blanks(line.substr(colon + 2));
    }
    auto field = [&](const std::string& key) -> std::optional<std::string> {
        const auto it = fields.find(key);
        if (it == fields.end()) return std::nullopt;
        return it->second;
    };
    auto required = [&](const std::string& key) {
        auto v = field(key);
        if (!v) throw VolumeError(name, std::nullopt, "the NRRD header has no \"" + key + "\" field");
        return *v;
    };
    auto fail = [&](const std::string& key, const std::string& why) -> void {
        throw VolumeError(name, std::nullopt, "NRRD field \"" + key + "\": " + why);
    };

    const std::string type_name = required("type");
    const auto type = nrrd_type(type_name);
    if (!type)
        fail("type", "\"" + type_name + "\" is not a type volcast renders (8-, 16- or 32-bit integers, float, double)");
    const auto dimension = numbers(required("dimension"));
    if (!dimension || dimension->size() != 1 || ((*dimension)[0] != 3 && (*dimension)[0] != 4))
        fail("dimension", "volcast renders 3-D volumes (dimension 3, or 4 with a first axis of size 1)");
    const int rank = int((*dimension)[0]);
    const auto sizes = numbers(required("sizes"));
    if (!sizes || int(sizes->size()) != rank) fail("sizes", "needs " + std::to_string(rank) + " sizes");
    for (const double s : *sizes)
        if (!(s >= 1 && s == std::floor(s) && s < 9.2e18)) fail("sizes", "each size must be a whole number >= 1");
    const int first = rank == 4 ? 1 : 0;  // the spatial axes
    if (rank == 4 && (*sizes)[0] != 1)
        fail("sizes",
             "a 4-D NRRD renders when its first axis (components) has size 1, not " + number_string((*sizes)[0]));
    std::array<std::int64_t, 3> dims{};
    for (std::size_t a = 0; a < 3; ++a) dims[a] = std::int64_t((*sizes)[std::size_t(first) + a]);

    glm::dvec3 spacing(1.0);
    std::optional<glm::dmat3> frame;
    std::optional<glm::dvec3> frame_origin;
    if (auto text = field("space directions")) {
        const auto vectors = directions(*text);
        if (!vectors || int(vectors->size()) != rank) fail("space directions", "needs one (x,y,z) or none per axis");
        glm::dmat3 axes(0.0);
        for (int a = 0; a < 3; ++a) {
            const auto& v = (*vectors)[std::size_t(first) + std::size_t(a)];
            if (!v) fail("space directions", "a spatial axis has \"none\"");
            spacing[a] = glm::length(*v);
            axes[a] = *v;
        }
        // Only an anatomical space says which way the subject lies; scanner-xyz and 3D-right-handed do not.
        if (auto space = field("space")) {
            const std::string name = ascii_lowercase(*space);
            bool anatomical = true, flip_x = false, flip_y = false;
            if (name == "right-anterior-superior" || name == "ras")
                ;
            else if (name == "left-anterior-superior" || name == "las")
                flip_x = true;
            else if (name == "left-posterior-superior" || name == "lps")
                flip_x = flip_y = true;
            else
                anatomical = false;
            if (anatomical) {
                frame = ras_frame(axes, flip_x, flip_y);
                if (!frame) fail("space directions", "the axes are degenerate");
                if (auto origin_text = field("space origin")) {
                    const auto origin = directions(*origin_text);
                    if (!origin || origin->size() != 1 || !(*origin)[0])
                        fail("space origin", "needs one (x,y,z) vector");
                    glm::dvec3 o = *(*origin)[0];
                    if (flip_x) o.x = -o.x;
                    if (flip_y) o.y = -o.y;
                    frame_origin = o;
                }
            }
        }
    } else if (auto text = field("spacings")) {
        const auto values = numbers(*text);
        if (!values || int(values->size()) != rank) fail("spacings", "needs one number per axis");
        for (int a = 0; a < 3; ++a) {
            const double s = (*values)[std::size_t(first) + std::size_t(a)];
            spacing[a] = std::isnan(s) ? 1.0 : std::abs(s);
        }
    }

    const std::string encoding_name = ascii_lowercase(required("encoding"));
    Encoding encoding = Encoding::raw;
    if (encoding_name == "gzip" || encoding_name == "gz")
        encoding = Encoding::deflate;
    else if (encoding_name == "bzip2" || encoding_name == "bz2")
        encoding = Encoding::bzip2;
    else if (encoding_name != "raw")
        fail("encoding",
             "\"" + encoding_name + "\" is not read by volcast (raw, gzip and bzip2 are; `unu save -e gzip` converts)");

    const std::size_t width = voxel_size(*type);
    Endian endian = Endian::little;
    if (auto e = field("endian")) {
        const std::string value = ascii_lowercase(*e);
        if (value == "big")
            endian = Endian::big;
        else if (value != "little")
            fail("endian", "\"" + *e + "\" is neither little nor big");
    } else if (width > 1) {
        fail("endian", "missing, and a " + std::to_string(width) + "-byte type needs it");
    }

    std::filesystem::path data = file;
    std::uint64_t offset = header.data_offset;
    const auto data_file = field("data file") ? field("data file") : field("datafile");
    if (data_file) {
        if (data_file->rfind("LIST", 0) == 0 || data_file->find(' ') != std::string::npos)
            fail("data file", "a list or pattern of data files is not read by volcast; one file is");
        data = detached_data_file(file, *data_file, "NRRD field \"data file\"");
        offset = 0;
    }
    if (auto skip = field("byte skip")) {
        const auto bytes = parse_count(*skip);
        if (!bytes)
            fail("byte skip", "must be a whole number >= 0 (-1, counting from the end, is not read by volcast)");
        offset += *bytes;
    }
    if (field("line skip")) fail("line skip", "is not read by volcast; use \"byte skip\"");

    return {dims, spacing, *type, endian, data, offset, encoding, frame, frame_origin};
}

}  // namespace

Volume load_nrrd(const std::filesystem::path& file, const ShapeCheck& check, std::optional<double> nan) {
    return read_laid_out_volume(file, nrrd_layout(file), "NRRD", check, nan);
}

namespace {
bool is_nrrd(const FileHead& head) {
    static constexpr char kMagic[] = "NRRD000";
    return head.bytes.size() >= 8 && std::memcmp(head.bytes.data(), kMagic, 7) == 0 && !head.gzip;
}
}  // namespace

extern const FileFormat nrrd_format{
    .name = "NRRD",
    .extensions = {".nrrd", ".nhdr"},
    .recognised_by = "NRRD magic (\"NRRD000\" at byte 0)",
    .sniff = is_nrrd,
    .options = {"nan"},
    .why_no_options = "dims, type, spacing and byte order come from the NRRD header",
    .load = [](const std::filesystem::path& file, const VolumeOptions& options,
               const ShapeCheck& check) { return load_nrrd(file, check, options.nan); },
    .files = [](const std::filesystem::path& file) { return header_and_data(file, nrrd_layout(file)); },
};

}  // namespace volcast::volume
