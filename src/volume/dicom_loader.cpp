// A DICOM series: the single-frame slices of one series (a folder, or any one file of it), read through
// GDCM, which knows the transfer syntaxes (JPEG, JPEG 2000, RLE ...) a hand-written reader would not.
// Slices are ordered by their position along the slice normal (never by file name), must be evenly
// spaced (a missing slice shows as a gap) and stacked along the normal (a gantry tilt shears the volume);
// both are refused with the positions named. Stored values become data units by each slice's rescale
// slope and intercept (Hounsfield units for CT). The frame is the patient's (LPS) orientation.
#include <gdcmAttribute.h>
#include <gdcmImageHelper.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <system_error>
#include <vector>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "volume/payload.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

namespace fs = std::filesystem;

// "DICM" at byte 128, after the preamble (PS3.10 7.1).
bool has_dicm(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    char magic[4] = {};
    in.seekg(128);
    return in.read(magic, 4) && std::memcmp(magic, "DICM", 4) == 0;
}

std::vector<fs::path> regular_files(const fs::path& folder) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        std::error_code type_ec;
        if (!entry.path().filename().string().starts_with(".") && entry.is_regular_file(type_ec))
            files.push_back(entry.path());
    }
    if (ec) throw VolumeError(folder.string(), std::nullopt, "cannot list the DICOM series' folder: " + ec.message());
    std::sort(files.begin(), files.end());
    return files;
}

// The folder a series is read from: `source` itself, or the folder of the one file given.
fs::path series_folder(const fs::path& source) {
    std::error_code ec;
    if (fs::is_directory(source, ec)) return source;
    return source.has_parent_path() ? source.parent_path() : fs::path(".");
}

std::string trimmed(std::string text) {
    while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
    return text;
}

struct Slice {
    fs::path file;
    glm::dvec3 position{};           // Image Position (Patient), mm, LPS
    glm::dvec3 row{}, column{};      // Image Orientation (Patient): along a row (x), down a column (y)
    glm::dvec2 pixel_spacing{};      // between columns (x), between rows (y)
    std::array<unsigned, 2> size{};  // columns, rows
    VoxelType type = VoxelType::uint16;
    double slope = 1.0, intercept = 0.0;
    double along = 0.0;  // position along the slice normal
};

std::optional<VoxelType> voxel_type(const gdcm::PixelFormat& format) {
    switch (format.GetScalarType()) {
        case gdcm::PixelFormat::UINT8:
            return VoxelType::uint8;
        case gdcm::PixelFormat::INT8:
            return VoxelType::int8;
        case gdcm::PixelFormat::UINT16:
            return VoxelType::uint16;
        case gdcm::PixelFormat::INT16:
            return VoxelType::int16;
        case gdcm::PixelFormat::UINT32:
            return VoxelType::uint32;
        case gdcm::PixelFormat::INT32:
            return VoxelType::int32;
        default:
            return std::nullopt;  // 12-bit packed, float, 64-bit: not single-frame CT/MR storage
    }
}

// GDCM as Debian builds it keeps its assertions: some malformed files abort the process inside its parser
// or codecs (found by fuzzing: a file meta element one byte long). So each file is read and decoded
// whole first in a child process; only a file that survives it is read here. Throws naming the file.
void check_gdcm_survives(const fs::path& file) {
    const pid_t child = ::fork();
    if (child < 0) throw VolumeError(file.string(), std::nullopt, "cannot start the DICOM check (fork failed)");
    if (child == 0) {
        // The child dies of what GDCM does, not of the handlers its parent installed (a fuzzer's, a
        // sanitizer's): the parent reads the signal from its status.
        for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) ::signal(sig, SIG_DFL);
        gdcm::Trace::WarningOff();
        gdcm::Trace::ErrorOff();
        gdcm::ImageReader reader;
        reader.SetFileName(file.c_str());
        bool ok = reader.Read();
        if (ok) {
            const gdcm::Image& image = reader.GetImage();
            std::vector<char> pixels(image.GetBufferLength());
            ok = image.GetBuffer(pixels.data());
        }
        ::_exit(ok ? 0 : 1);
    }
    int status = 0;
    while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {}
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    throw VolumeError(file.string(), std::nullopt,
                      WIFSIGNALED(status) ? "a malformed DICOM file (GDCM's reader stopped on it with signal " +
                                                std::to_string(WTERMSIG(status)) + ")"
                                          : std::string("a DICOM file GDCM cannot read or decode"));
}

