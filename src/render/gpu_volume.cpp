#include "render/gpu_volume.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "core/error.h"

namespace volcast::render {

namespace {

// The most a volume's texture may take: one allocation, and 90% of the heap (the frame's images and
// tables need the rest). Either limit 0: the device does not state it.
double texture_allowance(std::uint64_t max_allocation, std::uint64_t heap) {
    double allowed = std::numeric_limits<double>::infinity();
    if (max_allocation) allowed = std::min(allowed, double(max_allocation));
    if (heap) allowed = std::min(allowed, 0.9 * double(heap));
    return allowed;
}

}  // namespace

std::array<std::int64_t, 3> TextureLayout::voxel_of(std::array<std::int64_t, 3> t,
                                                    std::array<std::int64_t, 3> dims) const {
    if (split()) {
        const auto b = std::size_t(stack_axis);
        const std::int64_t slot = dims[b] + 2;  // a chunk's texels along the stacking axis
        std::int64_t index = t[b] / slot;
        t[b] = t[b] % slot - 1;
        for (std::size_t a = 0; a < 3; ++a) {
            if (chunks[a] == 1) continue;
            t[a] = (index % chunks[a]) * chunk[a] + t[a] - 1;
            index /= chunks[a];
        }
    }
    for (std::size_t axis = 0; axis < 3; ++axis) t[axis] = std::clamp<std::int64_t>(t[axis], 0, dims[axis] - 1);
    return t;
}

TextureLayout plan_texture(std::array<std::int64_t, 3> dims, std::uint32_t max_image_3d, const std::string& what) {
    const auto limit = std::int64_t(max_image_3d);
    TextureLayout layout;
    layout.chunk = dims;
    int over = 0;
    for (std::size_t a = 0; a < 3; ++a) {
        layout.image[a] = std::uint32_t(dims[a]);
        if (dims[a] > limit) ++over;
    }
    if (over == 0) return layout;
    const auto refuse = [&](const std::string& why) {
        return DeviceError(DeviceError::Kind::over_limit, what + ": dims " + volume::dims_string(dims) + " " + why +
                                                              " (this device's 3-D images have at most " +
                                                              std::to_string(limit) + " texels per axis)");
    };
    if (over == 3 || limit < 4) throw refuse("exceed the 3-D image limit on every axis");
    // Along each long axis as few chunks as the limit allows, of even length: the last one wastes least.
    std::int64_t total = 1;
    for (std::size_t a = 0; a < 3; ++a) {
        if (dims[a] <= limit) continue;
        layout.chunks[a] = (dims[a] + (limit - 2) - 1) / (limit - 2);
        layout.chunk[a] = (dims[a] + layout.chunks[a] - 1) / layout.chunks[a];
        layout.image[a] = std::uint32_t(layout.chunk[a] + 2);
        total *= layout.chunks[a];
    }
    // Stacked along an axis that is not split and takes them; the shorter one first.
    std::vector<std::size_t> others;
    for (std::size_t b = 0; b < 3; ++b)
        if (layout.chunks[b] == 1) others.push_back(b);
    std::sort(others.begin(), others.end(), [&](std::size_t x, std::size_t y) { return dims[x] < dims[y]; });
    for (std::size_t b : others) {
        if (total * (dims[b] + 2) <= limit) {
            layout.stack_axis = int(b);
            layout.image[b] = std::uint32_t(total * (dims[b] + 2));
            return layout;
        }
    }
    throw refuse("need " + std::to_string(total) + " chunks, which do not fit side by side along " +
                 (others.size() == 1 ? "the axis that is not split" : "either axis that is not split"));
}

AtlasLayout plan_atlas(std::uint64_t bricks, std::uint32_t max_image_3d, const std::string& what) {
    const std::uint64_t most = max_image_3d / AtlasLayout::kSlot;  // slots per axis
    const std::uint64_t n = std::max<std::uint64_t>(bricks, 1);
    AtlasLayout atlas;
    const auto side = std::min(most, std::uint64_t(std::ceil(std::cbrt(double(n)))));
    const std::uint64_t layers = side ? (n + side * side - 1) / (side * side) : most + 1;
    if (layers > most)
        throw DeviceError(DeviceError::Kind::over_limit,
                          what + ": " + std::to_string(bricks) + " bricks of 9^3 texels do not fit in one 3-D image (" +
                              std::to_string(max_image_3d) + " texels per axis on this device)");
    atlas.columns = atlas.rows = std::uint32_t(side);
    atlas.layers = std::uint32_t(layers);
    // As few rows as the bricks fill.
    if (atlas.layers == 1) atlas.rows = std::uint32_t((n + side - 1) / side);
    return atlas;
}

namespace {

// Cells of a sparse volume's brick table, at most: its shift (0..7 per axis) is not known from the shape.
double table_cells(const std::array<std::int64_t, 3>& dims) {
    double cells = 1.0;
    for (std::int64_t d : dims) cells *= std::ceil(double(d + 7) / 8.0);
    return cells;
}

void check_sparse_fits(const volume::VolumeShape& shape, const gpu::DeviceCapacity& capacity, const std::string& device,
                       const std::string& what) {
    const AtlasLayout atlas = plan_atlas(shape.bricks, capacity.max_image_3d, what);
    const double cells = table_cells(shape.dims);
    const double table = cells * 2 * sizeof(std::uint32_t);
    if (capacity.max_texel_buffer && cells > double(capacity.max_texel_buffer))
        throw DeviceError(DeviceError::Kind::over_limit,
                          what + ": the bounding box " + volume::dims_string(shape.dims) + " needs a brick table of " +
                              std::to_string(std::int64_t(cells)) + " cells; " + device + " binds at most " +
                              std::to_string(capacity.max_texel_buffer) + " per texel buffer");
    const double bytes = double(atlas.texels()) * sizeof(float);
    const double allowed = texture_allowance(capacity.max_allocation, capacity.device_local_heap);
    if (bytes + table > allowed)
        throw DeviceError(DeviceError::Kind::over_limit,
                          what + ": " + std::to_string(shape.bricks) + " bricks need " + gpu::gib_text(bytes + table) +
                              " on the device (a float32 atlas of 9^3 texels a brick, and the brick table); " + device +
                              " allows " + gpu::gib_text(allowed));
}

}  // namespace

double native_lowest(VoxelType type, TexelFormat format) {
    if (format == TexelFormat::float32) return 0.0;
    return type == VoxelType::int8 ? -128.0 : type == VoxelType::int16 ? -32768.0 : 0.0;
}

std::size_t texel_bytes(TexelFormat format) {
    switch (format) {
        case TexelFormat::unorm8:
            return 1;
        case TexelFormat::unorm16:
            return 2;
        case TexelFormat::float32:
            break;
    }
    return sizeof(float);
}

TexelFormat choose_texel_format(VoxelType type, std::uint64_t texels, std::uint64_t max_allocation, std::uint64_t heap,
                                bool force_native) {
    const TexelFormat own = voxel_size(type) == 1   ? TexelFormat::unorm8
                            : voxel_size(type) == 2 ? TexelFormat::unorm16
                                                    : TexelFormat::float32;
    const auto fits = [&](TexelFormat format) {
        return double(texels) * double(texel_bytes(format)) <= texture_allowance(max_allocation, heap);
    };
    if (force_native || (!fits(TexelFormat::float32) && fits(own))) return own;
    return TexelFormat::float32;
}

double device_volume_bytes(const volume::VolumeShape& shape, std::uint32_t max_image_3d, TexelFormat format) {
    if (shape.bricks > 0) {
        try {
            return double(plan_atlas(shape.bricks, max_image_3d, "").texels()) * sizeof(float) +
                   table_cells(shape.dims) * 2 * sizeof(std::uint32_t);
        } catch (const DeviceError&) {
            return double(shape.bricks) * std::pow(AtlasLayout::kSlot, 3) * sizeof(float);
        }
    }
    const double per_texel = double(texel_bytes(format));
    try {
        return double(plan_texture(shape.dims, max_image_3d, "").texels()) * per_texel;
    } catch (const DeviceError&) {
        return double(shape.dims[0]) * double(shape.dims[1]) * double(shape.dims[2]) * per_texel;
    }
}

void check_volume_fits(const volume::VolumeShape& shape, const gpu::DeviceCapacity& capacity, const std::string& device,
                       const std::string& what) {
    if (shape.bricks > 0) return check_sparse_fits(shape, capacity, device, what);
    // Planned, or failing that counted: a volume too large on both counts hears first how large it is.
    const auto texture_bytes = [&](std::array<std::int64_t, 3> dims) -> std::optional<double> {
        try {
            return double(plan_texture(dims, capacity.max_image_3d, what).texels()) * sizeof(float);
        } catch (const DeviceError&) {
            return std::nullopt;
        }
    };
    const std::optional<double> planned = texture_bytes(shape.dims);
    const double voxel_bytes = double(shape.dims[0]) * double(shape.dims[1]) * double(shape.dims[2]) * sizeof(float);
    // An 8- or 16-bit volume the device cannot hold as float32 goes in its own width (and is measured so
    // when that does not fit either).
    const double float_bytes = planned ? *planned : voxel_bytes;
    const double allowed = texture_allowance(capacity.max_allocation, capacity.device_local_heap);
    const TexelFormat format =
        float_bytes > allowed ? choose_texel_format(shape.type, 0, 0, 0, true) : TexelFormat::float32;
    const double narrowing = double(texel_bytes(format)) / sizeof(float);
    const double bytes = float_bytes * narrowing;
    if (bytes <= allowed) {
        if (!planned) plan_texture(shape.dims, capacity.max_image_3d, what);  // throws why
        return;
    }
    // The smallest downsampling that fits, and a centred region of the same bytes.
    std::int64_t factor = 2;
    double reduced = 0.0;
    for (; factor <= 64; ++factor) {
        std::array<std::int64_t, 3> dims = shape.dims;
        for (std::int64_t& d : dims) d = (d + factor - 1) / factor;
        const std::optional<double> b = texture_bytes(dims);
        if (b && *b <= allowed) {
            reduced = *b;
            break;
        }
    }
    const double keep = std::cbrt(allowed / bytes);
    std::string region = "[[";
    std::string end = "[";
    for (std::size_t a = 0; a < 3; ++a) {
        // Within one image per axis too, so that the region needs no split.
        const auto n = std::clamp<std::int64_t>(std::int64_t(std::floor(double(shape.dims[a]) * keep)), 1,
                                                std::int64_t(capacity.max_image_3d ? capacity.max_image_3d : 1u << 30));
        const std::int64_t begin = (shape.dims[a] - n) / 2;
        region += std::to_string(begin) + (a < 2 ? ", " : "]");
        end += std::to_string(begin + n) + (a < 2 ? ", " : "]]");
    }
    std::string limits;
    if (capacity.max_allocation) limits += gpu::gib_text(double(capacity.max_allocation)) + " per allocation";
    if (capacity.device_local_heap)
        limits +=
            (limits.empty() ? "" : " and ") + gpu::gib_text(double(capacity.device_local_heap)) + " of device memory";
    const std::string downsample =
        factor <= 64 ? "\"downsample\": " + std::to_string(factor) + " needs " + gpu::gib_text(reduced) + ", or " : "";
    throw DeviceError(DeviceError::Kind::over_limit,
                      what + ": " + volume::dims_string(shape.dims) + " " + std::string(to_string(shape.type)) +
                          " voxels need " + gpu::gib_text(bytes) + " on the device (" +
                          (format == TexelFormat::float32
                               ? "a float32 texture"
                               : "a texture of their own " + std::to_string(8 * texel_bytes(format)) + " bits") +
                          (bytes > voxel_bytes * narrowing ? " in chunks" : "") + "); " + device + " has " + limits +
                          ". In the scene's volume, " + downsample + "\"region\": " + region + ", " + end +
                          " (the middle of each axis) fits");
}

namespace {

// One placeholder word (the kernels' binding reads nothing of it).
gpu::TexelBuffer placeholder_words(gpu::Context& context, VkFormat format) {
    const std::array<std::uint32_t, 2> zero{};
    return gpu::TexelBuffer(context, std::as_bytes(std::span(zero).first(gpu::texel_size(format) / 4)), format,
                            "a placeholder");
}

// The NaN cells' bits as 32-bit words, or one placeholder word the kernels never read.
void upload_nan_cells(gpu::Context& context, const volume::Volume& v, GpuVolume& out) {
    if (!v.nan_cells) {
        out.nan_cells = placeholder_words(context, VK_FORMAT_R32_UINT);
        return;
    }
    out.nan_cells = gpu::TexelBuffer(context, std::as_bytes(std::span(v.nan_cells->bits)), VK_FORMAT_R32_UINT,
                                     v.origin + ": its NaN cells (\"nan\": \"transparent\", 32 cells per word; " +
                                         "\"nan\": a value, or \"downsample\", would fit)");
    out.has_nan_cells = true;
}

namespace {

std::vector<float> float_texels(const volume::Volume& v, const GpuVolume& out) {
    std::vector<float> texels(v.voxel_count());
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        for (std::size_t i = 0; i < texels.size(); ++i)
            texels[i] = float((double(stored[i]) - out.stored_offset) * out.stored_multiply);
    });
    return texels;
}

}  // namespace

