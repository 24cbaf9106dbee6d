#include "gpu/context.h"

#include <algorithm>

#include <cstring>
#include <string>

#include "core/error.h"
#include "core/log.h"

namespace volcast::gpu {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

const char* result_name(VkResult r) {
    switch (r) {
        case VK_ERROR_OUT_OF_HOST_MEMORY:
            return "VK_ERROR_OUT_OF_HOST_MEMORY";
        case VK_ERROR_OUT_OF_DEVICE_MEMORY:
            return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
        case VK_ERROR_INITIALIZATION_FAILED:
            return "VK_ERROR_INITIALIZATION_FAILED";
        case VK_ERROR_DEVICE_LOST:
            return "VK_ERROR_DEVICE_LOST";
        case VK_ERROR_LAYER_NOT_PRESENT:
            return "VK_ERROR_LAYER_NOT_PRESENT";
        case VK_ERROR_EXTENSION_NOT_PRESENT:
            return "VK_ERROR_EXTENSION_NOT_PRESENT";
        case VK_ERROR_INCOMPATIBLE_DRIVER:
            return "VK_ERROR_INCOMPATIBLE_DRIVER";
        case VK_ERROR_FEATURE_NOT_PRESENT:
            return "VK_ERROR_FEATURE_NOT_PRESENT";
        default:
            return "VkResult error";
    }
}

bool layer_available(const char* name) {
    std::uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const auto& l : layers)
        if (std::strcmp(l.layerName, name) == 0) return true;
    return false;
}

bool layer_extension_available(const char* layer, const char* extension) {
    std::uint32_t count = 0;
    if (vkEnumerateInstanceExtensionProperties(layer, &count, nullptr) != VK_SUCCESS) return false;
    std::vector<VkExtensionProperties> extensions(count);
    vkEnumerateInstanceExtensionProperties(layer, &count, extensions.data());
    for (const auto& e : extensions)
        if (std::strcmp(e.extensionName, extension) == 0) return true;
    return false;
}

VkInstance create_instance(bool validation) {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "volcast";
    app.pEngineName = "volcast";
    app.apiVersion = VK_API_VERSION_1_1;

    std::vector<const char*> layers, extensions;
    if (validation) {
        if (!layer_available(kValidationLayer))
            throw RuntimeError(
                "Vulkan validation was requested but VK_LAYER_KHRONOS_validation is not installed "
                "(install the Debian package vulkan-validationlayers)");
        layers.push_back(kValidationLayer);
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    }
    // Synchronization validation too, where the layer offers it: frames in flight share a queue, and a
    // missing barrier between a staged copy and the kernel that reads it shows only there.
    const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    features.enabledValidationFeatureCount = 1;
    features.pEnabledValidationFeatures = enables;
    const bool sync_validation =
        validation && layer_extension_available(kValidationLayer, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    if (sync_validation) extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pNext = sync_validation ? &features : nullptr;
    info.pApplicationInfo = &app;
    info.enabledLayerCount = std::uint32_t(layers.size());
    info.ppEnabledLayerNames = layers.data();
    info.enabledExtensionCount = std::uint32_t(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    VkInstance instance = VK_NULL_HANDLE;
    const VkResult r = vkCreateInstance(&info, nullptr, &instance);
    if (r != VK_SUCCESS)
        throw RuntimeError(std::string("cannot start Vulkan (vkCreateInstance: ") + result_name(r) +
                           "); install a Vulkan driver, e.g. the Debian package mesa-vulkan-drivers for the "
                           "CPU device lavapipe");
    return instance;
}

DeviceKind kind_of(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
            return DeviceKind::discrete_gpu;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
            return DeviceKind::integrated_gpu;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
            return DeviceKind::virtual_gpu;
        case VK_PHYSICAL_DEVICE_TYPE_CPU:
            return DeviceKind::cpu;
        default:
            return DeviceKind::other;
    }
}

int compute_queue_family(VkPhysicalDevice device) {
    std::uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    for (std::uint32_t i = 0; i < count; ++i)
        if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return int(i);
    return -1;
}

// What volcast's kernels need of a device; the reason names the first missing piece.
std::string unsuitable_reason(VkPhysicalDevice device, const VkPhysicalDeviceProperties& props) {
    if (props.apiVersion < VK_API_VERSION_1_1) return "supports only Vulkan 1.0 (volcast needs 1.1)";
    if (compute_queue_family(device) < 0) return "has no compute queue";
    struct Need {
        VkFormat format;
        VkFormatFeatureFlags features;
        const char* what;
    };
    const Need needs[] = {
        {VK_FORMAT_R32_SFLOAT, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT, "linear filtering of R32_SFLOAT"},
        {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
         "linear filtering of R32G32B32A32_SFLOAT"},
    };
    for (const Need& need : needs) {
        VkFormatProperties fp;
        vkGetPhysicalDeviceFormatProperties(device, need.format, &fp);
        if ((fp.optimalTilingFeatures & need.features) != need.features) return std::string("lacks ") + need.what;
    }
    return "";
}

std::string driver_string(VkPhysicalDevice device, const VkPhysicalDeviceProperties& props) {
    if (props.apiVersion >= VK_API_VERSION_1_2) {
        VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
        VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
        p2.pNext = &driver;
        vkGetPhysicalDeviceProperties2(device, &p2);
        return std::string(driver.driverName) + " (" + driver.driverInfo + ")";
    }
    return "driver version " + std::to_string(props.driverVersion);
}

DeviceCapacity capacity_of(VkPhysicalDevice physical) {
    VkPhysicalDeviceMaintenance3Properties maintenance3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    props2.pNext = &maintenance3;
    vkGetPhysicalDeviceProperties2(physical, &props2);
    DeviceCapacity capacity;
    capacity.max_image_3d = props2.properties.limits.maxImageDimension3D;
    capacity.max_allocation = maintenance3.maxMemoryAllocationSize;
    capacity.max_texel_buffer = props2.properties.limits.maxTexelBufferElements;
    VkPhysicalDeviceMemoryProperties memory;
    vkGetPhysicalDeviceMemoryProperties(physical, &memory);
    for (std::uint32_t h = 0; h < memory.memoryHeapCount; ++h)
        if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
            capacity.device_local_heap = std::max(capacity.device_local_heap, memory.memoryHeaps[h].size);
    return capacity;
}

std::vector<DeviceCandidate> candidates_of(VkInstance instance, std::vector<VkPhysicalDevice>& devices) {
    std::uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance, &count, nullptr);
    devices.resize(count);
    vkEnumeratePhysicalDevices(instance, &count, devices.data());
    std::vector<DeviceCandidate> candidates;
    for (std::uint32_t i = 0; i < count; ++i) {
        VkPhysicalDeviceProperties props;
        vkGetPhysicalDeviceProperties(devices[i], &props);
        candidates.push_back({i, props.deviceName, kind_of(props.deviceType), driver_string(devices[i], props),
                              unsuitable_reason(devices[i], props), capacity_of(devices[i])});
    }
    return candidates;
}

