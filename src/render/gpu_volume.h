#pragma once
// A Volume as a 3-D R32_SFLOAT texture with linear filtering (in float on every driver, unlike 8-bit
// formats that some drivers filter with 8-bit weights). Integers of 8 and 16 bits are their stored
// numbers, exactly, so thresholds at the data's own values compare exactly (a normalized R16_UNORM code
// put uint8 128 at 127.99999 and hid isosurfaces at powers of two); wider and floating types are stored
// relative to their minimum, scaled into [0, 2) by a power of two. value_scale and value_offset map the
// filtered texel back to data units.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "gpu/context.h"
#include "gpu/resources.h"
#include "render/occupancy.h"
#include "volume/volume.h"

namespace volcast::render {

// Where the voxels lie in the volume's one 3-D image. Normally the image is the volume. When one or two
// axes are longer than the device allows a 3-D image to be, the volume is cut across each (the split
// axes) into chunks of `chunk[a]` voxels, each with a one-texel apron on both sides along its split axes
// and the stacking axis (copies of the next chunk's voxels, or of the edge voxels at the volume's faces),
// and the chunks are laid side by side along an axis that is not split (the stacking axis), in x-fastest
// order of their indices. A trilinear footprint then always lies in one chunk with its apron, so the
// texture unit blends the same eight texels it would in one image (glsl/lib/atlas.glsl finds them).
struct TextureLayout {
    std::array<std::uint32_t, 3> image{};  // the image's texels per axis
    int stack_axis = 3;                    // 3: not split
    std::array<std::int64_t, 3> chunk{};   // voxels per chunk along each axis (the volume's where not split)
    std::array<std::int64_t, 3> chunks{1, 1, 1};
    bool split() const { return stack_axis < 3; }
    bool split_along(int axis) const { return chunks[std::size_t(axis)] > 1; }
    std::uint64_t texels() const { return std::uint64_t(image[0]) * image[1] * image[2]; }
    // The voxel (clamped to the volume) whose value texel `t` of the image holds.
    std::array<std::int64_t, 3> voxel_of(std::array<std::int64_t, 3> t, std::array<std::int64_t, 3> dims) const;
};

// What a volume's texels are. float32 (R32_SFLOAT) by default: every driver filters it in float. An 8- or
// 16-bit integer volume whose float32 texture the device cannot hold goes in its own width instead
// (R8_UNORM / R16_UNORM codes of the stored number minus its type's lowest value: 1 or 2 bytes a voxel,
// not 4); the kernels then read texels by index, recover the integer exactly (round(code * 255 or 65535)
// plus the lowest value), and blend them as exact reconstruction does (glsl/lib/atlas.glsl, NATIVE_SCALE).
enum class TexelFormat : std::uint8_t { float32, unorm8, unorm16 };
std::size_t texel_bytes(TexelFormat format);
// The texel that code 0 stands for in `format`: a signed type's lowest value (the kernels add it back, so
// the texels are the stored numbers, as in float32); 0 for float32 and unsigned types.
double native_lowest(VoxelType type, TexelFormat format);

// float32 when a texture of `texels` of it fits in `max_allocation` and 90% of `heap` (0: unknown, no
// limit); else the volume's own width when `type` has 8 or 16 bits and that fits; else float32 (which the
// caller then refuses). `force_native` takes the own width whenever the type has one (tests).
TexelFormat choose_texel_format(VoxelType type, std::uint64_t texels, std::uint64_t max_allocation, std::uint64_t heap,
                                bool force_native = false);

// Where a sparse volume's bricks lie in its one 3-D image, the atlas: brick k (SparseBricks) in slot k of
// 9^3 texels, its 8^3 voxels and, toward +x, +y and +z, the next cells' first voxels, so that a
// trilinear footprint starting in the brick blends the eight texels it would in the dense volume. Slots lie
// in rows of `columns`, layers of columns x rows. The brick table goes beside it as a texel buffer of
// (1 + slot or 0, the constant's texel bits) per cell (glsl/lib/atlas.glsl, SPARSE).
struct AtlasLayout {
    static constexpr std::uint32_t kSlot = 9;
    std::uint32_t columns = 1, rows = 1, layers = 1;
    std::array<std::uint32_t, 3> image() const { return {columns * kSlot, rows * kSlot, layers * kSlot}; }
    std::uint64_t texels() const { return std::uint64_t(columns * kSlot) * rows * kSlot * layers * kSlot; }
};

// Slots for `bricks` within a device's 3-D image limit, near a cube. Throws DeviceError (over_limit)
// naming `what` when they do not fit.
AtlasLayout plan_atlas(std::uint64_t bricks, std::uint32_t max_image_3d, const std::string& what);

// What the volume's texture (and a sparse volume's brick table) takes on a device whose 3-D images have at
// most `max_image_3d` texels per axis, in bytes, as float32 texels or in `format`: planned, or, when no
// layout fits, the voxels' own count.
double device_volume_bytes(const volume::VolumeShape& shape, std::uint32_t max_image_3d,
                           TexelFormat format = TexelFormat::float32);

// The layout of `dims` within a device's 3-D image limit: the volume as it is when it fits; else split
// along its one or two axes over the limit. Throws DeviceError (over_limit) naming `what` when neither
// fits (all three axes over it, or more chunks than the stacking axis holds).
TextureLayout plan_texture(std::array<std::int64_t, 3> dims, std::uint32_t max_image_3d, const std::string& what);

// Refuses a volume of `shape` that `device` cannot hold, before its voxels are read: DeviceError
// (over_limit) naming `what`, the sizes it needs and has, and the scene's "downsample" or "region" that
// would make it fit.
void check_volume_fits(const volume::VolumeShape& shape, const gpu::DeviceCapacity& capacity, const std::string& device,
                       const std::string& what);

struct GpuVolume {
    gpu::Image image;
    std::array<std::int64_t, 3> dims{};  // the volume's (the image's, unless the layout splits it or it is sparse)
    TextureLayout layout;
    TexelFormat format = TexelFormat::float32;
    std::optional<AtlasLayout> atlas;     // a sparse volume's: `image` is then its atlas
    std::array<std::int64_t, 3> shift{};  // a sparse volume's SparseBricks::shift
    gpu::TexelBuffer brick_table;  // a sparse volume's table (AtlasLayout), rg32ui; one placeholder entry otherwise
    // The cells kept NaN voxels touch (volume::NanCells' bits as r32ui words, glsl/lib/nan_cells.glsl); one
    // placeholder word otherwise.
    gpu::TexelBuffer nan_cells;
    bool has_nan_cells = false;
    // The float32 texels as a texel buffer, x fastest (upload_volume's `voxel_buffer`): `image` is then a
    // one-texel placeholder. One placeholder texel otherwise.
    gpu::TexelBuffer voxels;
    bool voxels_in_buffer = false;
    // An 8- or 16-bit volume's buffer holds, instead, corner texels (VoxelReads::corners): for 8 bits quads,
    // texel (x, y, z) being voxels (x, y), (x + 1, y), (x, y + 1) and (x + 1, y + 1) of plane z as RGBA8; for
    // 16 bits pairs, voxels x and x + 1 of row (y, z) as RG16; clamped to the volume, as codes of the stored
    // number minus its type's lowest value (native_lowest). A cell's eight corners are then two texels or
    // four, each one 32-bit gather on a CPU device, where the texture's trilinear filter makes eight:
    // glsl/lib/atlas.glsl, corner_sample. 4 (quads), 2 (pairs) or 0 (none).
    int corners_per_texel = 0;
    double value_scale = 1.0;  // data value = value_scale * texel + value_offset
    double value_offset = 0.0;
    BrickRanges bricks;  // texel ranges per 8^3 brick, for empty-space skipping
    // texel = (stored number - stored_offset) * stored_multiply
    double stored_offset = 0.0;
    double stored_multiply = 1.0;
};

// What the volume holds on the device, for -v: "a float32 texture of 64.0 MiB", or a sparse volume's
// bricks, atlas and table beside what it would take dense.
std::string describe_residency(const GpuVolume& volume);

// How the kernels will read the voxels: through the 3-D texture; by index from a texel buffer of the
// float32 texels (the cell walks of iso, mip and minip: on a CPU device a texel-buffer fetch costs less than
// one through the 3-D texture's sampler); or, for an 8- or 16-bit volume, as its corner texels (dvr and
// average, which blend them themselves: two or four fetches a sample, where float32 texels by index would
// take the eight the texture's filter takes). A buffer is made where the float32 texels fit one, and then
// no texture.
enum class VoxelReads : std::uint8_t { texture, by_index, corners };

// `max_image_3d` below the device's limit (0: the device's) forces a split layout, and `force_native`
// an 8- or 16-bit volume's own texel width, for tests.
GpuVolume upload_volume(gpu::Context& context, const volume::Volume& volume, std::uint32_t max_image_3d = 0,
                        bool force_native = false, VoxelReads reads = VoxelReads::texture);

// Per cell of the walks (-1 .. dims - 1 per axis, x fastest), the largest of its eight corners' texels
// (clamped to the volume), or with `maximum` false minus the smallest: what a cell can add to a MIP, or a
// MinIP in its negated form (glsl/kernels/projection.comp, CELL_REACH). The texels are the voxel buffer's.
std::vector<float> cell_reach(const volume::Volume& volume, const GpuVolume& uploaded, bool maximum);

// Bytes of the gradient texture of `volume` (RGBA32F, one texel of padding on every side).
VkDeviceSize gradient_texture_bytes(const volume::Volume& volume);

// The voxels' central differences in texel units, t[i + 1] - t[i - 1] along each axis with the indices
// clamped to the volume (what central differences of the clamp-to-edge field give at voxel centres), as a
// 3-D RGBA32F texture with linear filtering (w: the texel itself): lit DVR's normals in one fetch, not six.
// Between voxel centres the filtered texture is the field's central difference (along an axis the field is
// linear between centres). In the half-voxel shell outside the outer centres the field is clamped: there
// the difference along the axis falls linearly to half its value at the face, and across it stays as it
// is, so one padding texel on each side holds 0 for the component along its axis and the neighbour's
// value for the others. Texel i of the volume is texel i + 1 here.
gpu::Image upload_gradient(gpu::Context& context, const volume::Volume& volume, const GpuVolume& texels);

}  // namespace volcast::render