// A one-texel image for the volume binding when the kernels read the voxels from a buffer.
gpu::Image placeholder_image(gpu::Context& context) {
    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32_SFLOAT;
    desc.width = desc.height = desc.depth = 1;
    gpu::Image image(context, desc, true);
    image.upload_slabs(
        context, [](std::uint32_t, std::uint32_t, std::byte* staging) { std::memset(staging, 0, sizeof(float)); },
        VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    return image;
}

// The float32 texels as a texel buffer the cell walks read by index, and a one-texel image for the
// binding nothing then reads.
void upload_voxel_buffer(gpu::Context& context, const volume::Volume& v, GpuVolume& out) {
    const std::vector<float> texels = float_texels(v, out);
    out.voxels = gpu::TexelBuffer(context, std::as_bytes(std::span(texels)), VK_FORMAT_R32_SFLOAT,
                                  v.origin + ": the volume's voxels, read by index");
    out.voxels_in_buffer = true;
    out.image = placeholder_image(context);
}

// An 8- or 16-bit volume's corner texels (GpuVolume::corners_per_texel) as a texel buffer of quads (RGBA8)
// or pairs (RG16), and a one-texel image for the binding nothing then reads. Codes as fill_texels writes
// them in the volume's own width: stored - lowest.
template <class Code, std::size_t kCorners>
void fill_corner_texels(gpu::Context& context, const volume::Volume& v, VkFormat format, GpuVolume& out) {
    const std::size_t nx = std::size_t(v.dims[0]), ny = std::size_t(v.dims[1]), nz = std::size_t(v.dims[2]);
    const double lowest = native_lowest(v.type, sizeof(Code) == 1 ? TexelFormat::unorm8 : TexelFormat::unorm16);
    std::vector<Code> corners(kCorners * v.voxel_count());
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        const auto code = [&](std::size_t x, std::size_t y, std::size_t z) {
            return Code(double(stored[(z * ny + y) * nx + x]) - lowest);
        };
        Code* texel = corners.data();
        for (std::size_t z = 0; z < nz; ++z)
            for (std::size_t y = 0; y < ny; ++y) {
                const std::size_t y1 = std::min(y + 1, ny - 1);
                for (std::size_t x = 0; x < nx; ++x, texel += kCorners) {
                    const std::size_t x1 = std::min(x + 1, nx - 1);
                    texel[0] = code(x, y, z);
                    texel[1] = code(x1, y, z);
                    if constexpr (kCorners == 4) {
                        texel[2] = code(x, y1, z);
                        texel[3] = code(x1, y1, z);
                    }
                }
            }
    });
    out.voxels = gpu::TexelBuffer(context, std::as_bytes(std::span(corners)), format,
                                  v.origin + ": the volume's corner texels, read by index");
    out.voxels_in_buffer = true;
    out.corners_per_texel = int(kCorners);
    out.image = placeholder_image(context);
}

