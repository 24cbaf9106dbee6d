// "nan": "transparent": the cells NaN voxels are corners of hold no field. The renderer reads the volume
// as volume::mark_nan_cells leaves it (NaN voxels at the lowest value, the cells' bits beside); the CPU
// reference is given the voxels still NaN and finds the cells itself (reference.h, Field). Each mode's
// frame must match the reference's, and must not be what the same voxels give with NaN as a value.
#include <cmath>
#include <limits>

#include "gpu_test.h"
#include "reference_scene.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

// Blobs with a ball of NaN inside one of them and NaN over the first four x layers (a statistical map's
// outside): 36x32x28, spacing (1, 1.1, 0.9).
volume::Volume with_nans(std::size_t* count = nullptr) {
    volume::Volume v = volume::make_procedural(volume::ProceduralKind::blobs, {36, 32, 28}, {1.0, 1.1, 0.9});
    auto* data = reinterpret_cast<float*>(v.voxels.data());
    std::size_t n = 0;
    for (std::int64_t k = 0; k < 28; ++k)
        for (std::int64_t j = 0; j < 32; ++j)
            for (std::int64_t i = 0; i < 36; ++i) {
                const bool ball = std::hypot(double(i - 20), double(j - 15), double(k - 13)) < 4.5;
                if (ball || i < 4) {
                    data[std::size_t(i + 36 * (j + 32 * k))] = std::numeric_limits<float>::quiet_NaN();
                    ++n;
                }
            }
    if (count) *count = n;
    return v;
}

scene::Scene nan_scene(scene::Mode mode) {
    scene::Scene s;
    s.volume.options.nan = std::numeric_limits<double>::quiet_NaN();
    s.transfer_function = volcast::testing::blobs_tf();
    s.camera.eye = {-60, -75, 40};
    s.camera.target = {1, -0.5, 0.5};
    s.camera.up = {0, 0, 1};
    s.camera.fov_y_degrees = 30;
    s.render.mode = mode;
    s.render.width = 56;
    s.render.height = 48;
    s.render.step = 0.125;
    if (mode == scene::Mode::iso) s.render.isosurfaces = {{0.45, std::nullopt, 1.0}};
    return s;
}

Frame gpu_frame(const volume::Volume& v, const scene::Scene& s) {
    return GpuTest::render(v, s.transfer_function, s.render, s.camera);
}

class NanCells : public GpuTest {};

TEST_F(NanCells, EachModeSeesNothingWhereNaNVoxelsAre) {
    std::size_t nans = 0;
    const volume::Volume kept = with_nans(&nans);
    volume::Volume marked = kept;
    volume::mark_nan_cells(marked);
    ASSERT_TRUE(marked.nan_cells.has_value());
    EXPECT_EQ(marked.nan_cells->nan_voxels, nans);
    // NaN as a value instead: the lowest value (what the marked voxels hold) without the cells.
    volume::Volume filled = marked;
    filled.nan_cells.reset();

    struct Case {
        scene::Mode mode;
        bool lit;
        double rmse;  // against the reference (measured: 1.9e-4, 1.5e-4, 1.1e-7, 8.6e-10, 6.1e-5, 0)
    };
    for (const Case c : {Case{scene::Mode::dvr, false, 5e-4}, Case{scene::Mode::dvr, true, 5e-4},
                         Case{scene::Mode::mip, false, 1e-6}, Case{scene::Mode::minip, false, 1e-6},
                         Case{scene::Mode::average, false, 2e-4}, Case{scene::Mode::iso, false, 1e-6}}) {
        SCOPED_TRACE(std::string(scene::to_string(c.mode)) + (c.lit ? " lit" : ""));
        scene::Scene s = nan_scene(c.mode);
        if (c.lit) s.render.shading = scene::Shading::phong;
        const Frame exact = reference::render_scene(s, kept);
        const Frame gpu = gpu_frame(marked, s);
        const auto error = volcast::testing::compare(gpu, exact);
        EXPECT_EQ(error.nonfinite, 0u);
        EXPECT_LT(error.rmse, c.rmse) << "max " << error.max_abs;
        // The reference given the marked volume (its cells, not its NaN) is the same picture.
        EXPECT_LT(volcast::testing::compare(reference::render_scene(s, marked), exact).max_abs, 1e-12);
        // And the cells matter: without them the lowest value shows where the NaN voxels are.
        EXPECT_GT(volcast::testing::compare(gpu_frame(filled, s), exact).rmse, 10.0 * error.rmse + 1e-4);
    }
}

}  // namespace
