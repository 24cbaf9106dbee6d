// MIP, MinIP and average on the GPU against closed forms.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

// Gray identity over [0, 255]: alpha = value / 255, so the pixel's alpha reads the value back.
scene::TransferFunction gray_ramp() {
    scene::TransferFunction tf;
    tf.points = {{0, {1, 1, 1}, 0}, {255, {1, 1, 1}, 1}};
    return tf;
}

// Nearest lookup in the 65536-entry TF table: a value reads back within half an entry.
constexpr double kTableTolerance = 255.0 / 65535.0;

using volcast::testing::random_uint8;

// Looking down -z, one pixel per voxel column: pixel (px, py) is the ray through the centres of voxel
// column (px, dims.y - 1 - py).
scene::Camera down_the_columns(const volume::Volume& v) {
    scene::Camera c;
    c.projection = scene::Projection::orthographic;
    c.eye = {0, 0, 100};
    c.target = {0, 0, 0};
    c.up = {0, 1, 0};
    c.ortho_height = double(v.dims[1]) * v.spacing.y;
    return c;
}

scene::RenderSettings columns_settings(const volume::Volume& v, scene::Mode mode) {
    scene::RenderSettings s;
    s.mode = mode;
    s.width = std::uint32_t(v.dims[0]);
    s.height = std::uint32_t(v.dims[1]);
    s.step = 0.5;
    return s;
}

}  // namespace

TEST_F(GpuTest, AxisAlignedMipAndMinipEqualTheColumnExtremes) {
    const auto v = random_uint8({16, 12, 10}, 7);
    for (scene::Mode mode : {scene::Mode::mip, scene::Mode::minip}) {
        const Frame f = render(v, gray_ramp(), columns_settings(v, mode), down_the_columns(v));
        double worst = 0.0;
        for (std::int64_t j = 0; j < v.dims[1]; ++j)
            for (std::int64_t i = 0; i < v.dims[0]; ++i) {
                double extreme = mode == scene::Mode::mip ? 0.0 : 255.0;
                for (std::int64_t k = 0; k < v.dims[2]; ++k)
                    extreme = mode == scene::Mode::mip ? std::max(extreme, v.value(i, j, k))
                                                       : std::min(extreme, v.value(i, j, k));
                const double got = 255.0 * f.at(std::uint32_t(i), std::uint32_t(v.dims[1] - 1 - j)).a;
                worst = std::max(worst, std::abs(got - extreme));
            }
        EXPECT_LE(worst, kTableTolerance) << (mode == scene::Mode::mip ? "mip" : "minip");
    }
}

TEST_F(GpuTest, AverageOfAHomogeneousBoxIsTheConstant) {
    const auto v = volcast::testing::constant_volume({9, 7, 5}, {1, 2, 1}, 77.0f);
    scene::Camera camera;
    camera.eye = {30, -25, 20};
    scene::RenderSettings s;
    s.mode = scene::Mode::average;
    s.width = s.height = 32;
    const Frame f = render(v, gray_ramp(), s, camera);
    int hits = 0;
    for (const auto& c : f.rgba) {
        ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.a));
        if (c.a == 0.0f) continue;  // a ray that misses the box
        ++hits;
        EXPECT_NEAR(255.0 * c.a, 77.0, kTableTolerance);
        EXPECT_NEAR(c.r, c.a, 1e-6) << "premultiplied: rgb(v) * a(v), rgb = 1";
    }
    EXPECT_GT(hits, 100);
}