// The header of `file` (up to the pixel data), or nullopt for a file that is not DICOM.
std::optional<Slice> read_slice_header(const fs::path& file, std::string& series) {
    if (!has_dicm(file)) return std::nullopt;
    check_gdcm_survives(file);
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    if (!reader.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010)))
        throw VolumeError(file.string(), std::nullopt, "GDCM cannot read this DICOM file's header");
    const gdcm::File& f = reader.GetFile();
    const gdcm::DataSet& ds = f.GetDataSet();
    const auto fail = [&](const std::string& why) { return VolumeError(file.string(), std::nullopt, why); };
    gdcm::StringFilter strings;
    strings.SetFile(f);
    series = trimmed(strings.ToString(gdcm::Tag(0x0020, 0x000e)));
    for (const auto& [tag, name] : {std::pair{gdcm::Tag(0x0020, 0x0032), "Image Position (Patient) (0020,0032)"},
                                    std::pair{gdcm::Tag(0x0020, 0x0037), "Image Orientation (Patient) (0020,0037)"},
                                    std::pair{gdcm::Tag(0x0028, 0x0030), "Pixel Spacing (0028,0030)"}}) {
        if (!ds.FindDataElement(tag) || ds.GetDataElement(tag).IsEmpty())
            throw fail(std::string("the slice has no ") + name + "; a volume needs every slice's place");
    }
    const std::vector<unsigned> dims = gdcm::ImageHelper::GetDimensionsValue(f);
    if (dims.size() >= 3 && dims[2] > 1)
        throw fail("a multi-frame DICOM image (" + std::to_string(dims[2]) +
                   " frames); volcast reads series of single-frame slices");
    Slice s;
    s.file = file;
    s.size = {dims.at(0), dims.at(1)};
    const gdcm::PixelFormat format = gdcm::ImageHelper::GetPixelFormatValue(f);
    if (format.GetSamplesPerPixel() != 1)
        throw fail("the slice has " + std::to_string(format.GetSamplesPerPixel()) +
                   " samples per pixel; a volume's slices are grayscale");
    const auto type = voxel_type(format);
    if (!type) throw fail(std::string("pixels of ") + format.GetScalarTypeAsString() + " are not read");
    s.type = *type;
    gdcm::Attribute<0x0020, 0x0032> position;
    position.SetFromDataSet(ds);
    gdcm::Attribute<0x0020, 0x0037> orientation;
    orientation.SetFromDataSet(ds);
    gdcm::Attribute<0x0028, 0x0030> spacing;
    spacing.SetFromDataSet(ds);
    s.position = {position.GetValue(0), position.GetValue(1), position.GetValue(2)};
    s.row = {orientation.GetValue(0), orientation.GetValue(1), orientation.GetValue(2)};
    s.column = {orientation.GetValue(3), orientation.GetValue(4), orientation.GetValue(5)};
    s.pixel_spacing = {spacing.GetValue(1), spacing.GetValue(0)};  // (0028,0030) is row spacing first
    if (!(glm::length(s.row) > 0.5) || !(glm::length(s.column) > 0.5) ||
        std::abs(glm::dot(glm::normalize(s.row), glm::normalize(s.column))) > 1e-3)
        throw fail("Image Orientation (Patient) (0020,0037) is not two perpendicular directions");
    s.row = glm::normalize(s.row);
    s.column = glm::normalize(s.column);
    const std::vector<double> rescale = gdcm::ImageHelper::GetRescaleInterceptSlopeValue(f);
    s.intercept = rescale.at(0);
    s.slope = rescale.at(1);
    if (!std::isfinite(s.slope) || s.slope == 0.0 || !std::isfinite(s.intercept))
        throw fail("Rescale Slope (0028,1053) and Intercept (0028,1052) must be finite, the slope not 0");
    return s;
}

std::string mm(double value) { return number_string(std::round(value * 1000.0) / 1000.0) + " mm"; }

