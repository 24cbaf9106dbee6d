#pragma once
// Which Vulkan device a render runs on, and why. Pure logic over a list of candidates, so the policy is
// testable without a driver: by default a discrete GPU, then an integrated one, then any other GPU, then a
// CPU device (lavapipe); `--device` narrows the choice by index, name substring, "cpu" or "gpu".
#include <cstdint>
#include <string>
#include <vector>

namespace volcast::gpu {

enum class DeviceKind : std::uint8_t { discrete_gpu, integrated_gpu, virtual_gpu, cpu, other };

// What a device can hold, read before any logical device exists, so that work too large for it is refused
// before anything is loaded.
struct DeviceCapacity {
    std::uint32_t max_image_3d = 0;       // texels along each axis of a 3-D image
    std::uint64_t max_allocation = 0;     // bytes in one allocation (maxMemoryAllocationSize); 0: unknown
    std::uint64_t device_local_heap = 0;  // bytes of the largest device-local heap; 0: unknown
    std::uint64_t max_texel_buffer = 0;   // texels one texel-buffer binding reads (maxTexelBufferElements)
};

struct DeviceCandidate {
    std::uint32_t index = 0;
    std::string name;
    DeviceKind kind = DeviceKind::other;
    std::string driver;             // e.g. "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))"
    std::string unsuitable_reason;  // empty when the device can run volcast
    DeviceCapacity capacity;
};

struct DeviceVerdict {
    DeviceCandidate candidate;
    bool chosen = false;
    std::string reason;  // why chosen, or why not
};

struct DeviceChoice {
    std::vector<DeviceVerdict> verdicts;  // one per candidate, in enumeration order
    int chosen = -1;                      // index into verdicts, -1 when none fits
};

std::string to_string(DeviceKind kind);

// `selector`: "" (automatic), "cpu", "gpu", a decimal index, or a case-insensitive name substring.
DeviceChoice choose_device(const std::vector<DeviceCandidate>& candidates, const std::string& selector);

}  // namespace volcast::gpu
