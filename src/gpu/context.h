#pragma once
// Headless Vulkan: one instance, one device, one compute queue. No window, no swapchain.
// Knows nothing of scenes: callers bring buffers, images, SPIR-V and specialization constants.
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/device_choice.h"

namespace volcast::gpu {

struct ContextOptions {
    std::string device_selector;  // see choose_device
    bool validation = false;      // enable VK_LAYER_KHRONOS_validation and record every message
};

// Enumerates devices and judges each one, without creating a logical device (for `volcast devices`).
DeviceChoice survey_devices(const std::string& selector);

class Context {
public:
    explicit Context(const ContextOptions& options);
    ~Context();
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    VkDevice device() const { return device_; }
    VkPhysicalDevice physical_device() const { return physical_; }
    const DeviceCandidate& device_info() const { return info_; }
    const VkPhysicalDeviceLimits& limits() const { return limits_; }
    // What one allocation may take, and the largest device-local heap: work that needs more is refused
    // before anything is allocated, with the sizes, instead of failing part way.
    struct MemoryLimits {
        VkDeviceSize max_allocation = 0;
        VkDeviceSize device_local_heap = 0;
    };
    const MemoryLimits& memory_limits() const { return memory_; }
    double timestamp_period_ns() const { return limits_.timestampPeriod; }
    bool timestamps_supported() const { return timestamps_; }

    std::uint32_t memory_type(std::uint32_t type_bits, VkMemoryPropertyFlags wanted) const;

    // Records commands into a fresh command buffer, submits, and waits for completion.
    void submit_and_wait(const std::function<void(VkCommandBuffer)>& record);

    VkQueue queue() const { return queue_; }
    VkCommandPool command_pool() const { return command_pool_; }

    // Messages the validation layer has reported (warnings and errors); empty without validation.
    std::vector<std::string> validation_messages() const;

private:
    void release();  // destroys what exists; safe on a partly built Context
    static VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                           VkDebugUtilsMessageTypeFlagsEXT types,
                                                           const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                           void* user);

    VkInstance instance_ = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    std::uint32_t queue_family_ = 0;
    VkCommandPool command_pool_ = VK_NULL_HANDLE;
    DeviceCandidate info_;
    VkPhysicalDeviceLimits limits_{};
    MemoryLimits memory_;
    bool timestamps_ = false;
    mutable std::mutex messages_mutex_;
    std::vector<std::string> messages_;
};

// A command buffer and a fence of its own: what is submitted through it runs while the host goes on, until
// wait(). Several streams keep several frames in flight on the one queue. Used from one thread, like the
// Context itself.
class CommandStream {
public:
    explicit CommandStream(Context& context);
    ~CommandStream();  // waits for what is in flight
    CommandStream(const CommandStream&) = delete;
    CommandStream& operator=(const CommandStream&) = delete;

    // Records and submits; what was submitted before must have been waited for.
    void submit(const std::function<void(VkCommandBuffer)>& record);
    // Blocks until the last submission is done (at once when nothing is in flight).
    void wait();
    bool in_flight() const { return in_flight_; }

private:
    Context& context_;
    VkCommandBuffer cmd_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
    bool in_flight_ = false;
};

// Throws RuntimeError naming the call when a Vulkan call fails.
void check(VkResult result, const char* what);

}  // namespace volcast::gpu