TEST_F(GpuTest, AverageValueRangeExcludesWhatItShould) {
    // Columns along z: the lower half of each column holds 10, the upper half 200.
    volume::Volume v = volcast::testing::constant_volume({4, 4, 16}, {1, 1, 1}, 10.0f);
    auto* voxels = reinterpret_cast<float*>(v.voxels.data());
    for (std::size_t i = 4 * 4 * 8; i < 4 * 4 * 16; ++i) voxels[i] = 200.0f;
    v.max_value = 200.0;
    auto s = columns_settings(v, scene::Mode::average);
    const auto camera = down_the_columns(v);

    const Frame all = render(v, gray_ramp(), s, camera);
    s.value_range = glm::dvec2(0.0, 100.0);
    const Frame low = render(v, gray_ramp(), s, camera);
    s.value_range = glm::dvec2(150.0, 255.0);
    const Frame high = render(v, gray_ramp(), s, camera);
    s.value_range = glm::dvec2(300.0, 400.0);
    const Frame none = render(v, gray_ramp(), s, camera);
    // The field is 10 up to the centre of voxel 7 (z = 7.5 from the face), 200 from the centre of voxel 8,
    // linear between: the exact means over the parts in range.
    const double low_ramp = 90.0 / 190.0, high_ramp = 50.0 / 190.0;  // lengths of the ramp in range
    const double exact_low = (10 * 7.5 + 55 * low_ramp) / (7.5 + low_ramp);
    const double exact_high = (200 * 7.5 + 175 * high_ramp) / (7.5 + high_ramp);
    // Midpoint samples decide in or out per step, so a range edge inside the ramp moves the mean by at
    // most (value jump) * (half a step) / (length in range).
    const double edge_tolerance = 190.0 * 0.25 / 7.5;
    for (std::uint32_t y = 0; y < 4; ++y)
        for (std::uint32_t x = 0; x < 4; ++x) {
            EXPECT_NEAR(255.0 * all.at(x, y).a, 105.0, 0.05) << "mean of the whole column";
            EXPECT_NEAR(255.0 * low.at(x, y).a, exact_low, edge_tolerance);
            EXPECT_NEAR(255.0 * high.at(x, y).a, exact_high, edge_tolerance);
            EXPECT_EQ(none.at(x, y).a, 0.0f) << "nothing in range: background";
        }
}

TEST_F(GpuTest, ProjectionsStayFiniteOnAConstantVolume) {
    const auto v = volcast::testing::constant_volume({8, 8, 8}, {1, 1, 1}, 128.0f);
    scene::Camera camera;
    camera.eye = {1, 2, 3};  // inside the box
    camera.target = {20, -10, 4};
    for (scene::Mode mode : {scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        scene::RenderSettings s;
        s.mode = mode;
        s.width = s.height = 24;
        s.background = {0.1, 0.2, 0.3, 1.0};
        const Frame f = render(v, gray_ramp(), s, camera);
        for (const auto& c : f.rgba) {
            for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(c[k]));
            EXPECT_NEAR(c.a, 1.0, 1e-6);                                    // 128/255 over an opaque background
            EXPECT_NEAR(c.r, 128.0 / 255 + (1 - 128.0 / 255) * 0.1, 1e-4);  // rgb 1 * a, over the background
        }
    }
}

