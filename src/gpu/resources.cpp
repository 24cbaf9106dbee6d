#include "gpu/resources.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <utility>

#include "core/error.h"

namespace volcast::gpu {

std::size_t texel_size(VkFormat format) {
    switch (format) {
        case VK_FORMAT_R8_UNORM:
            return 1;
        case VK_FORMAT_R16_UNORM:
            return 2;
        case VK_FORMAT_R32_SFLOAT:
        case VK_FORMAT_R32_UINT:
        case VK_FORMAT_R16G16_UNORM:
        case VK_FORMAT_R8G8B8A8_UNORM:
            return 4;
        case VK_FORMAT_R32G32_SFLOAT:
        case VK_FORMAT_R32G32_UINT:
            return 8;
        case VK_FORMAT_R32G32B32A32_SFLOAT:
            return 16;
        default:
            throw RuntimeError("internal: texel size of an unexpected VkFormat");
    }
}

bool format_supports(const Context& context, VkFormat format, VkFormatFeatureFlags features) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(context.physical_device(), format, &fp);
    return (fp.optimalTilingFeatures & features) == features;
}

bool texel_buffer_supports(const Context& context, VkFormat format) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(context.physical_device(), format, &fp);
    return (fp.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT) != 0;
}

// ---- Buffer ----

Buffer::Buffer(Context& context, VkDeviceSize size, VkBufferUsageFlags usage, MemoryLocation location)
    : device_(context.device()), size_(size) {
    const bool host_visible = location == MemoryLocation::host_visible;
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = host_visible ? usage : usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &info, nullptr, &buffer_), "vkCreateBuffer");
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, buffer_, &req);
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = req.size;
    try {
        alloc.memoryTypeIndex =
            context.memory_type(req.memoryTypeBits, host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                                                       VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                                                 : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        check(vkAllocateMemory(device_, &alloc, nullptr, &memory_), "vkAllocateMemory (buffer)");
        check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
        if (host_visible) {
            void* mapped = nullptr;
            check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped), "vkMapMemory");
            mapped_ = static_cast<std::byte*>(mapped);
        }
    } catch (...) {
        release();
        throw;
    }
}

Buffer::~Buffer() { release(); }

