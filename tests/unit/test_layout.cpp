// The parameter block is declared once (glsl/shared/layout.h); this reads the member offsets glslang
// actually emitted for the kernel and holds the C++ struct to them, member by member.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>

#include "shared/layout.h"

namespace volcast::shaders {
extern const std::span<const std::uint32_t> dvr;
extern const std::span<const std::uint32_t> iso;
}  // namespace volcast::shaders

namespace {

struct SpirvStruct {
    std::map<std::uint32_t, std::string> member_names;
    std::map<std::uint32_t, std::uint32_t> member_offsets;
};

std::string literal_string(std::span<const std::uint32_t> words) {
    std::string s;
    for (std::uint32_t w : words)
        for (int b = 0; b < 4; ++b) {
            const char c = char((w >> (8 * b)) & 0xff);
            if (c == 0) return s;
            s += c;
        }
    return s;
}

SpirvStruct find_struct(std::span<const std::uint32_t> spirv, const std::string& name) {
    constexpr std::uint32_t kOpName = 5, kOpMemberName = 6, kOpMemberDecorate = 72, kDecorationOffset = 35;
    std::uint32_t id = 0;
    for (int pass = 0; pass < 2; ++pass) {
        SpirvStruct found;
        for (std::size_t i = 5; i < spirv.size();) {
            const std::uint32_t count = spirv[i] >> 16, op = spirv[i] & 0xffff;
            if (count == 0) break;
            const auto args = spirv.subspan(i + 1, count - 1);
            if (pass == 0 && op == kOpName && literal_string(args.subspan(1)) == name) id = args[0];
            if (pass == 1 && op == kOpMemberName && args[0] == id)
                found.member_names[args[1]] = literal_string(args.subspan(2));
            if (pass == 1 && op == kOpMemberDecorate && args[0] == id && args[2] == kDecorationOffset)
                found.member_offsets[args[1]] = args[3];
            i += count;
        }
        if (pass == 1) return found;
    }
    return {};
}

// Every member the kernel declares is one the host knows, at the same offset, and none is missing.
void expect_offsets_match(const SpirvStruct& s, const std::map<std::string, std::size_t>& host, const char* name) {
    ASSERT_EQ(s.member_names.size(), host.size()) << "GLSL and C++ " << name << " have different member counts";
    ASSERT_EQ(s.member_offsets.size(), host.size());
    for (const auto& [index, member] : s.member_names) {
        ASSERT_TRUE(host.count(member)) << "GLSL member " << member << " unknown to C++";
        EXPECT_EQ(s.member_offsets.at(index), host.at(member)) << name << "::" << member;
    }
}

}  // namespace

TEST(Layout, MarchParamsOffsetsMatchCompiledKernel) {
    using volcast::gpu_layout::MarchParams;
    ASSERT_EQ(volcast::shaders::dvr[0], 0x07230203u) << "not SPIR-V";
    const SpirvStruct s = find_struct(volcast::shaders::dvr, "MarchParams");
    const std::map<std::string, std::size_t> host = {
        {"eye", offsetof(MarchParams, eye)},
        {"right", offsetof(MarchParams, right)},
        {"true_up", offsetof(MarchParams, true_up)},
        {"forward", offsetof(MarchParams, forward)},
        {"box_min", offsetof(MarchParams, box_min)},
        {"box_max", offsetof(MarchParams, box_max)},
        {"inv_extent", offsetof(MarchParams, inv_extent)},
        {"classify", offsetof(MarchParams, classify)},
        {"background", offsetof(MarchParams, background)},
        {"march", offsetof(MarchParams, march)},
        {"image", offsetof(MarchParams, image)},
        {"value_range", offsetof(MarchParams, value_range)},
        {"aov", offsetof(MarchParams, aov)},
        {"bricks", offsetof(MarchParams, bricks)},
        {"texels", offsetof(MarchParams, texels)},
        {"lookup", offsetof(MarchParams, lookup)},
        {"light", offsetof(MarchParams, light)},
        {"crop_min", offsetof(MarchParams, crop_min)},
        {"crop_max", offsetof(MarchParams, crop_max)},
        {"clip", offsetof(MarchParams, clip)},
        {"jitter", offsetof(MarchParams, jitter)},
        {"contrast", offsetof(MarchParams, contrast)},
        {"contrast_groups", offsetof(MarchParams, contrast_groups)},
        {"coarse", offsetof(MarchParams, coarse)},
        {"coarse_march", offsetof(MarchParams, coarse_march)},
    };
    expect_offsets_match(s, host, "MarchParams");
    EXPECT_EQ(sizeof(MarchParams), (24u + VC_MAX_CLIP_PLANES) * 16u);
}

TEST(Layout, IsoParamsOffsetsMatchCompiledKernel) {
    using volcast::gpu_layout::IsoParams;
    const SpirvStruct s = find_struct(volcast::shaders::iso, "IsoParams");
    const std::map<std::string, std::size_t> host = {
        {"surface", offsetof(IsoParams, surface)},
        {"color", offsetof(IsoParams, color)},
        {"phong", offsetof(IsoParams, phong)},
        {"shading", offsetof(IsoParams, shading)},
        {"grid", offsetof(IsoParams, grid)},
        {"dims", offsetof(IsoParams, dims)},
        {"shape_value", offsetof(IsoParams, shape_value)},
        {"shape_gradient", offsetof(IsoParams, shape_gradient)},
        {"shape_color", offsetof(IsoParams, shape_color)},
        {"image_value", offsetof(IsoParams, image_value)},
        {"image_gradient", offsetof(IsoParams, image_gradient)},
    };
    expect_offsets_match(s, host, "IsoParams");
    EXPECT_EQ(sizeof(IsoParams), (2u * VC_MAX_ISOSURFACES + 6u + 3u * VC_MAX_SHAPES) * 16u);
}