// The slices of the series `source` names (a folder of one series, or one file of a series), ordered
// along their normal and judged: one grid, evenly spaced, stacked along the normal.
std::vector<Slice> series_slices(const fs::path& source) {
    std::error_code ec;
    const bool folder = fs::is_directory(source, ec);
    std::string wanted;
    if (!folder) {
        check_regular_file(source, "DICOM");
        if (!read_slice_header(source, wanted))
            throw VolumeError(source.string(), std::nullopt, "not a DICOM file (no \"DICM\" at byte 128)");
    }
    std::map<std::string, std::vector<Slice>> by_series;
    for (const fs::path& file : regular_files(series_folder(source))) {
        std::string series;
        if (auto slice = read_slice_header(file, series)) by_series[series].push_back(std::move(*slice));
    }
    if (by_series.empty())
        throw VolumeError(source.string(), std::nullopt,
                          "the folder holds no DICOM file (none has \"DICM\" at byte 128)");
    if (folder && by_series.size() > 1) {
        std::string list;
        for (const auto& [uid, slices] : by_series)
            list += "\n  " + (uid.empty() ? std::string("(no Series Instance UID)") : uid) + ": " +
                    std::to_string(slices.size()) + " slice(s), e.g. " + slices.front().file.filename().string();
        throw VolumeError(source.string(), std::nullopt,
                          "the folder holds " + std::to_string(by_series.size()) +
                              " DICOM series; name one file of the one to render as volume.file:" + list);
    }
    std::vector<Slice> slices = folder ? std::move(by_series.begin()->second) : std::move(by_series[wanted]);

    const Slice& first = slices.front();
    const glm::dvec3 normal = glm::normalize(glm::cross(first.row, first.column));
    for (Slice& s : slices) {
        const auto differs = [&](const std::string& what) {
            return VolumeError(
                s.file.string(), std::nullopt,
                what + " differs from " + first.file.filename().string() + "'s; a series' slices share one grid");
        };
        if (s.size != first.size) throw differs("the slice's size");
        if (s.type != first.type) throw differs("the slice's pixel type");
        if (glm::length(s.row - first.row) > 1e-4 || glm::length(s.column - first.column) > 1e-4)
            throw differs("Image Orientation (Patient)");
        if (glm::length(s.pixel_spacing - first.pixel_spacing) > 1e-4 * glm::length(first.pixel_spacing))
            throw differs("Pixel Spacing");
        s.along = glm::dot(s.position, normal);
    }
    std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });
    if (slices.size() == 1)
        throw VolumeError(source.string(), std::nullopt, "the series has one slice; a volume needs at least two");
    // The spacing most slices keep (the median gap): a missing slice shows as the one gap that differs.
    std::vector<double> gaps;
    for (std::size_t k = 1; k < slices.size(); ++k) gaps.push_back(slices[k].along - slices[k - 1].along);
    std::nth_element(gaps.begin(), gaps.begin() + std::ptrdiff_t(gaps.size() / 2), gaps.end());
    const double step = gaps[gaps.size() / 2];
    for (std::size_t k = 1; k < slices.size(); ++k) {
        const Slice &a = slices[k - 1], &b = slices[k];
        const double gap = b.along - a.along;
        if (!(gap > 1e-6 * std::max(1.0, std::abs(step))))
            throw VolumeError(source.string(), std::nullopt,
                              a.file.filename().string() + " and " + b.file.filename().string() +
                                  " lie at the same position (" + mm(a.along) + " along the slice normal)");
        if (std::abs(gap - step) > 0.01 * step + 1e-4)
            throw VolumeError(source.string(), std::nullopt,
                              "uneven slice spacing: " + mm(gap) + " from " + a.file.filename().string() + " to " +
                                  b.file.filename().string() + ", " + mm(step) +
                                  " elsewhere (a missing slice, or a series of mixed spacing)");
        // Stacked along the normal: the position moves along it, not across (a gantry tilt shears).
        const glm::dvec3 moved = b.position - a.position;
        const double across = glm::length(moved - glm::dot(moved, normal) * normal);
        if (across > 0.01 * gap + 1e-4)
            throw VolumeError(
                source.string(), std::nullopt,
                "the slices are sheared: from " + a.file.filename().string() + " to " + b.file.filename().string() +
                    " the position moves " + mm(across) + " across the slice plane (a gantry tilt of " +
                    number_string(std::round(std::atan2(across, gap) * 180.0 / std::numbers::pi * 100.0) / 100.0) +
                    " degrees); resample the series onto an orthogonal grid first");
    }
    return slices;
}

template <class T>
void rescale_into(const std::byte* stored, std::size_t count, double slope, double intercept, float* out) {
    for (std::size_t i = 0; i < count; ++i) {
        T v;
        std::memcpy(&v, stored + i * sizeof(T), sizeof(T));
        out[i] = float(double(v) * slope + intercept);
    }
}

// GDCM reports what it repairs (a defaulted Photometric Interpretation ...) on stderr; volcast says
// what matters itself.
void quiet_gdcm() {
    gdcm::Trace::WarningOff();
    gdcm::Trace::DebugOff();
    gdcm::Trace::ErrorOff();
}

