#pragma once
// A volume on the host: dims, spacing and voxels in their native type, x fastest, host byte order.
// Data values are `scale * stored + offset` (NIfTI scl_slope / scl_inter; 1 and 0 otherwise).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "core/voxel_type.h"

namespace volcast::volume {

// A volume kept as bricks of 8^3 voxels (OpenVDB's leaves), so that memory grows with what the volume holds,
// not with its bounding box. The brick grid is the source's own (its leaves' alignment): voxel (0, 0, 0)
// lies at grid position `shift`, and cell c covers grid positions [8c, 8c + 8) per axis. A cell either
// holds a brick of its 512 values or reads as one constant (a tile's value, or the background).
// Invariant (make_sparse keeps it): a cell without a brick reads as the same constant as its seven
// neighbours toward +x, +y and +z, so every trilinear footprint whose lower corner lies in it is that
// constant, and one look into the table answers a sample.
struct SparseBricks {
    static constexpr std::int64_t kEdge = 8;
    std::array<std::int64_t, 3> shift{};  // grid position of voxel (0, 0, 0), 0..7 per axis
    std::array<std::int64_t, 3> grid{};   // cells per axis: ceil((dims + shift) / 8)
    std::vector<std::uint32_t> brick;     // per cell, x fastest: 1 + its brick's index, or 0: a constant
    std::vector<float> constant;          // per cell: what a cell without a brick reads as (data units)
    std::vector<float> values;            // 512 per brick, x fastest within it (data units)
    std::size_t leaves = 0;               // bricks that hold the source's own voxels (the rest pad footprints)

    std::size_t brick_count() const { return values.size() / std::size_t(kEdge * kEdge * kEdge); }
    std::size_t cell_index(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
        return std::size_t(cx + grid[0] * (cy + grid[1] * cz));
    }
    // The value at grid position (gx, gy, gz), within the grid.
    float at(std::int64_t gx, std::int64_t gy, std::int64_t gz) const;
};

// The cells a volume's NaN voxels touch ("nan": "transparent"): cell c spans grid points c .. c + 1 per
// axis, from -1 (the clamp margin before the first voxel centre) to dims - 1, its corners clamped to the
// volume, as a trilinear sample blends them. A cell with a NaN corner holds no field: nothing is seen in it.
// One bit per cell, x fastest, at (c + 1) over a grid of dims + 1 per axis.
struct NanCells {
    std::array<std::int64_t, 3> grid{};  // dims + 1
    std::vector<std::uint32_t> bits;
    std::size_t nan_voxels = 0;
    bool at(std::int64_t cx, std::int64_t cy, std::int64_t cz) const {
        const auto i = std::size_t((cx + 1) + grid[0] * ((cy + 1) + grid[1] * (cz + 1)));
        return (bits[i >> 5] >> (i & 31u)) & 1u;
    }
};

struct Volume {
    std::array<std::int64_t, 3> dims{};
    glm::dvec3 spacing{1.0};
    VoxelType type = VoxelType::float32;
    std::vector<std::byte> voxels;  // dims[0]*dims[1]*dims[2]*voxel_size(type) bytes
    double scale = 1.0;
    double offset = 0.0;
    double min_value = 0.0;  // data units, over all voxels
    double max_value = 0.0;
    std::string origin;  // where it came from, for messages and metadata
    // The file's anatomical frame, when it states one (NIfTI sform or qform): column a is the world (RAS:
    // x right, y anterior, z superior) direction of voxel axis a, unit length.
    std::optional<glm::dmat3> frame;
    // With a frame, where the file puts voxel (0, 0, 0)'s centre in the same world (RAS, its length unit):
    // NIfTI's sform translation or qoffset, NRRD's space origin, MetaImage's Offset, DICOM's first slice.
    std::optional<glm::dvec3> frame_origin;
    // Where the box's centre lies in the world: the origin (the contract's centred box) unless the volume
    // was placed by its file's frame and origin (place_volume). The kernels march a box centred on the
    // origin; the camera is moved by -centre instead.
    glm::dvec3 centre{0.0};
    // And the world direction of each of the box's axes (columns, orthonormal): the identity, or what an
    // oblique frame turns beyond the axis-aligned frame its voxels were brought to (reorient_to_frame).
    glm::dmat3 rotation{1.0};
    // Set when NaN voxels were kept ("nan": "transparent") and mark_nan_cells found some: they then read as
    // the lowest value (where a gradient or a brick's range reaches them) and these cells are empty.
    std::optional<NanCells> nan_cells;
    // Set for a volume kept sparse: `voxels` is then empty, the type float32, scale 1 and offset 0.
    std::optional<SparseBricks> sparse;
    // What the file's header says beyond dims, type, spacing and frame, one fact per line (volcast info).
    std::vector<std::string> header_facts;