// The float32 texels of a sparse volume's bricks in their atlas slots, and its brick table.
void upload_sparse(gpu::Context& context, const volume::Volume& v, std::uint32_t limit, GpuVolume& out) {
    const volume::SparseBricks& sparse = *v.sparse;
    const AtlasLayout atlas = plan_atlas(sparse.brick_count(), limit, v.origin);
    const VkDeviceSize table_bytes = VkDeviceSize(sparse.brick.size()) * 2 * sizeof(std::uint32_t);
    gpu::require_texels(context, sparse.brick.size(), v.origin + ": its brick table");
    const VkDeviceSize texture = VkDeviceSize(atlas.texels()) * sizeof(float);
    gpu::require_memory(context, v.origin + ": the volume's bricks, as a float32 atlas,", texture,
                        texture + table_bytes);
    const double offset = out.stored_offset, multiply = out.stored_multiply;
    const auto texel = [&](float value) { return float((double(value) - offset) * multiply); };

    std::vector<std::uint32_t> table(2 * sparse.brick.size());
    std::vector<std::array<std::int64_t, 3>> cell_of_brick(sparse.brick_count());
    for (std::int64_t z = 0, c = 0; z < sparse.grid[2]; ++z)
        for (std::int64_t y = 0; y < sparse.grid[1]; ++y)
            for (std::int64_t x = 0; x < sparse.grid[0]; ++x, ++c) {
                const std::uint32_t b = sparse.brick[std::size_t(c)];
                table[2 * std::size_t(c)] = b;
                table[2 * std::size_t(c) + 1] = std::bit_cast<std::uint32_t>(texel(sparse.constant[std::size_t(c)]));
                if (b) cell_of_brick[b - 1] = {x, y, z};
            }
    out.brick_table = gpu::TexelBuffer(context, std::as_bytes(std::span(table)), VK_FORMAT_R32G32_UINT,
                                       v.origin + ": its brick table");

    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32_SFLOAT;
    const auto image = atlas.image();
    desc.width = image[0];
    desc.height = image[1];
    desc.depth = image[2];
    out.image = gpu::Image(context, desc, true);
    out.atlas = atlas;
    out.shift = sparse.shift;
    constexpr std::int64_t kSlot = AtlasLayout::kSlot, kEdge = volume::SparseBricks::kEdge;
    const std::array<std::int64_t, 3> last{sparse.grid[0] * kEdge - 1, sparse.grid[1] * kEdge - 1,
                                           sparse.grid[2] * kEdge - 1};
    out.image.upload_slabs(
        context,
        [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
            auto* texels = reinterpret_cast<float*>(staging);
            for (std::int64_t z = z0; z < std::int64_t(z1); ++z)
                for (std::int64_t y = 0; y < std::int64_t(image[1]); ++y)
                    for (std::int64_t x = 0; x < std::int64_t(image[0]); ++x) {
                        const std::uint64_t slot =
                            std::uint64_t(x / kSlot) +
                            atlas.columns * (std::uint64_t(y / kSlot) + atlas.rows * std::uint64_t(z / kSlot));
                        if (slot >= cell_of_brick.size()) {
                            *texels++ = 0.0f;
                            continue;
                        }
                        // The grid position this texel holds; past the grid's far faces, the last one.
                        const auto& cell = cell_of_brick[slot];
                        const auto at = [&](std::int64_t t, std::size_t a) {
                            return std::min(cell[a] * kEdge + t % kSlot, last[a]);
                        };
                        *texels++ = texel(sparse.at(at(x, 0), at(y, 1), at(z, 2)));
                    }
        },
        VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
}

}  // namespace