std::string no_device_message(const DeviceChoice& choice, const std::string& selector) {
    if (choice.verdicts.empty())
        return "no Vulkan device found; install a Vulkan driver (e.g. the Debian package mesa-vulkan-drivers "
               "for the CPU device lavapipe)";
    std::string text =
        "no Vulkan device fits" + (selector.empty() ? std::string() : " the selector \"" + selector + "\"") + ":";
    for (const auto& v : choice.verdicts)
        text += "\n  [" + std::to_string(v.candidate.index) + "] " + v.candidate.name + ": " + v.reason;
    return text;
}

}  // namespace

void check(VkResult result, const char* what) {
    if (result == VK_SUCCESS) return;
    const std::string text = std::string(what) + " failed: " + result_name(result);
    // Out of memory is the one failure a smaller request or another device may cure.
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
        throw DeviceError(DeviceError::Kind::out_of_memory,
                          text + " (the volume or image may be too large for this device)");
    throw RuntimeError(text);
}

DeviceChoice survey_devices(const std::string& selector) {
    VkInstance instance = create_instance(false);
    std::vector<VkPhysicalDevice> devices;
    const auto candidates = candidates_of(instance, devices);
    vkDestroyInstance(instance, nullptr);
    return choose_device(candidates, selector);
}

Context::Context(const ContextOptions& options) {
    instance_ = create_instance(options.validation);
    try {
        if (options.validation) {
            VkDebugUtilsMessengerCreateInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
            info.messageSeverity =
                VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
            info.messageType =
                VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT;
            info.pfnUserCallback = &Context::on_debug_message;
            info.pUserData = this;
            auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
                vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
            if (!create) throw RuntimeError("the validation layer lacks VK_EXT_debug_utils");
            check(create(instance_, &info, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
        }

        std::vector<VkPhysicalDevice> devices;
        const DeviceChoice choice = choose_device(candidates_of(instance_, devices), options.device_selector);
        if (choice.chosen < 0)
            throw DeviceError(choice.verdicts.empty() ? DeviceError::Kind::no_driver : DeviceError::Kind::none_fits,
                              no_device_message(choice, options.device_selector));
        info_ = choice.verdicts[std::size_t(choice.chosen)].candidate;
        physical_ = devices[info_.index];
        VkPhysicalDeviceProperties props;
        vkGetPhysicalDeviceProperties(physical_, &props);
        limits_ = props.limits;
        memory_.max_allocation = info_.capacity.max_allocation;
        memory_.device_local_heap = info_.capacity.device_local_heap;
        queue_family_ = std::uint32_t(compute_queue_family(physical_));
        std::uint32_t family_count = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(physical_, &family_count, nullptr);
        std::vector<VkQueueFamilyProperties> families(family_count);
        vkGetPhysicalDeviceQueueFamilyProperties(physical_, &family_count, families.data());
        timestamps_ = families[queue_family_].timestampValidBits > 0 && limits_.timestampComputeAndGraphics;

        const float priority = 1.0f;
        VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
        queue_info.queueFamilyIndex = queue_family_;
        queue_info.queueCount = 1;
        queue_info.pQueuePriorities = &priority;
        VkDeviceCreateInfo device_info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
        device_info.queueCreateInfoCount = 1;
        device_info.pQueueCreateInfos = &queue_info;
        check(vkCreateDevice(physical_, &device_info, nullptr, &device_), "vkCreateDevice");
        vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

        VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        pool_info.queueFamilyIndex = queue_family_;
        check(vkCreateCommandPool(device_, &pool_info, nullptr, &command_pool_), "vkCreateCommandPool");
    } catch (...) {
        release();
        throw;
    }
    log::detail("Vulkan device: " + info_.name + " (" + to_string(info_.kind) + "), driver " + info_.driver);
}

Context::~Context() { release(); }

void Context::release() {
    if (device_) {
        vkDeviceWaitIdle(device_);
        if (command_pool_) vkDestroyCommandPool(device_, command_pool_, nullptr);
        vkDestroyDevice(device_, nullptr);
        device_ = VK_NULL_HANDLE;
    }
    if (messenger_) {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy) destroy(instance_, messenger_, nullptr);
        messenger_ = VK_NULL_HANDLE;
    }
    if (instance_) {
        vkDestroyInstance(instance_, nullptr);
        instance_ = VK_NULL_HANDLE;
    }
}

std::uint32_t Context::memory_type(std::uint32_t type_bits, VkMemoryPropertyFlags wanted) const {
    VkPhysicalDeviceMemoryProperties props;
    vkGetPhysicalDeviceMemoryProperties(physical_, &props);
    for (std::uint32_t i = 0; i < props.memoryTypeCount; ++i)
        if ((type_bits & (1u << i)) && (props.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
    throw RuntimeError("the Vulkan device offers no suitable memory type");
}

void Context::submit_and_wait(const std::function<void(VkCommandBuffer)>& record) {
    CommandStream stream(*this);
    stream.submit(record);
    stream.wait();
}

CommandStream::CommandStream(Context& context) : context_(context) {
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = context.command_pool();
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(context.device(), &alloc, &cmd_), "vkAllocateCommandBuffers");
    VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (VkResult r = vkCreateFence(context.device(), &fence_info, nullptr, &fence_); r != VK_SUCCESS) {
        vkFreeCommandBuffers(context.device(), context.command_pool(), 1, &cmd_);
        check(r, "vkCreateFence");
    }
}

CommandStream::~CommandStream() {
    // A device lost here must not throw from a destructor; the device is torn down next anyway.
    if (in_flight_) vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, UINT64_MAX);
    vkDestroyFence(context_.device(), fence_, nullptr);
    vkFreeCommandBuffers(context_.device(), context_.command_pool(), 1, &cmd_);
}

void CommandStream::submit(const std::function<void(VkCommandBuffer)>& record) {
    if (in_flight_) throw RuntimeError("internal: a command stream was submitted to while still in flight");
    check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(cmd_, &begin), "vkBeginCommandBuffer");
    record(cmd_);
    check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd_;
    check(vkResetFences(context_.device(), 1, &fence_), "vkResetFences");
    check(vkQueueSubmit(context_.queue(), 1, &submit, fence_), "vkQueueSubmit");
    in_flight_ = true;
}

void CommandStream::wait() {
    if (!in_flight_) return;
    // Cleared first: after a failed wait (device lost) the stream is not waited for again.
    in_flight_ = false;
    check(vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
}

std::vector<std::string> Context::validation_messages() const {
    std::lock_guard lock(messages_mutex_);
    return messages_;
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                                         VkDebugUtilsMessageTypeFlagsEXT,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* self = static_cast<Context*>(user);
    const std::string text = data && data->pMessage ? data->pMessage : "(no message)";
    {
        std::lock_guard lock(self->messages_mutex_);
        self->messages_.push_back(text);
    }
    log::warn("Vulkan validation: " + text);
    return VK_FALSE;
}

}  // namespace volcast::gpu
