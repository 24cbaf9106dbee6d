#include "gpu/pipeline.h"

#include <map>

#include "core/error.h"

namespace volcast::gpu {

ComputePipeline::ComputePipeline(Context& context, std::span<const std::uint32_t> spirv,
                                 std::span<const VkDescriptorType> bindings,
                                 std::span<const SpecializationConstant> constants, std::uint32_t set_count)
    : device_(context.device()), bindings_(bindings.begin(), bindings.end()) {
    try {
        build(spirv, constants, set_count);
    } catch (...) {
        release();
        throw;
    }
}

void ComputePipeline::build(std::span<const std::uint32_t> spirv, std::span<const SpecializationConstant> constants,
                            std::uint32_t set_count) {
    VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module_info.codeSize = spirv.size_bytes();
    module_info.pCode = spirv.data();
    check(vkCreateShaderModule(device_, &module_info, nullptr, &module_), "vkCreateShaderModule");

    std::vector<VkDescriptorSetLayoutBinding> layout_bindings;
    std::map<VkDescriptorType, std::uint32_t> type_counts;
    for (std::uint32_t i = 0; i < bindings_.size(); ++i) {
        layout_bindings.push_back({i, bindings_[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
        ++type_counts[bindings_[i]];
    }
    VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set_info.bindingCount = std::uint32_t(layout_bindings.size());
    set_info.pBindings = layout_bindings.data();
    check(vkCreateDescriptorSetLayout(device_, &set_info, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");

    VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &set_layout_;
    check(vkCreatePipelineLayout(device_, &layout_info, nullptr, &layout_), "vkCreatePipelineLayout");

    std::vector<VkSpecializationMapEntry> entries;
    std::vector<std::uint32_t> values;
    for (const auto& c : constants) {
        entries.push_back({c.id, std::uint32_t(values.size() * sizeof(std::uint32_t)), sizeof(std::uint32_t)});
        values.push_back(c.value);
    }
    VkSpecializationInfo spec{std::uint32_t(entries.size()), entries.data(), values.size() * sizeof(std::uint32_t),
                              values.data()};
    VkComputePipelineCreateInfo pipeline_info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    // Dispatches may start past the grid's origin (record_dispatch with a base): a frame runs only the
    // workgroups that can see the volume.
    pipeline_info.flags = VK_PIPELINE_CREATE_DISPATCH_BASE_BIT;
    pipeline_info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    pipeline_info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipeline_info.stage.module = module_;
    pipeline_info.stage.pName = "main";
    pipeline_info.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
    pipeline_info.layout = layout_;
    check(vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &pipeline_info, nullptr, &pipeline_),
          "vkCreateComputePipelines");

    std::vector<VkDescriptorPoolSize> sizes;
    sizes.reserve(type_counts.size());
    for (const auto& [type, count] : type_counts) sizes.push_back({type, count * set_count});
    VkDescriptorPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pool_info.maxSets = set_count;
    pool_info.poolSizeCount = std::uint32_t(sizes.size());
    pool_info.pPoolSizes = sizes.data();
    check(vkCreateDescriptorPool(device_, &pool_info, nullptr, &pool_), "vkCreateDescriptorPool");
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = pool_;
    const std::vector<VkDescriptorSetLayout> layouts(set_count, set_layout_);
    alloc.descriptorSetCount = set_count;
    alloc.pSetLayouts = layouts.data();
    sets_.resize(set_count);
    check(vkAllocateDescriptorSets(device_, &alloc, sets_.data()), "vkAllocateDescriptorSets");
}

ComputePipeline::~ComputePipeline() { release(); }

void ComputePipeline::release() {
    if (pool_) vkDestroyDescriptorPool(device_, pool_, nullptr);
    if (pipeline_) vkDestroyPipeline(device_, pipeline_, nullptr);
    if (layout_) vkDestroyPipelineLayout(device_, layout_, nullptr);
    if (set_layout_) vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
    if (module_) vkDestroyShaderModule(device_, module_, nullptr);
    pool_ = VK_NULL_HANDLE;
    pipeline_ = VK_NULL_HANDLE;
    layout_ = VK_NULL_HANDLE;
    set_layout_ = VK_NULL_HANDLE;
    module_ = VK_NULL_HANDLE;
}

void ComputePipeline::write(std::uint32_t set, std::uint32_t binding, const VkDescriptorImageInfo* image,
                            const VkDescriptorBufferInfo* buffer, const VkBufferView* texel_view) {
    VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    write.dstSet = sets_.at(set);
    write.dstBinding = binding;
    write.descriptorCount = 1;
    write.descriptorType = bindings_.at(binding);
    write.pImageInfo = image;
    write.pBufferInfo = buffer;
    write.pTexelBufferView = texel_view;
    vkUpdateDescriptorSets(device_, 1, &write, 0, nullptr);
}

void ComputePipeline::bind_buffer(std::uint32_t binding, const Buffer& buffer, std::uint32_t set) {
    const VkDescriptorBufferInfo info{buffer.handle(), 0, VK_WHOLE_SIZE};
    write(set, binding, nullptr, &info);
}

void ComputePipeline::bind_sampled_image(std::uint32_t binding, const Image& image, std::uint32_t set) {
    const VkDescriptorImageInfo info{image.sampler(), image.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    write(set, binding, &info, nullptr);
}

void ComputePipeline::bind_texel_buffer(std::uint32_t binding, const TexelView& view, std::uint32_t set) {
    const VkBufferView handle = view.handle();
    write(set, binding, nullptr, nullptr, &handle);
}

void ComputePipeline::bind_storage_image(std::uint32_t binding, const Image& image, std::uint32_t set) {
    const VkDescriptorImageInfo info{VK_NULL_HANDLE, image.view(), VK_IMAGE_LAYOUT_GENERAL};
    write(set, binding, &info, nullptr);
}

void ComputePipeline::record_dispatch(VkCommandBuffer cmd, std::uint32_t groups_x, std::uint32_t groups_y,
                                      std::uint32_t set) const {
    record_dispatch(cmd, Groups{0, 0, groups_x, groups_y}, set);
}

void ComputePipeline::record_dispatch(VkCommandBuffer cmd, const Groups& groups, std::uint32_t set) const {
    if (groups.count_x == 0 || groups.count_y == 0) return;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &sets_.at(set), 0, nullptr);
    vkCmdDispatchBase(cmd, groups.base_x, groups.base_y, 0, groups.count_x, groups.count_y, 1);
}

}  // namespace volcast::gpu