std::string describe_residency(const GpuVolume& v) {
    const auto mib = [](double bytes) {
        char text[32];
        std::snprintf(text, sizeof text, "%.1f MiB", bytes / double(1 << 20));
        return std::string(text);
    };
    const double dense = double(v.dims[0]) * double(v.dims[1]) * double(v.dims[2]) * sizeof(float);
    if (v.corners_per_texel == 4)
        return "a texel buffer of corner quads (four 8-bit voxels a texel) of " +
               mib(double(v.voxels.buffer().size())) + " (voxels read by index; a trilinear sample is two fetches)";
    if (v.corners_per_texel == 2)
        return "a texel buffer of corner pairs (two 16-bit voxels a texel) of " +
               mib(double(v.voxels.buffer().size())) + " (voxels read by index; a trilinear sample is four fetches)";
    if (v.voxels_in_buffer)
        return "a float32 texel buffer of " + mib(double(v.voxels.buffer().size())) +
               " (the cell walk reads voxels by index)";
    if (!v.atlas) {
        std::string chunks;
        if (v.layout.split()) {
            std::int64_t count = 1;
            std::string along;
            for (int a = 0; a < 3; ++a)
                if (v.layout.split_along(a)) {
                    count *= v.layout.chunks[std::size_t(a)];
                    along += std::string(along.empty() ? "" : " and ") + "xyz"[a];
                }
            chunks = ", in " + std::to_string(count) + " chunks (split along " + along + ", side by side along " +
                     "xyz"[v.layout.stack_axis] + ")";
        }
        return (v.format == TexelFormat::float32 ? std::string("a float32 texture of ")
                                                 : "a texture of " + std::to_string(8 * texel_bytes(v.format)) +
                                                       "-bit texels (the volume's own width) of ") +
               mib(double(v.layout.texels()) * double(texel_bytes(v.format))) + chunks;
    }
    const double atlas = double(v.atlas->texels()) * sizeof(float);
    const double table = double(v.brick_table.buffer().size());
    return "sparse bricks: a float32 atlas of " + mib(atlas) + " and a brick table of " + mib(table) + " (" +
           mib(atlas + table) + "; dense it would take " + mib(dense) + ")";
}