    std::size_t voxel_count() const;
    double stored(std::size_t index) const;                              // the stored number (dense only)
    double value(std::int64_t i, std::int64_t j, std::int64_t k) const;  // data units
    glm::dvec3 extent() const { return glm::dvec3(dims[0], dims[1], dims[2]) * spacing; }
};

// Calls `f` with a value of the C++ type that stores `type` (std::uint8_t{} .. double{}), so that a loop
// over voxels is compiled once per type instead of switching per voxel.
template <class F>
decltype(auto) with_stored_type(VoxelType type, F&& f) {
    switch (type) {
        case VoxelType::uint8:
            return f(std::uint8_t{});
        case VoxelType::int8:
            return f(std::int8_t{});
        case VoxelType::uint16:
            return f(std::uint16_t{});
        case VoxelType::int16:
            return f(std::int16_t{});
        case VoxelType::uint32:
            return f(std::uint32_t{});
        case VoxelType::int32:
            return f(std::int32_t{});
        case VoxelType::float32:
            return f(float{});
        case VoxelType::float64:
            return f(double{});
    }
    return f(std::uint8_t{});  // unreachable for a valid enum
}

// What a volume will be, known from a header (or a scene's layout) before its voxels are read.
struct VolumeShape {
    std::array<std::int64_t, 3> dims{};
    VoxelType type = VoxelType::float32;
    std::uint64_t bricks = 0;  // a sparse volume's 8^3 bricks (SparseBricks); 0 for a dense one
};

// Called by a loader once the shape is known and checked, before the voxels are allocated or read: a
// caller that cannot take the volume (a device too small for it) throws, and nothing more is read.
using ShapeCheck = std::function<void(const VolumeShape&)>;

struct RawLayout {
    std::array<std::int64_t, 3> dims{};
    VoxelType type = VoxelType::uint8;
    Endian endian = Endian::little;
    std::uint64_t offset = 0;
    glm::dvec3 spacing{1.0};
};

enum class ProceduralKind : std::uint8_t { sphere, blobs, marschner_lobb };

// Each loader validates everything before it allocates (checked 64-bit sizes, and the file's length
// where it is known), rejects non-finite voxels (naming their count and the first index) and values
// the float32 renderer cannot hold, and fills min_value / max_value.
// Errors are InputError naming the file and, where it helps, the byte offset.
// `nan`, when given, is what NaN voxels become (data units), instead of an error (finish_volume).
Volume load_raw(const std::filesystem::path& file, const RawLayout& layout, const ShapeCheck& check = {},
                std::optional<double> nan = std::nullopt);
// .nii or .nii.gz; `index` picks one 3-D volume of a 4-D file (dim[4] > 1), which then needs it.
Volume load_nifti(const std::filesystem::path& file, std::optional<std::int64_t> index = std::nullopt,
                  const ShapeCheck& check = {}, std::optional<double> nan = std::nullopt);
// .nrrd or .nhdr with its data file
Volume load_nrrd(const std::filesystem::path& file, const ShapeCheck& check = {},
                 std::optional<double> nan = std::nullopt);
// .mha or .mhd with its data file
Volume load_metaimage(const std::filesystem::path& file, const ShapeCheck& check = {},
                      std::optional<double> nan = std::nullopt);
Volume make_procedural(ProceduralKind kind, std::array<std::int64_t, 3> dims, glm::dvec3 spacing);

// Brick table of a sparse volume of `dims` whose voxel (0, 0, 0) lies at grid position `shift`: `leaf` and
// `constant` (per cell, x fastest) say which cells hold voxels of their own and what the others read as.
// Gives every cell that needs one a brick (the leaves, and each cell a footprint reaching a leaf or a
// change of constant starts in: the invariant of SparseBricks), with values still unset; `values` is sized.
// Throws VolumeError naming `what` when the table itself would pass max_volume_bytes.
SparseBricks plan_sparse(std::array<std::int64_t, 3> dims, std::array<std::int64_t, 3> shift,
                         const std::vector<std::uint8_t>& leaf, std::vector<float> constant, const std::string& what);

// The cells a sparse volume of `dims` at `shift` has (its brick table's length), checked against
// max_volume_bytes at 8 bytes per cell.
std::size_t sparse_cell_count(std::array<std::int64_t, 3> dims, std::array<std::int64_t, 3> shift,
                              const std::string& what);

// Calls f(value, count) for runs of equal values (data units) that together cover every voxel once:
// each voxel of a dense volume, a brick's voxels within the volume, and a constant cell's count.
void for_each_value(const Volume& volume, const std::function<void(double, std::uint64_t)>& f);

// What reorient_to_frame did: the frame's axis codes before ("LAS"), and how far the frame is from the
// nearest axis-aligned one (0 for an axis-aligned frame), in degrees.
struct Reorientation {
    std::string codes;
    double oblique_degrees = 0.0;
};

// The file's frame as three letters, one per voxel axis, naming the direction each increases toward (R or
// L, A or P, S or I) of its nearest world axis: "RAS" for the world's own.
std::string axis_codes(const glm::dmat3& frame);

// The frame's codes and obliqueness, as reorient_to_frame would report them.
Reorientation describe_frame(const glm::dmat3& frame);

// The world position of the box's centre that the file's frame and origin state (voxel axes as stored,
// before reorient_to_frame): the origin plus each axis's direction times half its voxels' span. The
// world origin when the file states none.
glm::dvec3 file_box_centre(const Volume& volume);

// Brings the voxels into the world's axes: voxel axis a becomes the one nearest world axis a, increasing
// toward R, A, S, so that the contract's box (voxel axes = world axes) shows the anatomy as the file says.
// Axis-aligned frames are exact (a permutation and flips of the voxels); an oblique one is brought to its
// nearest axis-aligned frame, and `rotation` takes the box the rest of the way (the frame's directions
// made orthonormal, a shear dropped). A volume without a frame is left alone.
Reorientation reorient_to_frame(Volume& volume);

// The largest voxel array a loader will allocate: 16 GiB, well past any GPU's 3D-image limit, so a
// corrupt header fails with a message instead of an allocation the machine cannot make.
inline constexpr std::uint64_t max_volume_bytes = std::uint64_t{1} << 34;

// The renderer works in float32: voxel spacing outside [min_spacing, max_spacing] loses the box and
// its steps to rounding (float32 keeps ~7 digits and ends near 1e38 and 1e-38), and data values past
// max_abs_value, or a range (max - min) past it, overflow once mapped to transfer-function entries.
// Both bounds leave orders of magnitude to spare on each side, so no real scan comes near them.
inline constexpr double min_spacing = 1e-9;
inline constexpr double max_spacing = 1e9;
inline constexpr double max_abs_value = 1e30;

// Throws InputError unless every component of `spacing` lies in [min_spacing, max_spacing] (which
// also rules out zero, negative and non-finite spacing). `what` names the source in the message.
void check_spacing(glm::dvec3 spacing, const std::string& what);

// Throws InputError when `file` exists but is not a regular file: a folder, or a FIFO, socket or
// device, which would block or never end. `kind` ("raw", "NIfTI") goes into the message. A missing
// file passes: opening it says so.
void check_regular_file(const std::filesystem::path& file, const char* kind);

// Checks dims (each >= 1) and returns the voxel count, throwing InputError on overflow or when
// count * `voxel_bytes` exceeds `max_volume_bytes`. `what` names the source in the message.
std::size_t checked_voxel_count(std::array<std::int64_t, 3> dims, std::size_t voxel_bytes, const std::string& what);

// Fills min/max and throws InputError if any voxel is NaN or infinite, or if the values (data units)
// or the stored floats the renderer uploads reach past max_abs_value.
// With `nan`, NaN voxels (of float types) become that data value instead: statistical maps carry NaN
// outside the brain. Infinite voxels stay an error.
// With `nan` NaN itself (keeps_nan), NaN voxels stay (outside the range) for mark_nan_cells.
void finish_volume(Volume& volume, std::optional<double> nan = std::nullopt);

// The kept NaN voxels of a placed volume made into NanCells: each becomes the volume's lowest stored
// value, and the cells it is a corner of are marked. Nothing when there are none. Run after placement and
// reduction, which move voxels.
void mark_nan_cells(Volume& volume);

// "256x256x128", the way messages and origins spell dims.
std::string dims_string(std::array<std::int64_t, 3> dims);

// A number the way messages spell it: printf's %g ("0.5", "1e-12", "-3e+38", "inf").
std::string number_string(double value);

// Brings `bytes` (whole elements of `width` bytes, stored in `stored_as` order) into host byte order.
void to_host_byte_order(std::span<std::byte> bytes, std::size_t width, Endian stored_as);

}  // namespace volcast::volume
