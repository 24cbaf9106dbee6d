#include <gtest/gtest.h>

#include "gpu/device_choice.h"

using namespace volcast::gpu;

namespace {
std::vector<DeviceCandidate> machine() {
    return {
        {0, "llvmpipe (LLVM 15.0.6, 256 bits)", DeviceKind::cpu, "llvmpipe", ""},
        {1, "Intel(R) UHD Graphics 770", DeviceKind::integrated_gpu, "Intel open-source Mesa driver", ""},
        {2, "NVIDIA GeForce RTX 4090", DeviceKind::discrete_gpu, "NVIDIA", ""},
        {3, "Old GPU", DeviceKind::discrete_gpu, "x", "supports only Vulkan 1.0 (volcast needs 1.1)"},
    };
}
}  // namespace

TEST(DeviceChoice, DefaultPrefersDiscreteThenIntegratedThenCpu) {
    auto c = choose_device(machine(), "");
    ASSERT_EQ(c.chosen, 2);
    EXPECT_TRUE(c.verdicts[2].chosen);
    EXPECT_NE(c.verdicts[0].reason.find("ranks higher"), std::string::npos);
    EXPECT_NE(c.verdicts[3].reason.find("Vulkan 1.0"), std::string::npos);

    auto no_discrete = machine();
    no_discrete.erase(no_discrete.begin() + 2);
    EXPECT_EQ(choose_device(no_discrete, "").chosen, 1);
    EXPECT_EQ(choose_device({machine()[0]}, "").chosen, 0);
}

TEST(DeviceChoice, SelectorsNarrowTheChoice) {
    EXPECT_EQ(choose_device(machine(), "cpu").chosen, 0);
    EXPECT_EQ(choose_device(machine(), "gpu").chosen, 2);
    EXPECT_EQ(choose_device(machine(), "1").chosen, 1);
    EXPECT_EQ(choose_device(machine(), "intel").chosen, 1);  // case-insensitive substring
    EXPECT_EQ(choose_device(machine(), "LLVMPIPE").chosen, 0);
}

TEST(DeviceChoice, NoMatchExplainsEveryCandidate) {
    auto c = choose_device(machine(), "radeon");
    EXPECT_EQ(c.chosen, -1);
    ASSERT_EQ(c.verdicts.size(), 4u);
    for (const auto& v : c.verdicts) EXPECT_FALSE(v.reason.empty());
    EXPECT_EQ(choose_device(machine(), "3").chosen, -1);  // unsuitable even when named
    EXPECT_EQ(choose_device({}, "").chosen, -1);
}
