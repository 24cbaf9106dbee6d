// The demo's real data, the Colin27 MRI head, on the GPU against the CPU reference.
#include <cstdio>
#include <filesystem>

#include "gpu_test.h"
#include "reference.h"

using namespace volcast;
using volcast::testing::GpuTest;

TEST_F(GpuTest, Colin27HeadMatchesReference) {
    const auto volume = volcast::testing::colin27_head();
    const scene::TransferFunction tf = volcast::testing::colin27_tf();
    scene::Camera camera;
    camera.eye = {160, 330, 110};  // closer than the demo: more of the frame is head
    camera.fov_y_degrees = 36;
    scene::RenderSettings s;
    s.width = 96;
    s.height = 96;
    const Frame gpu = render(volume, tf, s, camera);
    const Frame ref = reference::render_dvr(camera, tf, s, volume);
    const auto e = volcast::testing::compare(gpu, ref);
    std::printf("[ figures ] Colin27 head 96x96 step 0.5: RMSE %.3g, max abs error %.3g\n", e.rmse, e.max_abs);
    EXPECT_EQ(e.nonfinite, 0u);
    // Measured 4.0e-4 / 3.3e-3 on lavapipe.
    EXPECT_LE(e.rmse, 2e-3);
    EXPECT_LE(e.max_abs, 2e-2);
}
