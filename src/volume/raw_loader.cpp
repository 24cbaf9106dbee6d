// Raw voxels: the scene names the layout (dims, type, byte order, header offset); the file must hold
// exactly that many bytes, so a wrong layout fails here instead of rendering garbage.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include "core/error.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

std::string os_reason(int error) { return std::generic_category().message(error); }

}  // namespace

Volume load_raw(const std::filesystem::path& file, const RawLayout& layout, const ShapeCheck& check,
                std::optional<double> nan) {
    const std::string name = file.string();
    check_spacing(layout.spacing, name);
    // Sizes first: a layout that cannot be right never reaches the allocator or the disk.
    const std::size_t width = voxel_size(layout.type);
    const std::size_t count = checked_voxel_count(layout.dims, width, name);
    const std::uint64_t data_bytes = static_cast<std::uint64_t>(count) * width;  // <= max_volume_bytes
    std::uint64_t needed = 0;
    if (__builtin_add_overflow(layout.offset, data_bytes, &needed)) {
        throw VolumeError(name, std::nullopt,
                          std::string("offset ") + std::to_string(layout.offset) + " plus " +
                              std::to_string(data_bytes) + " bytes of voxels overflows a 64-bit size");
    }

    std::error_code ec;
    check_regular_file(file, "raw");
    File f(std::fopen(name.c_str(), "rb"));
    if (!f) throw VolumeError(name, std::nullopt, std::string("cannot open: ") + os_reason(errno));
    const std::uintmax_t size = std::filesystem::file_size(file, ec);
    if (ec) throw VolumeError(name, std::nullopt, std::string("cannot read its size: ") + ec.message());
    if (size != needed) {
        throw VolumeError(name, std::nullopt,
                          std::string("file is ") + std::to_string(size) + " bytes, but dims " +
                              dims_string(layout.dims) + " of " + std::string(to_string(layout.type)) + " at offset " +
                              std::to_string(layout.offset) + " need " + std::to_string(needed) + " bytes");
    }

    if (check) check({layout.dims, layout.type});
    Volume volume;
    volume.dims = layout.dims;
    volume.spacing = layout.spacing;
    volume.type = layout.type;
    volume.origin = name;
    volume.voxels.resize(static_cast<std::size_t>(data_bytes));
    if (fseeko(f.get(), static_cast<off_t>(layout.offset), SEEK_SET) != 0) {
        throw VolumeError(
            name, std::nullopt,
            std::string("cannot seek to offset ") + std::to_string(layout.offset) + ": " + os_reason(errno));
    }
    const std::size_t got = std::fread(volume.voxels.data(), 1, volume.voxels.size(), f.get());
    if (got != volume.voxels.size()) {
        const std::string why = std::ferror(f.get()) ? os_reason(errno) : "the file ended early";
        throw VolumeError(name, std::nullopt,
                          std::string("read ") + std::to_string(got) + " of " + std::to_string(data_bytes) +
                              " voxel bytes from offset " + std::to_string(layout.offset) + ": " + why);
    }
    to_host_byte_order(volume.voxels, width, layout.endian);
    finish_volume(volume, nan);
    return volume;
}

}  // namespace volcast::volume

namespace volcast::volume {

// Raw voxels carry no header, so nothing in the bytes says "raw": a file is taken for raw when the scene
// gives a raw layout, or when it is called .raw (and then the layout's absence is the error to report).
extern const FileFormat raw_format{
    .name = "raw",
    .extensions = {".raw"},
    .recognised_by = "the scene gives no \"dims\" and \"type\" (raw voxels may have any file name)",
    .sniff = nullptr,
    .options = {"dims", "type", "endian", "offset", "spacing", "nan"},
    .why_no_options = "",
    .load =
        [](const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check) {
            require_option(options.dims.has_value(), "dims", "a raw file needs its dims");
            require_option(options.type.has_value(), "type", "a raw file needs its voxel type");
            return load_raw(file,
                            {*options.dims, *options.type, options.endian.value_or(Endian::little),
                             options.offset.value_or(0), options.spacing.value_or(glm::dvec3(1.0))},
                            check, options.nan);
        },
};

}  // namespace volcast::volume