namespace {

// The texels of a dense volume, converted slab by slab into the staging buffer: the host never holds a
// float copy of the volume. Texel = (stored - stored_offset) * stored_multiply, as float32 or as the
// unsigned code of that width.
template <class Texel>
void fill_texels(gpu::Context& context, const volume::Volume& v, const TextureLayout& layout, GpuVolume& out) {
    const std::size_t slice = std::size_t(v.dims[0]) * std::size_t(v.dims[1]);
    const double stored_offset = out.stored_offset, multiply = out.stored_multiply;
    // Unsigned codes in the volume's own width: a signed type's lowest value is code 0.
    const double lowest = native_lowest(v.type, out.format);
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        const auto texel = [&](std::size_t i) {
            return Texel((double(stored[i]) - stored_offset) * multiply - lowest);
        };
        out.image.upload_slabs(
            context,
            [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
                auto* texels = reinterpret_cast<Texel*>(staging);
                if (!layout.split()) {
                    const std::size_t first = std::size_t(z0) * slice;
                    const std::size_t n = std::size_t(z1 - z0) * slice;
                    for (std::size_t i = 0; i < n; ++i) texels[i] = texel(first + i);
                    return;
                }
                // Each texel gathers its voxel (a chunk's, or an apron's copy).
                for (std::int64_t z = z0; z < std::int64_t(z1); ++z)
                    for (std::int64_t y = 0; y < std::int64_t(layout.image[1]); ++y)
                        for (std::int64_t x = 0; x < std::int64_t(layout.image[0]); ++x) {
                            const auto at = layout.voxel_of({x, y, z}, v.dims);
                            *texels++ = texel(std::size_t(at[0] + v.dims[0] * (at[1] + v.dims[1] * at[2])));
                        }
            },
            VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    });
}

}  // namespace

