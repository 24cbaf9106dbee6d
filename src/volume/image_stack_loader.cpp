// A volume as a stack of 2-D slices (TIFF or PNG, 8- or 16-bit or float, one channel), read through
// OpenImageIO: a folder of them, in natural order of their names, or a printf pattern ("ct_%04d.tif"),
// in order of the numbers that fill it. Slice k is z = k; its rows are y from the top down, as a picture
// of the slice seen from +z with y up (row 0 is y = height - 1); columns are x.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "volume/image_stack.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kSliceExtensions[] = {".tif", ".tiff", ".png"};

bool is_slice_name(const fs::path& file) {
    const std::string ext = ascii_lowercase(file.extension().string());
    return std::ranges::find(kSliceExtensions, ext) != std::end(kSliceExtensions);
}

// "img2" before "img10": runs of digits compare as numbers.
bool natural_less(const std::string& a, const std::string& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
            std::size_t ie = i, je = j;
            while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
            while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
            std::string_view x(a.data() + i, ie - i), y(b.data() + j, je - j);
            while (x.size() > 1 && x.front() == '0') x.remove_prefix(1);
            while (y.size() > 1 && y.front() == '0') y.remove_prefix(1);
            if (x.size() != y.size()) return x.size() < y.size();
            if (x != y) return x < y;
            i = ie, j = je;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i, ++j;
        }
    }
    return a.size() - i < b.size() - j;
}

// The printf field of a pattern's file name: "%d" or "%0Nd", once; nullopt when there is none.
struct PatternField {
    std::string before, after;
    std::size_t width = 0;  // 0: no padding
};
std::optional<PatternField> pattern_field(const std::string& name) {
    static const std::regex field(R"(%(0([1-9][0-9]?))?d)");
    std::smatch m;
    if (!std::regex_search(name, m, field)) return std::nullopt;
    PatternField p{m.prefix().str(), m.suffix().str(), m[2].matched ? std::stoul(m[2].str()) : 0};
    if (p.before.find('%') != std::string::npos || p.after.find('%') != std::string::npos) return std::nullopt;
    return p;
}

std::vector<fs::path> slices_of_folder(const fs::path& folder) {
    std::error_code ec;
    std::vector<fs::path> slices;
    std::map<std::string, std::size_t> extensions;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        const fs::path& file = entry.path();
        if (file.filename().string().starts_with(".") || !is_slice_name(file)) continue;
        slices.push_back(file);
        ++extensions[ascii_lowercase(file.extension().string())];
    }
    if (ec) throw VolumeError(folder.string(), std::nullopt, "cannot list the image stack's folder: " + ec.message());
    if (slices.empty())
        throw VolumeError(folder.string(), std::nullopt,
                          "a folder of slices holds no .tif, .tiff or .png file (an image stack needs at least one)");
    if (extensions.size() > 1) {
        std::string kinds;
        for (const auto& [ext, n] : extensions) kinds += (kinds.empty() ? "" : ", ") + std::to_string(n) + " " + ext;
        throw VolumeError(folder.string(), std::nullopt,
                          "a folder of slices mixes image kinds (" + kinds +
                              "); put one stack in a folder, or name its slices by a pattern (\"slice_%04d.png\")");
    }
    std::sort(slices.begin(), slices.end(),
              [](const fs::path& a, const fs::path& b) { return natural_less(a.filename(), b.filename()); });
    return slices;
}

