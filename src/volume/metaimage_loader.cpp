// MetaImage (ITK's .mha, one file; .mhd, a header beside its data): "Key = Value" lines ending with
// ElementDataFile, which is LOCAL (the voxels follow in the same file) or the data file's name. Raw or
// zlib-compressed (CompressedData), either byte order, every scalar type volcast stores. TransformMatrix
// (the axes' directions in ITK's LPS space) is the volume's frame (Volume::frame).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "volume/payload.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

bool ends_header(const std::string& line) { return trim_blanks(line).rfind("ElementDataFile", 0) == 0; }

std::optional<std::vector<double>> numbers(const std::string& text) { return parse_numbers(text); }

std::optional<VoxelType> meta_type(const std::string& name) {
    static const std::map<std::string, VoxelType> kTypes{
        {"MET_CHAR", VoxelType::int8},     {"MET_UCHAR", VoxelType::uint8},  {"MET_SHORT", VoxelType::int16},
        {"MET_USHORT", VoxelType::uint16}, {"MET_INT", VoxelType::int32},    {"MET_UINT", VoxelType::uint32},
        {"MET_LONG", VoxelType::int32},    {"MET_ULONG", VoxelType::uint32}, {"MET_FLOAT", VoxelType::float32},
        {"MET_DOUBLE", VoxelType::float64}};
    const auto it = kTypes.find(name);
    if (it == kTypes.end()) return std::nullopt;
    return it->second;
}

}  // namespace

namespace {

// What the header says of the voxels, judged; the payload is not read.
HeaderLayout metaimage_layout(const std::filesystem::path& file) {
    const std::string name = file.string();
    const TextHeader header = read_text_header(file, ends_header, "MetaImage");
    std::map<std::string, std::string> fields;
    for (std::size_t i = 0; i < header.lines.size(); ++i) {
        const std::string& line = header.lines[i];
        if (trim_blanks(line).empty()) continue;
        const std::size_t eq = line.find('=');
        if (eq == std::string::npos)
            throw VolumeError(name, std::nullopt,
                              "header line " + std::to_string(i + 1) + " \"" + line.substr(0, utf8_floor(line, 60)) +
                                  "\" is not \"Key = Value\"");
        fields[trim_blanks(line.substr(0, eq))] = trim_blanks(line.substr(eq + 1));
    }
    auto field = [&](const std::string& key) -> std::optional<std::string> {
        const auto it = fields.find(key);
        if (it == fields.end()) return std::nullopt;
        return it->second;
    };
    auto fail = [&](const std::string& key, const std::string& why) -> void {
        throw VolumeError(name, std::nullopt, "MetaImage " + key + ": " + why);
    };
    auto required = [&](const std::string& key) {
        auto v = field(key);
        if (!v) fail(key, "missing from the header");
        return *v;
    };
    auto is_true = [&](const std::string& key) {
        const auto v = field(key);
        return v && (ascii_lowercase(*v) == "true" || *v == "1");
    };

    if (auto object = field("ObjectType"); object && *object != "Image")
        fail("ObjectType", "\"" + *object + "\" is not an Image");
    const auto rank = numbers(required("NDims"));
    if (!rank || rank->size() != 1 || (*rank)[0] != 3) fail("NDims", "volcast renders 3-D images (NDims = 3)");
    const auto sizes = numbers(required("DimSize"));
    if (!sizes || sizes->size() != 3) fail("DimSize", "needs 3 sizes");
    std::array<std::int64_t, 3> dims{};
    for (std::size_t a = 0; a < 3; ++a) {
        const double s = (*sizes)[a];
        if (!(s >= 1 && s == std::floor(s) && s < 9.2e18)) fail("DimSize", "each size must be a whole number >= 1");
        dims[a] = std::int64_t(s);
    }
    const std::string type_name = required("ElementType");
    const auto type = meta_type(type_name);
    if (!type) fail("ElementType", "\"" + type_name + "\" is not a type volcast renders");
    if (auto channels = field("ElementNumberOfChannels"); channels && *channels != "1")
        fail("ElementNumberOfChannels", "volcast renders one channel, not " + *channels);
    glm::dvec3 spacing(1.0);
    if (auto text = field("ElementSpacing") ? field("ElementSpacing") : field("ElementSize")) {
        const auto v = numbers(*text);
        if (!v || v->size() != 3) fail("ElementSpacing", "needs 3 numbers");
        spacing = {std::abs((*v)[0]), std::abs((*v)[1]), std::abs((*v)[2])};
    }
    // ITK's physical space is LPS, and TransformMatrix lists each voxel axis's direction in it in turn.
    std::optional<glm::dmat3> frame;
    if (auto text = field("TransformMatrix") ? field("TransformMatrix") : field("Rotation")) {
        const auto v = numbers(*text);
        if (!v || v->size() != 9) fail("TransformMatrix", "needs 9 numbers");
        glm::dmat3 axes;
        for (std::size_t a = 0; a < 3; ++a) axes[int(a)] = {(*v)[3 * a], (*v)[3 * a + 1], (*v)[3 * a + 2]};
        frame = ras_frame(axes, true, true);
        if (!frame) fail("TransformMatrix", "its axes are degenerate");
    }
    std::optional<glm::dvec3> frame_origin;  // ITK's LPS, as RAS
    if (auto text = field("Offset") ? field("Offset") : field("Position") ? field("Position") : field("Origin")) {
        const auto v = numbers(*text);
        if (!v || v->size() != 3) fail("Offset", "needs 3 numbers");
        frame_origin = glm::dvec3(-(*v)[0], -(*v)[1], (*v)[2]);
    }
    if (auto binary = field("BinaryData"); binary && ascii_lowercase(*binary) != "true")
        fail("BinaryData", "text voxels are not read by volcast");
    const bool big = is_true("BinaryDataByteOrderMSB") || is_true("ElementByteOrderMSB");
    const Encoding encoding = is_true("CompressedData") ? Encoding::deflate : Encoding::raw;

    std::filesystem::path data = file;
    std::uint64_t offset = header.data_offset;
    const std::string data_file = required("ElementDataFile");
    if (data_file != "LOCAL" && data_file != "Local" && data_file != "local") {
        if (data_file.rfind("LIST", 0) == 0 || data_file.find('%') != std::string::npos ||
            data_file.find(' ') != std::string::npos)
            fail("ElementDataFile", "a list or pattern of slice files is not read by volcast; one file is");
        data = detached_data_file(file, data_file, "MetaImage ElementDataFile");
        offset = 0;
    }
    if (auto skip = field("HeaderSize")) {
        const auto bytes = parse_count(*skip);
        if (!bytes)
            fail("HeaderSize", "must be a whole number >= 0 (-1, counting from the end, is not read by volcast)");
        offset += *bytes;
    }
    return {dims, spacing, *type, big ? Endian::big : Endian::little, data, offset, encoding, frame, frame_origin};
}

}  // namespace