GpuVolume upload_volume(gpu::Context& context, const volume::Volume& v, std::uint32_t max_image_3d, bool force_native,
                        VoxelReads reads) {
    const std::uint32_t limit = max_image_3d ? std::min(max_image_3d, context.limits().maxImageDimension3D)
                                             : context.limits().maxImageDimension3D;
    const TextureLayout layout = v.sparse ? TextureLayout{} : plan_texture(v.dims, limit, v.origin);
    GpuVolume out;
    if (!v.sparse) {
        const auto& memory = context.memory_limits();
        out.format =
            choose_texel_format(v.type, layout.texels(), memory.max_allocation, memory.device_local_heap, force_native);
        const VkFormat own = out.format == TexelFormat::unorm8 ? VK_FORMAT_R8_UNORM : VK_FORMAT_R16_UNORM;
        if (out.format != TexelFormat::float32 &&
            !gpu::format_supports(context, own,
                                  VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_TRANSFER_DST_BIT))
            out.format = TexelFormat::float32;  // refused just below, as before
    }

    // Refused before anything is allocated.
    const VkDeviceSize texture = VkDeviceSize(layout.texels()) * texel_bytes(out.format);
    if (!v.sparse)
        gpu::require_memory(context,
                            v.origin + (out.format == TexelFormat::float32
                                            ? std::string(": the volume, as a float32 texture,")
                                            : ": the volume, in its own " +
                                                  std::to_string(8 * texel_bytes(out.format)) + " bits a texel,"),
                            texture, texture);

    double stored_offset = 0.0;  // stored = texel * stored_scale + stored_offset
    double stored_scale = 1.0;
    // 8- and 16-bit integers are exact in float32 as they are: the texel is the stored number, so a
    // threshold at one of the data's own values (an isovalue, a TF step, a value range) compares exactly
    // with it, and MIP returns the voxel's value unchanged. Wider types are stored relative to their
    // minimum so float32 keeps the detail, not the offset, and scaled by a power of two (exact) into
    // [0, 2): the kernels then never square a 1e29 into infinity nor a 1e-37 into zero, and a GPU that
    // flushes subnormals loses no data.
    if (voxel_size(v.type) > 2) {
        const double lo = (v.min_value - v.offset) / v.scale;  // the stored numbers' range
        const double hi = (v.max_value - v.offset) / v.scale;
        stored_offset = std::isfinite(lo) ? lo : 0.0;
        const double range = std::abs(hi - lo);
        if (std::isfinite(range) && range > 0.0) stored_scale = std::ldexp(1.0, std::ilogb(range));
    }
    const double multiply = 1.0 / stored_scale;  // a power of two: exact
    out.value_scale = v.scale * stored_scale;
    out.value_offset = v.scale * stored_offset + v.offset;
    out.stored_offset = stored_offset;
    out.stored_multiply = multiply;
    out.dims = v.dims;
    out.bricks = brick_ranges(v, stored_offset, multiply);
    upload_nan_cells(context, v, out);
    // The kernels' table binding reads nothing of a dense volume's.
    if (!v.sparse) out.brick_table = placeholder_words(context, VK_FORMAT_R32G32_UINT);
    if (reads != VoxelReads::texture && !v.sparse && out.format == TexelFormat::float32 &&
        VkDeviceSize(v.voxel_count()) <= context.limits().maxTexelBufferElements) {
        if (reads == VoxelReads::by_index) {
            upload_voxel_buffer(context, v, out);
            return out;
        }
        // RGBA8 is a texel-buffer format every device reads; RG16 is not (else: the texture).
        if (voxel_size(v.type) == 1) {
            fill_corner_texels<std::uint8_t, 4>(context, v, VK_FORMAT_R8G8B8A8_UNORM, out);
            return out;
        }
        if (voxel_size(v.type) == 2 && gpu::texel_buffer_supports(context, VK_FORMAT_R16G16_UNORM)) {
            fill_corner_texels<std::uint16_t, 2>(context, v, VK_FORMAT_R16G16_UNORM, out);
            return out;
        }
    }
    out.voxels = placeholder_words(context, VK_FORMAT_R32_SFLOAT);
    if (v.sparse) {
        upload_sparse(context, v, limit, out);
        return out;
    }
    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = out.format == TexelFormat::unorm8    ? VK_FORMAT_R8_UNORM
                  : out.format == TexelFormat::unorm16 ? VK_FORMAT_R16_UNORM
                                                       : VK_FORMAT_R32_SFLOAT;
    desc.width = layout.image[0];
    desc.height = layout.image[1];
    desc.depth = layout.image[2];
    out.image = gpu::Image(context, desc, true);
    out.layout = layout;
    switch (out.format) {
        case TexelFormat::unorm8:
            fill_texels<std::uint8_t>(context, v, layout, out);
            break;
        case TexelFormat::unorm16:
            fill_texels<std::uint16_t>(context, v, layout, out);
            break;
        case TexelFormat::float32:
            fill_texels<float>(context, v, layout, out);
            break;
    }
    return out;
}