// The number in `name` when it is a name the pattern's field writes (as printf would), else nullopt.
std::optional<std::int64_t> pattern_number(const std::string& name, const PatternField& field) {
    if (name.size() <= field.before.size() + field.after.size() || !name.starts_with(field.before) ||
        !name.ends_with(field.after))
        return std::nullopt;
    const std::string digits = name.substr(field.before.size(), name.size() - field.before.size() - field.after.size());
    if (digits.empty() || digits.size() > 12 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
        return std::nullopt;
    if (field.width ? digits.size() != field.width && !(digits.size() > field.width && digits[0] != '0')
                    : digits.size() > 1 && digits[0] == '0')
        return std::nullopt;  // not what printf writes for this field
    return std::stoll(digits);
}

std::vector<fs::path> slices_of_pattern(const fs::path& pattern, const PatternField& field) {
    const fs::path folder = pattern.has_parent_path() ? pattern.parent_path() : fs::path(".");
    std::error_code ec;
    std::map<std::int64_t, fs::path> numbered;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (const auto number = pattern_number(entry.path().filename().string(), field))
            numbered[*number] = entry.path();
    if (ec) throw VolumeError(pattern.string(), std::nullopt, "cannot list the slices' folder: " + ec.message());
    if (numbered.empty()) throw VolumeError(pattern.string(), std::nullopt, "no file matches the slice pattern");
    std::vector<fs::path> slices;
    std::int64_t expected = numbered.begin()->first;
    for (const auto& [number, file] : numbered) {
        if (number != expected)
            throw VolumeError(pattern.string(), std::nullopt,
                              "slice " + std::to_string(expected) + " is missing (the pattern's files run from " +
                                  std::to_string(numbered.begin()->first) + " to " +
                                  std::to_string(numbered.rbegin()->first) + " with gaps)");
        slices.push_back(file);
        ++expected;
    }
    return slices;
}

std::optional<VoxelType> slice_type(const OIIO::TypeDesc& format) {
    switch (format.basetype) {
        case OIIO::TypeDesc::UINT8:
            return VoxelType::uint8;
        case OIIO::TypeDesc::INT8:
            return VoxelType::int8;
        case OIIO::TypeDesc::UINT16:
            return VoxelType::uint16;
        case OIIO::TypeDesc::INT16:
            return VoxelType::int16;
        case OIIO::TypeDesc::HALF:
        case OIIO::TypeDesc::FLOAT:
            return VoxelType::float32;  // half slices widen exactly
        default:
            return std::nullopt;
    }
}

OIIO::TypeDesc read_as(VoxelType type) {
    switch (type) {
        case VoxelType::uint8:
            return OIIO::TypeDesc::UINT8;
        case VoxelType::int8:
            return OIIO::TypeDesc::INT8;
        case VoxelType::uint16:
            return OIIO::TypeDesc::UINT16;
        case VoxelType::int16:
            return OIIO::TypeDesc::INT16;
        default:
            return OIIO::TypeDesc::FLOAT;
    }
}

struct SliceSpec {
    int width = 0, height = 0;
    VoxelType type = VoxelType::uint8;
};

std::unique_ptr<OIIO::ImageInput> open_slice(const fs::path& file, SliceSpec& spec) {
    check_regular_file(file, "image slice");
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) {
        std::string why = OIIO::geterror();
        if (why.empty()) why = "not a readable image";
        throw VolumeError(file.string(), std::nullopt, "cannot read the slice: " + why);
    }
    const OIIO::ImageSpec& s = in->spec();
    if (s.nchannels != 1)
        throw VolumeError(file.string(), std::nullopt,
                          "the slice has " + std::to_string(s.nchannels) +
                              " channels; an image stack's slices are single-channel (grayscale) images");
    if (s.depth > 1)
        throw VolumeError(
            file.string(), std::nullopt,
            "the slice is itself a 3-D image (depth " + std::to_string(s.depth) + "); a stack takes 2-D slices");
    const auto type = slice_type(s.format);
    if (!type)
        throw VolumeError(file.string(), std::nullopt,
                          std::string("the slice's pixels are ") + s.format.c_str() +
                              "; an image stack reads 8- and 16-bit integers, half and float");
    if (s.width < 1 || s.height < 1) throw VolumeError(file.string(), std::nullopt, "the slice has no pixels");
    spec = {s.width, s.height, *type};
    return in;
}