Volume load_series(const fs::path& source, const VolumeOptions&, const ShapeCheck& check) {
    quiet_gdcm();
    const std::vector<Slice> slices = series_slices(source);
    const Slice& first = slices.front();
    // One slope and intercept for the series: the volume's scale. Slices that differ (PET often does):
    // data values computed per slice, in float32.
    const bool shared = std::all_of(slices.begin(), slices.end(), [&](const Slice& s) {
        return s.slope == first.slope && s.intercept == first.intercept;
    });
    const VoxelType type = shared ? first.type : VoxelType::float32;
    const std::array<std::int64_t, 3> dims{first.size[0], first.size[1], std::int64_t(slices.size())};
    // Evenly spaced (series_slices): the mean gap is every gap.
    const glm::dvec3 spacing(first.pixel_spacing.x, first.pixel_spacing.y,
                             (slices.back().along - first.along) / double(slices.size() - 1));
    check_spacing(spacing, source.string());
    const std::size_t count = checked_voxel_count(dims, voxel_size(type), source.string());
    if (check) check({dims, type});

    Volume volume;
    volume.dims = dims;
    volume.spacing = spacing;
    volume.type = type;
    volume.origin = source.string();
    if (shared) {
        volume.scale = first.slope;
        volume.offset = first.intercept;
    }
    volume.voxels.resize(count * voxel_size(type));
    const std::size_t per_slice = std::size_t(first.size[0]) * first.size[1];
    const std::size_t stored_bytes = per_slice * voxel_size(first.type);
    std::vector<std::byte> buffer(stored_bytes);
    for (std::size_t k = 0; k < slices.size(); ++k) {
        gdcm::ImageReader reader;
        reader.SetFileName(slices[k].file.c_str());
        if (!reader.Read())
            throw VolumeError(slices[k].file.string(), std::nullopt, "GDCM cannot read this slice's pixels");
        const gdcm::Image& image = reader.GetImage();
        if (image.GetBufferLength() != stored_bytes)
            throw VolumeError(slices[k].file.string(), std::nullopt,
                              "the slice's pixel data is " + std::to_string(image.GetBufferLength()) + " bytes; " +
                                  std::to_string(first.size[0]) + "x" + std::to_string(first.size[1]) + " " +
                                  std::string(to_string(first.type)) + " pixels are " + std::to_string(stored_bytes));
        std::byte* into = shared ? volume.voxels.data() + k * stored_bytes : buffer.data();
        if (!image.GetBuffer(reinterpret_cast<char*>(into)))
            throw VolumeError(slices[k].file.string(), std::nullopt, "GDCM cannot decode this slice's pixels");
        if (!shared) {
            auto* out = reinterpret_cast<float*>(volume.voxels.data()) + k * per_slice;
            with_stored_type(first.type, [&](auto tag) {
                rescale_into<decltype(tag)>(buffer.data(), per_slice, slices[k].slope, slices[k].intercept, out);
            });
        }
    }
    // Voxel x runs along a row, y down a column, z along the normal in order of position: LPS directions.
    volume.frame =
        ras_frame(glm::dmat3(first.row, first.column, glm::normalize(glm::cross(first.row, first.column))), true, true);
    // Voxel (0, 0, 0) is the first slice's first pixel, at its Image Position (Patient), LPS.
    volume.frame_origin = glm::dvec3(-slices.front().position.x, -slices.front().position.y, slices.front().position.z);
    finish_volume(volume);
    return volume;
}

bool is_dicom(const FileHead& head) {
    return head.bytes.size() >= 132 && !head.gzip && std::memcmp(head.bytes.data() + 128, "DICM", 4) == 0;
}

// A folder is a DICOM series when a file in it is DICOM (the first few are looked at).
bool names_series(const fs::path& file) {
    std::error_code ec;
    if (!fs::is_directory(file, ec)) return false;
    int looked = 0;
    for (const auto& entry : fs::directory_iterator(file, ec)) {
        std::error_code type_ec;
        if (entry.path().filename().string().starts_with(".") || !entry.is_regular_file(type_ec)) continue;
        if (has_dicm(entry.path())) return true;
        if (++looked == 8) break;
    }
    return false;
}

// For the output guard: every DICOM file in the series' folder (the series and its neighbours), known by
// its magic alone: no slice is parsed (or forked for) twice to say which files are inputs.
std::vector<fs::path> series_files(const fs::path& source) {
    std::vector<fs::path> files;
    for (const fs::path& file : regular_files(series_folder(source)))
        if (has_dicm(file)) files.push_back(file);
    return files;
}

}  // namespace

extern const FileFormat dicom_format{
    .name = "DICOM",
    .extensions = {".dcm"},
    .recognised_by = "DICOM magic (\"DICM\" at byte 128, or a folder of such files)",
    .sniff = is_dicom,
    .names = names_series,
    .options = {},
    .why_no_options = "dims, type, spacing and orientation come from the DICOM headers",
    .load = load_series,
    .files = series_files,
};

}  // namespace volcast::volume