VkDeviceSize gradient_texture_bytes(const volume::Volume& volume) {
    return VkDeviceSize(volume.dims[0] + 2) * VkDeviceSize(volume.dims[1] + 2) * VkDeviceSize(volume.dims[2] + 2) * 4 *
           sizeof(float);
}

gpu::Image upload_gradient(gpu::Context& context, const volume::Volume& v, const GpuVolume& texels) {
    gpu::ImageDesc desc;
    desc.type = VK_IMAGE_TYPE_3D;
    desc.format = VK_FORMAT_R32G32B32A32_SFLOAT;
    desc.width = std::uint32_t(v.dims[0] + 2);
    desc.height = std::uint32_t(v.dims[1] + 2);
    desc.depth = std::uint32_t(v.dims[2] + 2);
    gpu::Image image(context, desc, true);
    const std::int64_t nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    const double offset = texels.stored_offset, multiply = texels.stored_multiply;
    volume::with_stored_type(v.type, [&](auto tag) {
        const auto* stored = reinterpret_cast<const decltype(tag)*>(v.voxels.data());
        // The difference of two stored numbers in double, then scaled: the texel values' own difference.
        const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
            return double(stored[std::size_t((z * ny + y) * nx + x)]);
        };
        image.upload_slabs(
            context,
            [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
                auto* out = reinterpret_cast<float*>(staging);
                // Padded texel (px, py, pz) is voxel (px - 1, py - 1, pz - 1), clamped; a padding texel's
                // component along its own axis is 0.
                const auto clamp_index = [](std::int64_t i, std::int64_t n) {
                    return std::clamp<std::int64_t>(i, 0, n - 1);
                };
                for (std::int64_t pz = z0; pz < std::int64_t(z1); ++pz) {
                    const std::int64_t z = clamp_index(pz - 1, nz);
                    const bool z_inside = pz >= 1 && pz <= nz;
                    const std::int64_t zm = std::max<std::int64_t>(z - 1, 0), zp = std::min(z + 1, nz - 1);
                    for (std::int64_t py = 0; py < ny + 2; ++py) {
                        const std::int64_t y = clamp_index(py - 1, ny);
                        const bool y_inside = py >= 1 && py <= ny;
                        const std::int64_t ym = std::max<std::int64_t>(y - 1, 0), yp = std::min(y + 1, ny - 1);
                        for (std::int64_t px = 0; px < nx + 2; ++px) {
                            const std::int64_t x = clamp_index(px - 1, nx);
                            const bool x_inside = px >= 1 && px <= nx;
                            const std::int64_t xm = std::max<std::int64_t>(x - 1, 0), xp = std::min(x + 1, nx - 1);
                            out[0] = x_inside ? float((at(xp, y, z) - at(xm, y, z)) * multiply) : 0.0f;
                            out[1] = y_inside ? float((at(x, yp, z) - at(x, ym, z)) * multiply) : 0.0f;
                            out[2] = z_inside ? float((at(x, y, zp) - at(x, y, zm)) * multiply) : 0.0f;
                            out[3] = float((at(x, y, z) - offset) * multiply);
                            out += 4;
                        }
                    }
                }
            },
            VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    });
    return image;
}

