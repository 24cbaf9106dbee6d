#pragma once
// The volume sources volcast knows: file formats, recognised by their content (magic bytes) and then by
// their name, and generated volumes, by name. Each format or generator is one file that defines its
// entry; registry.cpp lists them, one line each. Whatever the source, the scene's options go to it
// whole, and it refuses those it does not take (OptionError), so the scene room needs no list of formats.
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "core/volume_options.h"
#include "volume/volume.h"

namespace volcast::volume {

// An option the source cannot take, one it needs and lacks, or a value it does not know. `option` is
// its scene key ("dims"), so the caller, which knows where the scene wrote it, can say so.
class OptionError : public InputError {
public:
    enum class Kind : std::uint8_t { refused, missing, invalid };
    OptionError(Kind kind, std::string option, const std::string& what)
        : InputError(what), kind(kind), option(std::move(option)) {}
    Kind kind;
    std::string option;
};

// The first bytes of a file, inflated when the file is gzip-compressed, for content sniffing.
struct FileHead {
    std::vector<std::byte> bytes;
    bool gzip = false;
};

struct FileFormat {
    std::string_view name;                     // "NIfTI-1", for messages
    std::vector<std::string_view> extensions;  // lower case, e.g. ".nii", ".nii.gz"
    std::string_view recognised_by;            // what its sniffer looks for, for messages
    // True when `head` is this format's. Null for a format with no magic (raw), which a file is taken
    // for only when the scene gives its layout (dims or type) or the file has its extension.
    bool (*sniff)(const FileHead& head);
    // True when the path itself says the format (a folder, a pattern of names): asked before any sniffer.
    bool (*names)(const std::filesystem::path& file) = nullptr;
    std::vector<std::string_view> options;  // the VolumeOptions keys it takes
    std::string_view why_no_options;        // why it refuses the others ("... come from the header")
    Volume (*load)(const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check);
    // The files it reads for `file`, when they are others than `file` itself (an image stack's slices).
    std::vector<std::filesystem::path> (*files)(const std::filesystem::path& file) = nullptr;
    // True when a file at `path` (existing or not) would be read for `file` next time: a new slice of a
    // stack. Null when only the files `files` lists are read.
    bool (*would_read)(const std::filesystem::path& file, const std::filesystem::path& path) = nullptr;
};

struct Generator {
    std::string_view name;  // "blobs", the scene's "procedural" value
    std::vector<std::string_view> options;
    std::string_view why_no_options;
    Volume (*make)(const VolumeOptions& options, const ShapeCheck& check);
};

std::span<const FileFormat* const> file_formats();
std::span<const Generator* const> generators();

// The format of `file`: the one whose sniffer knows its content; else raw when the scene gives a raw
// layout; else the one its name ends with. Otherwise an InputError "unsupported volume format" that
// says, for every format, why it was not taken, and lists what is supported.
const FileFormat& choose_format(const std::filesystem::path& file, const VolumeOptions& options);

// The files a volume source `file` reads: `file` itself, or what its format reads for it (an image stack's
// slices), so that no output replaces one. Never throws: what cannot be listed is the loader's to report.
std::vector<std::filesystem::path> source_files(const std::filesystem::path& file);

// Whether writing `path` would add to what the volume source `file` reads (FileFormat::would_read). Never
// throws.
bool source_would_read(const std::filesystem::path& file, const std::filesystem::path& path);

// Chooses the format, holds the options to what it takes (OptionError otherwise), and loads, calling
// `check` with the shape the volume will have (after "region" and "downsample") before reading voxels.
Volume load_file(const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check = {});
// The same for a generated volume; an unknown name is an OptionError on "procedural" with a hint.
Volume generate(std::string_view name, const VolumeOptions& options, const ShapeCheck& check = {});

// The options every source takes ("region", "downsample"): the registry applies them to what it gives.
inline constexpr std::string_view kEverySourceTakes[] = {"region", "downsample"};

// The shape `shape` becomes once the scene's "region" and "downsample" are applied. Throws OptionError
// (invalid, on "region") when the region reaches past the dims. Downsampling averages, so its result is
// float32 (float64 from 32- and 64-bit sources, which float32 would round).
VolumeShape reduced_shape(const VolumeShape& shape, const VolumeOptions& options);

// Applies "region" (the voxels kept; spacing and frame unchanged) and then "downsample" f (each voxel the
// mean of an f^3 block, fewer at the far faces where the dims do not divide; spacing times f).
Volume reduce_volume(Volume volume, const VolumeOptions& options);

// Throws OptionError(refused) for the first given option not in `accepted`, saying `why`.
void refuse_options_outside(const VolumeOptions& options, std::span<const std::string_view> accepted,
                            std::string_view why);

// Throws OptionError(missing) naming `option` and `why` it is needed when `present` is false.
void require_option(bool present, std::string_view option, std::string_view why);

}  // namespace volcast::volume
