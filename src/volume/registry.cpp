#include "volume/registry.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>

#include "core/suggest.h"
#include "core/text.h"

namespace volcast::volume {

// Each loader file defines its entry.
extern const FileFormat nifti_format;
extern const FileFormat nifti2_format;
extern const FileFormat nrrd_format;
extern const FileFormat metaimage_format;
extern const FileFormat raw_format;
extern const FileFormat image_stack_format;
extern const FileFormat dicom_format;
extern const FileFormat analyze_format;
extern const FileFormat vdb_format;
extern const Generator sphere_generator, blobs_generator, marschner_lobb_generator;

namespace {

// Sniffed in this order; raw, which has no magic, last. DICOM folders and image stacks are also known by
// their path (FileFormat::names), DICOM first.
constexpr std::array<const FileFormat*, 9> kFormats{&nifti_format, &nifti2_format,    &analyze_format,
                                                    &nrrd_format,  &metaimage_format, &vdb_format,
                                                    &dicom_format, &raw_format,       &image_stack_format};
constexpr std::array<const Generator*, 3> kGenerators{&sphere_generator, &blobs_generator, &marschner_lobb_generator};

// Enough for every header we sniff (NIfTI-1's magic ends at byte 348).
constexpr std::size_t kHeadBytes = 4096;

std::string quoted(std::string_view text) { return "\"" + std::string(text) + "\""; }

std::string joined(std::span<const std::string_view> names) {
    std::string out;
    for (std::string_view name : names) out += (out.empty() ? "" : ", ") + std::string(name);
    return out;
}

// Reads the first bytes of a regular file (never a FIFO or device, which could block); empty when the
// file cannot be read, in which case the chosen loader says why.
FileHead read_head(const std::filesystem::path& file) {
    FileHead head;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) return head;
    struct Closer {
        void operator()(gzFile f) const { gzclose(f); }
    };
    std::unique_ptr<gzFile_s, Closer> in(gzopen(file.c_str(), "rb"));
    if (!in) return head;
    head.bytes.resize(kHeadBytes);
    const int got = gzread(in.get(), head.bytes.data(), static_cast<unsigned>(kHeadBytes));
    head.bytes.resize(got > 0 ? static_cast<std::size_t>(got) : 0);
    head.gzip = gzdirect(in.get()) == 0;
    return head;
}

bool has_extension(const std::filesystem::path& file, const FileFormat& format) {
    const std::string name = ascii_lowercase(file.filename().string());
    return std::any_of(format.extensions.begin(), format.extensions.end(),
                       [&](std::string_view ext) { return name.size() > ext.size() && name.ends_with(ext); });
}

}  // namespace

std::span<const FileFormat* const> file_formats() { return kFormats; }
std::span<const Generator* const> generators() { return kGenerators; }

void refuse_options_outside(const VolumeOptions& options, std::span<const std::string_view> accepted,
                            std::string_view why) {
    for (std::string_view key : options.given()) {
        if (std::ranges::find(kEverySourceTakes, key) != std::end(kEverySourceTakes)) continue;
        if (std::find(accepted.begin(), accepted.end(), key) == accepted.end())
            throw OptionError(OptionError::Kind::refused, std::string(key),
                              quoted(key) + " is not allowed here: " + std::string(why));
    }
}

void require_option(bool present, std::string_view option, std::string_view why) {
    if (!present)
        throw OptionError(OptionError::Kind::missing, std::string(option),
                          "missing required key " + quoted(option) + " (" + std::string(why) + ")");
}

const FileFormat& choose_format(const std::filesystem::path& file, const VolumeOptions& options) {
    // A raw layout says the path is one file of voxels, whatever its name or kind (a folder is then the
    // raw loader's to refuse).
    const bool raw_layout = options.dims || options.type;
    for (const FileFormat* format : kFormats)
        if (!raw_layout && format->names && format->names(file)) return *format;
    const FileHead head = read_head(file);
    for (const FileFormat* format : kFormats)
        if (format->sniff && !head.bytes.empty() && format->sniff(head)) return *format;
    // No magic matched. A raw layout in the scene says what the bytes are; else the name may.
    if (raw_layout) return raw_format;
    for (const FileFormat* format : kFormats)
        if (has_extension(file, *format)) return *format;

    std::error_code ec;
    const auto status = std::filesystem::status(file, ec);
    // A symlink loop or an unreadable folder is not "not found": say what the system said.
    if (ec && ec != std::errc::no_such_file_or_directory)
        throw InputError(file.string() + ": cannot read the volume file (" + ec.message() + ")");
    if (status.type() == std::filesystem::file_type::not_found)
        throw InputError(file.string() + ": volume file not found");
    if (status.type() == std::filesystem::file_type::directory)
        throw InputError(file.string() + ": is a directory, not a volume file");
    // Every format's reason, then the list of what is supported: "NIfTI-1 (.nii, .nii.gz), raw (.raw)".
    std::string reasons, supported;
    for (const FileFormat* format : kFormats) {
        reasons += "; not " + std::string(format->name) + ": ";
        reasons += format->sniff   ? "no " + std::string(format->recognised_by) + (head.gzip ? " (after gunzip)" : "")
                   : format->names ? "not " + std::string(format->recognised_by)
                                   : std::string(format->recognised_by);
        supported += (supported.empty() ? "" : ", ") + std::string(format->name) + " (" +
                     (format->extensions.empty() ? std::string(format->recognised_by) : joined(format->extensions)) +
                     ")";
    }
    throw InputError(file.string() + ": unsupported volume format" + reasons + ". Supported: " + supported);
}

std::vector<std::filesystem::path> source_files(const std::filesystem::path& file) {
    try {
        const FileFormat& format = choose_format(file, {});
        if (format.files) return format.files(file);
    } catch (const InputError&) {
        // Not readable as any format: the loader says so.
    }
    return {file};
}

bool source_would_read(const std::filesystem::path& file, const std::filesystem::path& path) {
    try {
        const FileFormat& format = choose_format(file, {});
        return format.would_read && format.would_read(file, path);
    } catch (const InputError&) {
        return false;  // not readable as any format: the loader says so
    }
}

namespace {

// The source's shape as the caller will get it: reduced, then judged by the caller's check.
ShapeCheck reduced_check(const VolumeOptions& options, const ShapeCheck& check) {
    return [&options, &check](const VolumeShape& shape) {
        const VolumeShape reduced = reduced_shape(shape, options);
        if (check) check(reduced);
    };
}

}  // namespace

Volume load_file(const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check) {
    const FileFormat& format = choose_format(file, options);
    refuse_options_outside(options, format.options, format.why_no_options);
    return reduce_volume(format.load(file, options, reduced_check(options, check)), options);
}

Volume generate(std::string_view name, const VolumeOptions& options, const ShapeCheck& check) {
    std::vector<std::string_view> names;
    for (const Generator* generator : kGenerators) {
        if (generator->name == name) {
            refuse_options_outside(options, generator->options, generator->why_no_options);
            return reduce_volume(generator->make(options, reduced_check(options, check)), options);
        }
        names.push_back(generator->name);
    }
    const auto hint = closest(name, names);
    std::string expected;
    for (std::string_view n : names) expected += (expected.empty() ? "" : ", ") + quoted(n);
    throw OptionError(OptionError::Kind::invalid, "procedural",
                      "unknown procedural volume " + quoted(name.substr(0, utf8_floor(name, 60))) +
                          (hint ? " (did you mean " + quoted(*hint) + "?)" : "") + "; expected one of " + expected);
}

}  // namespace volcast::volume