std::vector<float> cell_reach(const volume::Volume& v, const GpuVolume& uploaded, bool maximum) {
    const std::vector<float> texels = float_texels(v, uploaded);
    const std::size_t nx = std::size_t(v.dims[0]), ny = std::size_t(v.dims[1]), nz = std::size_t(v.dims[2]);
    // Separable: the extreme of the two corners along x, then of two such along y, then along z; cell c
    // (from -1) has corners clamp(c) and clamp(c + 1), so cell index c + 1 runs over 0 .. n.
    auto extreme = [maximum](float a, float b) { return maximum ? std::max(a, b) : std::min(a, b); };
    auto clamped = [](std::size_t c, std::size_t n) { return c == 0 ? 0 : std::min(c - 1, n - 1); };
    std::vector<float> along_x((nx + 1) * ny * nz);
    for (std::size_t k = 0; k < ny * nz; ++k)
        for (std::size_t c = 0; c <= nx; ++c)
            along_x[k * (nx + 1) + c] = extreme(texels[k * nx + clamped(c, nx)], texels[k * nx + std::min(c, nx - 1)]);
    std::vector<float> along_y((nx + 1) * (ny + 1) * nz);
    for (std::size_t z = 0; z < nz; ++z)
        for (std::size_t c = 0; c <= ny; ++c)
            for (std::size_t x = 0; x <= nx; ++x)
                along_y[(z * (ny + 1) + c) * (nx + 1) + x] =
                    extreme(along_x[(z * ny + clamped(c, ny)) * (nx + 1) + x],
                            along_x[(z * ny + std::min(c, ny - 1)) * (nx + 1) + x]);
    std::vector<float> reach((nx + 1) * (ny + 1) * (nz + 1));
    const std::size_t slice = (nx + 1) * (ny + 1);
    for (std::size_t c = 0; c <= nz; ++c)
        for (std::size_t i = 0; i < slice; ++i) {
            const float e = extreme(along_y[clamped(c, nz) * slice + i], along_y[std::min(c, nz - 1) * slice + i]);
            reach[c * slice + i] = maximum ? e : -e;
        }
    return reach;
}

}  // namespace volcast::render