TEST_F(GpuTest, ValueAovIsTheExactColumnExtremeAndMarksMisses) {
    const auto v = random_uint8({16, 12, 10}, 11);
    auto camera = down_the_columns(v);
    camera.ortho_height *= 2.0;  // the outer half of the frame misses the box
    for (scene::Mode mode : {scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        auto s = columns_settings(v, mode);
        s.width *= 2;
        s.height *= 2;
        s.aovs.value = true;
        const Frame f = render(v, gray_ramp(), s, camera);
        ASSERT_EQ(f.aovs.count("value"), 1u);
        const auto& value = f.aovs.at("value");
        // Pixel (px, py) sees column (px - W/4, dims.y - 1 - (py - H/4)) when inside.
        for (std::uint32_t py = 0; py < s.height; ++py)
            for (std::uint32_t px = 0; px < s.width; ++px) {
                const float got = value[std::size_t(py) * s.width + px];
                const std::int64_t i = std::int64_t(px) - v.dims[0] / 2;
                const std::int64_t j = v.dims[1] - 1 - (std::int64_t(py) - v.dims[1] / 2);
                if (i < 0 || i >= v.dims[0] || j < 0 || j >= v.dims[1]) {
                    if (mode == scene::Mode::mip) {
                        EXPECT_TRUE(std::isinf(got) && got < 0);
                    }
                    if (mode == scene::Mode::minip) {
                        EXPECT_TRUE(std::isinf(got) && got > 0);
                    }
                    if (mode == scene::Mode::average) {
                        EXPECT_TRUE(std::isnan(got));
                    }
                    EXPECT_EQ(f.at(px, py).a, 0.0f);
                    continue;
                }
                double expected = mode == scene::Mode::minip ? 255.0 : 0.0;
                for (std::int64_t k = 0; k < v.dims[2]; ++k) {
                    const double x = v.value(i, j, k);
                    if (mode == scene::Mode::mip) expected = std::max(expected, x);
                    if (mode == scene::Mode::minip) expected = std::min(expected, x);
                }
                if (mode == scene::Mode::average) continue;  // its closed form is checked elsewhere
                // Float sample positions land within ~1e-5 voxel of the centres: 1e-5 of the value range.
                EXPECT_NEAR(got, expected, 1e-5 * 255.0) << "column " << i << ", " << j;
            }
    }
}

namespace {

struct ValueError {
    double worst = 0.0;          // as a fraction of the volume's value range
    double fraction_over = 0.0;  // of the pixels, those off by more than 1e-3 of the range
};

// The per-pixel value of a projection against the exact reference, over pixels where both see a value.
ValueError value_error(const volume::Volume& v, const scene::Camera& camera, const scene::RenderSettings& s,
                       const Frame& gpu) {
    const reference::Field field(v);
    const auto mode = s.mode == scene::Mode::mip     ? reference::ProjectionMode::maximum
                      : s.mode == scene::Mode::minip ? reference::ProjectionMode::minimum
                                                     : reference::ProjectionMode::average;
    std::optional<reference::ValueRange> range;
    if (s.value_range) range = reference::ValueRange{s.value_range->x, s.value_range->y};
    std::vector<double> values;
    reference::render_projection(camera, gray_ramp(), s, field, mode, range, &values);
    double worst = 0.0;
    int over = 0;
    const auto& got = gpu.aovs.at("value");
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (std::isnan(values[i])) {
            EXPECT_TRUE(!std::isfinite(got[i])) << "pixel " << i << ": the reference sees nothing";
            continue;
        }
        const double e = std::abs(double(got[i]) - values[i]) / (v.max_value - v.min_value);
        over += e > 1e-3;
        if (e > 1e-3 && std::getenv("VOLCAST_DEBUG_PIXELS"))
            std::printf("pixel %zu (%zu, %zu): gpu %.6f ref %.6f\n", i, i % s.width, i / s.width, got[i], values[i]);
        worst = std::max(worst, e);
    }
    return {worst, double(over) / double(values.size())};
}

}  // namespace

TEST_F(GpuTest, ObliqueProjectionsOfTheHeadMatchTheReference) {
    const auto v = volcast::testing::colin27_head();
    scene::Camera camera;
    camera.eye = {230, 470, 150};
    camera.fov_y_degrees = 36;
    for (scene::Mode mode : {scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        scene::RenderSettings s;
        s.mode = mode;
        s.width = s.height = 64;
        s.aovs.value = true;
        if (mode == scene::Mode::average) s.value_range = glm::dvec2(20.0, 255.0);  // leave out the air
        const Frame f = render(v, gray_ramp(), s, camera);
        const ValueError e = value_error(v, camera, s, f);
        std::printf(
            "[ figures ] head %s 64x64 step 0.5: worst value error %.3g of the range, %.2f%% of pixels "
            "over 1e-3\n",
            mode == scene::Mode::mip     ? "mip"
            : mode == scene::Mode::minip ? "minip"
                                         : "average",
            e.worst, 100.0 * e.fraction_over);
        if (mode == scene::Mode::average) {
            // The trapezoid rule at step 0.5 (measured: 0.49% of pixels over 1e-3, worst 3.0e-3).
            EXPECT_LE(e.fraction_over, 0.01);
            EXPECT_LE(e.worst, 6e-3);
        } else {
            // Exact extrema of each cell's cubic (measured: worst 8e-6 for mip, 5e-6 for minip).
            EXPECT_EQ(e.fraction_over, 0.0);
            EXPECT_LE(e.worst, 1e-4);
        }
    }
}
