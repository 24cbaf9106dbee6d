#pragma once
// Shared set-up for the GPU tests: one Vulkan context per test program, always under the Khronos
// validation layer; every test fails if the layer reported anything while it ran.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/frame.h"
#include "gpu/context.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::testing {

class GpuTest : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        if (!context_) context_ = std::make_unique<gpu::Context>(gpu::ContextOptions{"", true});
    }
    void SetUp() override { messages_before_ = context_->validation_messages().size(); }
    void TearDown() override {
        const auto messages = context_->validation_messages();
        EXPECT_EQ(messages.size(), messages_before_) << "validation layer: " << messages.back();
    }

public:
    static gpu::Context& context() { return *context_; }

    static Frame render(const volume::Volume& volume, const scene::TransferFunction& tf,
                        const scene::RenderSettings& settings, const scene::Camera& camera) {
        render::Renderer renderer(*context_, volume, tf, settings, camera.projection);
        return renderer.render(camera);
    }

private:
    static inline std::unique_ptr<gpu::Context> context_;
    std::size_t messages_before_ = 0;
};

struct ImageError {
    double rmse = 0.0;
    double max_abs = 0.0;
    std::size_t nonfinite = 0;
};

inline ImageError compare(const Frame& a, const Frame& b) {
    ImageError e;
    double sum = 0.0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
        for (int c = 0; c < 4; ++c) {
            const double d = double(a.rgba[i][c]) - double(b.rgba[i][c]);
            if (!std::isfinite(d)) {
                ++e.nonfinite;
                continue;
            }
            sum += d * d;
            e.max_abs = std::max(e.max_abs, std::abs(d));
        }
    e.rmse = std::sqrt(sum / double(a.rgba.size() * 4));
    return e;
}

// The Colin27 MRI head the demo renders (Debian package mricron-data). Throws, failing the test with
// what to install, when it is missing: these tests never pass silently without their data.
inline volume::Volume colin27_head() {
    const char* path = "/usr/share/mricron/templates/ch2.nii.gz";
    if (!std::filesystem::exists(path))
        throw std::runtime_error(std::string(path) + " is missing: install the Debian package mricron-data");
    return volume::load_nifti(path);
}

inline volume::Volume constant_volume(std::array<std::int64_t, 3> dims, glm::dvec3 spacing, float value) {
    volume::Volume v;
    v.dims = dims;
    v.spacing = spacing;
    v.type = VoxelType::float32;
    const std::size_t n = std::size_t(dims[0] * dims[1] * dims[2]);
    v.voxels.resize(n * sizeof(float));
    auto* f = reinterpret_cast<float*>(v.voxels.data());
    for (std::size_t i = 0; i < n; ++i) f[i] = value;
    v.min_value = v.max_value = value;
    v.origin = "constant";
    return v;
}

}  // namespace volcast::testing
