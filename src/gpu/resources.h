#pragma once
// Move-only owners of Vulkan memory objects. Each is destroyed before the Context that made it.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/context.h"

namespace volcast::gpu {

enum class MemoryLocation : std::uint8_t {
    host_visible,  // mapped and coherent: staging, readbacks, parameters rewritten every frame
    device_local,  // read by kernels many times per frame: filled once through upload()
};

class Buffer {
public:
    Buffer() = default;
    Buffer(Context& context, VkDeviceSize size, VkBufferUsageFlags usage,
           MemoryLocation location = MemoryLocation::host_visible);
    ~Buffer();
    Buffer(Buffer&& other) noexcept;
    Buffer& operator=(Buffer&& other) noexcept;

    VkBuffer handle() const { return buffer_; }
    VkDeviceSize size() const { return size_; }
    std::byte* mapped() const { return mapped_; }  // null for device-local memory

    // Copies `bytes` to the start of the buffer (through a staging buffer when it is not mapped).
    void upload(Context& context, std::span<const std::byte> bytes);

private:
    void release();
    VkDevice device_ = VK_NULL_HANDLE;
    VkBuffer buffer_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    VkDeviceSize size_ = 0;
    std::byte* mapped_ = nullptr;
};

// A formatted view of a whole buffer, read by kernels as a uniform texel buffer (texelFetch): on lavapipe
// a texel fetch at a per-lane index is one vectorized gather, where a storage-buffer load at one is a loop
// over the lanes per component (a vec4 step-table entry cost DVR on the head 3x its trilinear fetch). The
// buffer must outlive the view and carry VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT.
class TexelView {
public:
    TexelView() = default;
    // Throws DeviceError when the buffer holds more texels than the device lets a texel buffer hold.
    TexelView(Context& context, const Buffer& buffer, VkFormat format, const std::string& what);
    ~TexelView();
    TexelView(TexelView&& other) noexcept;
    TexelView& operator=(TexelView&& other) noexcept;

    VkBufferView handle() const { return view_; }

private:
    void release();
    VkDevice device_ = VK_NULL_HANDLE;
    VkBufferView view_ = VK_NULL_HANDLE;
};

// A device-local buffer of formatted texels with its view: what a kernel reads at per-lane indices (see
// TexelView). `what` names it in the error a device too small for it raises, before anything is allocated.
class TexelBuffer {
public:
    TexelBuffer() = default;
    TexelBuffer(Context& context, std::span<const std::byte> texels, VkFormat format, const std::string& what);

    const Buffer& buffer() const { return buffer_; }
    const TexelView& view() const { return view_; }

private:
    Buffer buffer_;
    TexelView view_;  // after buffer_: destroyed first
};

// Throws DeviceError (over the limit) when `texels` entries are more than this device's texel buffers hold.
void require_texels(const Context& context, VkDeviceSize texels, const std::string& what);

struct ImageDesc {
    VkImageType type = VK_IMAGE_TYPE_3D;
    VkFormat format = VK_FORMAT_R32_SFLOAT;
    std::uint32_t width = 1, height = 1, depth = 1;
    VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
};

// A device-local image with one view; optionally a linear, clamp-to-edge sampler for trilinear lookups.
class Image {
public:
    Image() = default;
    Image(Context& context, const ImageDesc& desc, bool with_linear_sampler);
    ~Image();
    Image(Image&& other) noexcept;
    Image& operator=(Image&& other) noexcept;

    VkImage handle() const { return image_; }
    VkImageView view() const { return view_; }
    VkSampler sampler() const { return sampler_; }
    const ImageDesc& desc() const { return desc_; }

    // Copies tightly packed texels into the image and leaves it in `final_layout`.
    void upload(Context& context, std::span<const std::byte> texels, VkImageLayout final_layout);

    // The same, slab by slab of depth slices through a staging buffer of at most kStagingBytes (one slice
    // at least): `fill(z0, z1, staging)` writes slices [z0, z1), tightly packed. A 3-D image then never
    // needs a second copy of itself on the host.
    static constexpr VkDeviceSize kStagingBytes = VkDeviceSize(64) << 20;
    void upload_slabs(Context& context, const std::function<void(std::uint32_t, std::uint32_t, std::byte*)>& fill,
                      VkImageLayout final_layout);

private:
    void release();
    VkDevice device_ = VK_NULL_HANDLE;
    VkImage image_ = VK_NULL_HANDLE;
    VkDeviceMemory memory_ = VK_NULL_HANDLE;
    VkImageView view_ = VK_NULL_HANDLE;
    VkSampler sampler_ = VK_NULL_HANDLE;
    ImageDesc desc_;
};

// Records a copy of the first `size` bytes of `from` into `to` and makes them visible to compute shaders:
// an upload that rides in the caller's own command buffer instead of waiting on the queue.
void record_buffer_copy(VkCommandBuffer cmd, const Buffer& from, const Buffer& to, VkDeviceSize size);

// A device-local buffer whose later contents are staged on the host and copied by a command buffer the
// caller records anyway, so replacing them never waits on the queue (only the first fill does).
class StagedBuffer {
public:
    StagedBuffer() = default;
    StagedBuffer(Context& context, std::span<const std::byte> initial, VkBufferUsageFlags usage);

    const Buffer& buffer() const { return device_; }
    // Copies `bytes` (the buffer's size at most) to a host-side staging buffer; record() moves them.
    void stage(Context& context, std::span<const std::byte> bytes) { stage(context, {bytes}); }
    // The same for parts laid one after another.
    void stage(Context& context, std::initializer_list<std::span<const std::byte>> parts);
    // Records the copy of what was staged, if anything, and its barrier to compute shaders.
    void record(VkCommandBuffer cmd);

private:
    Buffer device_;
    Buffer staging_;            // made on the first stage()
    VkDeviceSize pending_ = 0;  // bytes staged and not yet recorded
};

// Bytes per texel of the formats volcast uses.
std::size_t texel_size(VkFormat format);

// "2.00 GiB": how messages about device memory spell sizes.
std::string gib_text(double bytes);

// Refuses, before anything is allocated, work this device cannot hold: `largest` bytes in one allocation
// (past VkPhysicalDeviceMaintenance3Properties::maxMemoryAllocationSize) or `total` bytes in all (past the
// largest device-local heap). Throws DeviceError (out of memory) saying what needs how much.
void require_memory(const Context& context, const std::string& what, VkDeviceSize largest, VkDeviceSize total);

// Whether `format` supports `features` in optimal tiling on this device.
bool format_supports(const Context& context, VkFormat format, VkFormatFeatureFlags features);
// Whether a uniform texel buffer of `format` can be read (beyond the formats every device reads).
bool texel_buffer_supports(const Context& context, VkFormat format);

}  // namespace volcast::gpu