Volume load_metaimage(const std::filesystem::path& file, const ShapeCheck& check, std::optional<double> nan) {
    return read_laid_out_volume(file, metaimage_layout(file), "MetaImage", check, nan);
}

namespace {
// No magic: a MetaImage header is text whose first key is one of those ITK writes first.
bool is_metaimage(const FileHead& head) {
    if (head.gzip) return false;
    std::string start(reinterpret_cast<const char*>(head.bytes.data()), std::min<std::size_t>(head.bytes.size(), 64));
    start = start.substr(0, start.find('\n'));
    const std::size_t eq = start.find('=');
    if (eq == std::string::npos) return false;
    const std::string key = trim_blanks(start.substr(0, eq));
    return key == "ObjectType" || key == "NDims" || key == "Comment";
}
}  // namespace

extern const FileFormat metaimage_format{
    .name = "MetaImage",
    .extensions = {".mha", ".mhd"},
    .recognised_by = "MetaImage header (a first line \"ObjectType = ...\" or \"NDims = ...\")",
    .sniff = is_metaimage,
    .options = {"nan"},
    .why_no_options = "dims, type, spacing and byte order come from the MetaImage header",
    .load = [](const std::filesystem::path& file, const VolumeOptions& options,
               const ShapeCheck& check) { return load_metaimage(file, check, options.nan); },
    .files = [](const std::filesystem::path& file) { return header_and_data(file, metaimage_layout(file)); },
};

}  // namespace volcast::volume