Volume load_stack(const fs::path& source, const VolumeOptions& options, const ShapeCheck& check) {
    const std::vector<fs::path> slices = image_stack_slices(source);
    SliceSpec first;
    { auto in = open_slice(slices.front(), first); }
    const std::array<std::int64_t, 3> dims{first.width, first.height, std::int64_t(slices.size())};
    const glm::dvec3 spacing = options.spacing.value_or(glm::dvec3(1.0));
    check_spacing(spacing, source.string());
    const std::size_t width = voxel_size(first.type);
    checked_voxel_count(dims, width, source.string());
    if (check) check({dims, first.type});

    Volume volume;
    volume.dims = dims;
    volume.spacing = spacing;
    volume.type = first.type;
    volume.origin = source.string();
    const std::size_t slice_bytes = std::size_t(first.width) * std::size_t(first.height) * width;
    volume.voxels.resize(slice_bytes * slices.size());
    const auto row = static_cast<OIIO::stride_t>(std::size_t(first.width) * width);
    for (std::size_t k = 0; k < slices.size(); ++k) {
        SliceSpec spec;
        auto in = open_slice(slices[k], spec);
        if (spec.width != first.width || spec.height != first.height || spec.type != first.type)
            throw VolumeError(slices[k].string(), std::nullopt,
                              "slice " + std::to_string(k) + " is " + std::to_string(spec.width) + "x" +
                                  std::to_string(spec.height) + " " + std::string(to_string(spec.type)) +
                                  "; the stack's first slice (" + slices.front().filename().string() + ") is " +
                                  std::to_string(first.width) + "x" + std::to_string(first.height) + " " +
                                  std::string(to_string(first.type)));
        // Row 0 (the top) is the largest y: written from the slice's last row up.
        std::byte* top = volume.voxels.data() + k * slice_bytes + std::size_t(first.height - 1) * std::size_t(row);
        if (!in->read_image(0, 0, 0, 1, read_as(first.type), top, OIIO::AutoStride, -row)) {
            throw VolumeError(slices[k].string(), std::nullopt, "cannot read the slice's pixels: " + in->geterror());
        }
    }
    finish_volume(volume, options.nan);
    return volume;
}

bool names_stack(const fs::path& file) {
    std::error_code ec;
    return fs::is_directory(file, ec) || pattern_field(file.filename().string()).has_value();
}

}  // namespace

std::vector<std::filesystem::path> image_stack_slices(const std::filesystem::path& source) {
    std::error_code ec;
    if (fs::is_directory(source, ec)) return slices_of_folder(source);
    const auto field = pattern_field(source.filename().string());
    if (!field)
        throw VolumeError(source.string(), std::nullopt,
                          "an image stack is a folder of slices or a pattern with one %d or %0Nd field");
    return slices_of_pattern(source, *field);
}

bool image_stack_would_read(const std::filesystem::path& source, const std::filesystem::path& file) {
    std::error_code ec;
    const auto same_folder = [&](const fs::path& folder) {
        const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
        return fs::equivalent(folder, parent, ec);
    };
    const std::string name = file.filename().string();
    if (fs::is_directory(source, ec)) return !name.starts_with(".") && is_slice_name(file) && same_folder(source);
    const auto field = pattern_field(source.filename().string());
    return field && pattern_number(name, *field) &&
           same_folder(source.has_parent_path() ? source.parent_path() : fs::path("."));
}

extern const FileFormat image_stack_format{
    .name = "image stack",
    .extensions = {},
    .recognised_by = "a folder of .tif, .tiff or .png slices, or a name with a %d or %0Nd field",
    .sniff = nullptr,
    .names = names_stack,
    .options = {"spacing", "nan"},
    .why_no_options = "an image stack takes its dims and voxel type from its slices, and \"spacing\" from the scene",
    .load = load_stack,
    .files = image_stack_slices,
    .would_read = image_stack_would_read,
};

}  // namespace volcast::volume
