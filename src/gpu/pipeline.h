#pragma once
// A compute pipeline with its descriptor sets: SPIR-V plus specialization constants in, a dispatchable
// object out. The binding list is the kernel's interface; the caller keeps its meaning. Several sets
// let one pipeline run over different resources (a frame and its error probe) without recompiling.
#include <cstdint>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/context.h"
#include "gpu/resources.h"

namespace volcast::gpu {

struct SpecializationConstant {
    std::uint32_t id;
    std::uint32_t value;  // bools as 0/1, floats bit-cast
};

class ComputePipeline {
public:
    ComputePipeline(Context& context, std::span<const std::uint32_t> spirv, std::span<const VkDescriptorType> bindings,
                    std::span<const SpecializationConstant> constants, std::uint32_t set_count = 1);
    ~ComputePipeline();
    ComputePipeline(const ComputePipeline&) = delete;
    ComputePipeline& operator=(const ComputePipeline&) = delete;

    void bind_buffer(std::uint32_t binding, const Buffer& buffer, std::uint32_t set = 0);
    void bind_sampled_image(std::uint32_t binding, const Image& image, std::uint32_t set = 0);
    void bind_storage_image(std::uint32_t binding, const Image& image, std::uint32_t set = 0);
    void bind_texel_buffer(std::uint32_t binding, const TexelView& view, std::uint32_t set = 0);

    // Binds the pipeline and set `set` and records a 2-D dispatch.
    void record_dispatch(VkCommandBuffer cmd, std::uint32_t groups_x, std::uint32_t groups_y,
                         std::uint32_t set = 0) const;
    // The same for the workgroups [base, base + count) of a larger grid: gl_GlobalInvocationID counts
    // from the grid's origin, as if the whole grid ran. Nothing for an empty range.
    struct Groups {
        std::uint32_t base_x = 0, base_y = 0, count_x = 0, count_y = 0;
    };
    void record_dispatch(VkCommandBuffer cmd, const Groups& groups, std::uint32_t set) const;

private:
    void build(std::span<const std::uint32_t> spirv, std::span<const SpecializationConstant> constants,
               std::uint32_t set_count);
    void write(std::uint32_t set, std::uint32_t binding, const VkDescriptorImageInfo* image,
               const VkDescriptorBufferInfo* buffer, const VkBufferView* texel_view = nullptr);
    void release();  // destroys what exists; safe on a partly built pipeline

    VkDevice device_;
    std::vector<VkDescriptorType> bindings_;
    VkShaderModule module_ = VK_NULL_HANDLE;
    VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    std::vector<VkDescriptorSet> sets_;
};

}  // namespace volcast::gpu
