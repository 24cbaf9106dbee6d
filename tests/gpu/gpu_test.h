#pragma once
// Shared set-up for the GPU tests: one Vulkan context per test program, always under the Khronos
// validation layer; every test fails if the layer reported anything while it ran.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "core/frame.h"
#include "gpu/context.h"
#include "reference.h"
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

// The first demo scene's transfer function for Colin27 (skin and tissue, smooth, unlit).
inline scene::TransferFunction colin27_tf() {
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0},
                 {30, {0, 0, 0}, 0},
                 {50, {0.9, 0.6, 0.5}, 0.1},
                 {85, {0.9, 0.75, 0.65}, 0.15},
                 {110, {1.0, 0.95, 0.9}, 0.6},
                 {255, {1, 1, 1}, 0.95}};
    tf.opacity_unit = 3.0;
    return tf;
}

// The same pixels, bit for bit.
inline bool bit_equal(const Frame& a, const Frame& b) {
    return a.width == b.width && a.height == b.height &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(a.rgba[0])) == 0;
}

// The DVR tests' TF for the blobs volume: faint blue flanks, orange and white cores.
inline scene::TransferFunction blobs_tf() {
    scene::TransferFunction tf;
    tf.points = {
        {0.0, {0, 0, 0}, 0}, {0.25, {0.2, 0.4, 1.0}, 0.05}, {0.6, {1.0, 0.7, 0.3}, 0.4}, {1.2, {1, 1, 1}, 0.9}};
    tf.opacity_unit = 4.0;
    return tf;
}

// A spike 1/200 of the blobs' range wide: a march whose samples step over it misses it.
inline scene::TransferFunction spike_tf() {
    scene::TransferFunction tf;
    tf.points = {{0.0, {0, 0, 0}, 0},
                 {0.495, {0, 0, 0}, 0},
                 {0.5, {1.0, 0.8, 0.3}, 0.9},
                 {0.505, {0, 0, 0}, 0},
                 {2.0, {0, 0, 0}, 0}};
    tf.opacity_unit = 0.5;
    return tf;
}

// The largest RGBA difference of a frame (no background) from the closed form of a homogeneous box of
// colour rgb and extinction kappa: rgb (1 - T), alpha 1 - T, T = exp(-kappa * chord).
inline double homogeneous_box_error(const Frame& frame, const scene::Camera& camera, glm::dvec3 extent, glm::dvec3 rgb,
                                    double kappa) {
    double worst = 0.0;
    for (std::uint32_t py = 0; py < frame.height; ++py)
        for (std::uint32_t px = 0; px < frame.width; ++px) {
            const auto ray = reference::pixel_ray(camera, frame.width, frame.height, px, py);
            const double T = std::exp(-kappa * reference::box_chord(ray, extent).length());
            const glm::dvec4 expected(rgb * (1.0 - T), 1.0 - T);
            for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(double(frame.at(px, py)[c]) - expected[c]));
        }
    return worst;
}

// Uniformly random uint8 voxels: any voxel read from the wrong place shows.
inline volume::Volume random_uint8(std::array<std::int64_t, 3> dims, unsigned seed) {
    volume::Volume v;
    v.dims = dims;
    v.type = VoxelType::uint8;
    v.voxels.resize(std::size_t(dims[0] * dims[1] * dims[2]));
    std::mt19937 rng(seed);
    for (auto& b : v.voxels) b = std::byte(rng() % 256);
    v.origin = "random";
    volume::finish_volume(v);
    return v;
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