void Buffer::upload(Context& context, std::span<const std::byte> bytes) {
    if (bytes.size() > size_) throw RuntimeError("internal: buffer upload larger than the buffer");
    if (mapped_) {
        std::memcpy(mapped_, bytes.data(), bytes.size());
        return;
    }
    Buffer staging(context, bytes.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    std::memcpy(staging.mapped(), bytes.data(), bytes.size());
    context.submit_and_wait([&](VkCommandBuffer cmd) { record_buffer_copy(cmd, staging, *this, bytes.size()); });
}

StagedBuffer::StagedBuffer(Context& context, std::span<const std::byte> initial, VkBufferUsageFlags usage)
    : device_(context, initial.size(), usage, MemoryLocation::device_local) {
    device_.upload(context, initial);
}

void StagedBuffer::stage(Context& context, std::initializer_list<std::span<const std::byte>> parts) {
    std::size_t size = 0;
    for (const auto& part : parts) size += part.size();
    if (size > device_.size()) throw RuntimeError("internal: staged upload larger than the buffer");
    if (!staging_.handle()) staging_ = Buffer(context, device_.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    auto* at = static_cast<std::byte*>(staging_.mapped());
    for (const auto& part : parts) {
        std::memcpy(at, part.data(), part.size());
        at += part.size();
    }
    pending_ = size;
}

void StagedBuffer::record(VkCommandBuffer cmd) {
    if (pending_ == 0) return;
    record_buffer_copy(cmd, staging_, device_, pending_);
    pending_ = 0;
}

void record_buffer_copy(VkCommandBuffer cmd, const Buffer& from, const Buffer& to, VkDeviceSize size) {
    const VkBufferCopy region{0, 0, size};
    vkCmdCopyBuffer(cmd, from.handle(), to.handle(), 1, &region);
    VkBufferMemoryBarrier to_shader{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    to_shader.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    to_shader.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    to_shader.srcQueueFamilyIndex = to_shader.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    to_shader.buffer = to.handle();
    to_shader.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, 1,
                         &to_shader, 0, nullptr);
}

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
    if (this != &other) {
        release();
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        size_ = std::exchange(other.size_, 0);
        mapped_ = std::exchange(other.mapped_, nullptr);
    }
    return *this;
}

void Buffer::release() {
    if (!device_) return;
    if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
    if (memory_) vkFreeMemory(device_, memory_, nullptr);  // unmaps implicitly
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
    mapped_ = nullptr;
}

// ---- TexelView ----

TexelView::TexelView(Context& context, const Buffer& buffer, VkFormat format, const std::string& what)
    : device_(context.device()) {
    require_texels(context, buffer.size() / texel_size(format), what);
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer.handle();
    info.format = format;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    check(vkCreateBufferView(device_, &info, nullptr, &view_), "vkCreateBufferView");
}

TexelView::~TexelView() { release(); }

TexelView::TexelView(TexelView&& other) noexcept { *this = std::move(other); }

TexelView& TexelView::operator=(TexelView&& other) noexcept {
    if (this != &other) {
        release();
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        view_ = std::exchange(other.view_, VK_NULL_HANDLE);
    }
    return *this;
}

void TexelView::release() {
    if (device_ && view_) vkDestroyBufferView(device_, view_, nullptr);
    view_ = VK_NULL_HANDLE;
}

void require_texels(const Context& context, VkDeviceSize texels, const std::string& what) {
    const std::uint32_t limit = context.limits().maxTexelBufferElements;
    if (texels > limit)
        throw DeviceError(DeviceError::Kind::over_limit, what + " holds " + std::to_string(texels) +
                                                             " entries; this device's texel buffers hold " +
                                                             std::to_string(limit) + " (maxTexelBufferElements)");
}

TexelBuffer::TexelBuffer(Context& context, std::span<const std::byte> texels, VkFormat format,
                         const std::string& what) {
    require_texels(context, texels.size() / texel_size(format), what);
    buffer_ =
        Buffer(context, texels.size(), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
               MemoryLocation::device_local);
    buffer_.upload(context, texels);
    view_ = TexelView(context, buffer_, format, what);
}

// ---- Image ----

Image::Image(Context& context, const ImageDesc& desc, bool with_linear_sampler)
    : device_(context.device()), desc_(desc) {
    VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    info.imageType = desc.type;
    info.format = desc.format;
    info.extent = {desc.width, desc.height, desc.depth};
    info.mipLevels = 1;
    info.arrayLayers = 1;
    info.samples = VK_SAMPLE_COUNT_1_BIT;
    info.tiling = VK_IMAGE_TILING_OPTIMAL;
    info.usage = desc.usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    try {
        check(vkCreateImage(device_, &info, nullptr, &image_), "vkCreateImage");
        VkMemoryRequirements req;
        vkGetImageMemoryRequirements(device_, image_, &req);
        VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
        alloc.allocationSize = req.size;
        alloc.memoryTypeIndex = context.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        check(vkAllocateMemory(device_, &alloc, nullptr, &memory_), "vkAllocateMemory (image)");
        check(vkBindImageMemory(device_, image_, memory_, 0), "vkBindImageMemory");

        VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        view.image = image_;
        view.viewType = desc.type == VK_IMAGE_TYPE_3D   ? VK_IMAGE_VIEW_TYPE_3D
                        : desc.type == VK_IMAGE_TYPE_2D ? VK_IMAGE_VIEW_TYPE_2D
                                                        : VK_IMAGE_VIEW_TYPE_1D;
        view.format = desc.format;
        view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        check(vkCreateImageView(device_, &view, nullptr, &view_), "vkCreateImageView");

        if (with_linear_sampler) {
            // Texel centres sit at (i + 0.5) / n, which is exactly the contract's voxel-centre placement;
            // clamp-to-edge gives the contract's clamp inside the box.
            VkSamplerCreateInfo s{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
            s.magFilter = VK_FILTER_LINEAR;
            s.minFilter = VK_FILTER_LINEAR;
            s.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
            s.addressModeU = s.addressModeV = s.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
            s.maxLod = 0.0f;
            check(vkCreateSampler(device_, &s, nullptr, &sampler_), "vkCreateSampler");
        }
    } catch (...) {
        release();
        throw;
    }
}

Image::~Image() { release(); }

Image::Image(Image&& other) noexcept { *this = std::move(other); }

Image& Image::operator=(Image&& other) noexcept {
    if (this != &other) {
        release();
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        image_ = std::exchange(other.image_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        view_ = std::exchange(other.view_, VK_NULL_HANDLE);
        sampler_ = std::exchange(other.sampler_, VK_NULL_HANDLE);
        desc_ = other.desc_;
    }
    return *this;
}

void Image::release() {
    if (!device_) return;
    if (sampler_) vkDestroySampler(device_, sampler_, nullptr);
    if (view_) vkDestroyImageView(device_, view_, nullptr);
    if (image_) vkDestroyImage(device_, image_, nullptr);
    if (memory_) vkFreeMemory(device_, memory_, nullptr);
    sampler_ = VK_NULL_HANDLE;
    view_ = VK_NULL_HANDLE;
    image_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
}

void Image::upload(Context& context, std::span<const std::byte> texels, VkImageLayout final_layout) {
    const VkDeviceSize slice = VkDeviceSize(desc_.width) * desc_.height * texel_size(desc_.format);
    if (texels.size() != slice * desc_.depth) throw RuntimeError("internal: image upload size mismatch");
    upload_slabs(
        context,
        [&](std::uint32_t z0, std::uint32_t z1, std::byte* staging) {
            std::memcpy(staging, texels.data() + z0 * slice, (z1 - z0) * slice);
        },
        final_layout);
}

void Image::upload_slabs(Context& context, const std::function<void(std::uint32_t, std::uint32_t, std::byte*)>& fill,
                         VkImageLayout final_layout) {
    const VkDeviceSize slice = VkDeviceSize(desc_.width) * desc_.height * texel_size(desc_.format);
    const std::uint32_t depth = std::max<std::uint32_t>(desc_.depth, 1);
    const std::uint32_t per_slab =
        std::uint32_t(std::clamp<VkDeviceSize>(kStagingBytes / std::max<VkDeviceSize>(slice, 1), 1, depth));
    Buffer staging(context, slice * per_slab, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);

    VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.image = image_;
    barrier.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    for (std::uint32_t z0 = 0; z0 < depth; z0 += per_slab) {
        const std::uint32_t z1 = std::min(depth, z0 + per_slab);
        fill(z0, z1, staging.mapped());
        context.submit_and_wait([&](VkCommandBuffer cmd) {
            // The first slab finds the image undefined; each later one finds it as the last copy left it.
            barrier.srcAccessMask = z0 == 0 ? 0 : VK_ACCESS_TRANSFER_WRITE_BIT;
            barrier.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            barrier.oldLayout = z0 == 0 ? VK_IMAGE_LAYOUT_UNDEFINED : VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
            barrier.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
            vkCmdPipelineBarrier(cmd, z0 == 0 ? VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT : VK_PIPELINE_STAGE_TRANSFER_BIT,
                                 VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1, &barrier);
            VkBufferImageCopy region{};
            region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
            region.imageOffset = {0, 0, std::int32_t(z0)};
            region.imageExtent = {desc_.width, desc_.height, z1 - z0};
            vkCmdCopyBufferToImage(cmd, staging.handle(), image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
            if (z1 == depth) {
                barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
                barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
                barrier.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
                barrier.newLayout = final_layout;
                vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0,
                                     nullptr, 0, nullptr, 1, &barrier);
            }
        });
    }
}

std::string gib_text(double bytes) {
    char text[32];
    std::snprintf(text, sizeof text, "%.2f GiB", bytes / double(1ull << 30));
    return text;
}

void require_memory(const Context& context, const std::string& what, VkDeviceSize largest, VkDeviceSize total) {
    const Context::MemoryLimits& limits = context.memory_limits();
    const auto gib = [](VkDeviceSize bytes) { return gib_text(double(bytes)); };
    if (limits.max_allocation && largest > limits.max_allocation)
        throw DeviceError(
            DeviceError::Kind::out_of_memory,
            what + " needs " + gib(largest) + " in one allocation; this device allows " + gib(limits.max_allocation));
    if (limits.device_local_heap && total > limits.device_local_heap)
        throw DeviceError(DeviceError::Kind::out_of_memory, what + " needs " + gib(total) + "; this device has " +
                                                                gib(limits.device_local_heap) +
                                                                " of device-local memory");
}

}  // namespace volcast::gpu
