// The renderer's frames in flight: frames submitted back to back come back in order, each as if it had
// been rendered alone, and a change of settings reaches only the frames submitted after it.
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "gpu_test.h"

using namespace volcast;
using volcast::testing::bit_equal;
using volcast::testing::GpuTest;

namespace {

scene::TransferFunction blob_tf() {
    scene::TransferFunction tf;
    tf.points = {{0.0, {0.1, 0.2, 0.9}, 0.0}, {0.5, {0.9, 0.6, 0.2}, 0.4}, {1.0, {1.0, 1.0, 1.0}, 0.9}};
    tf.opacity_unit = 1.0;
    return tf;
}

scene::Camera orbit_camera(double degrees) {
    scene::Camera c;
    const double a = degrees * M_PI / 180.0;
    c.eye = {60 * std::cos(a), 60 * std::sin(a), 20};
    c.target = {0, 0, 0};
    c.up = {0, 0, 1};
    c.fov_y_degrees = 35;
    return c;
}

class FramesInFlight : public GpuTest {
protected:
    volume::Volume volume_ = volume::make_procedural(volume::ProceduralKind::blobs, {40, 36, 32}, {1, 1, 1.25});
    scene::RenderSettings settings_ = [] {
        scene::RenderSettings s;
        s.width = 48;
        s.height = 40;
        s.step = 0.5;
        return s;
    }();
};

TEST_F(FramesInFlight, BackToBackFramesComeBackInOrderAsIfRenderedAlone) {
    render::Renderer renderer(context(), volume_, blob_tf(), settings_, scene::Projection::perspective);
    const std::vector<double> angles = {0, 40, 80, 120, 160};
    std::vector<Frame> alone;
    std::vector<render::ErrorEstimate> alone_error;
    for (double a : angles) {
        render::ErrorEstimate e;
        alone.push_back(renderer.render(orbit_camera(a), nullptr, &e));
        alone_error.push_back(e);
    }
    // Different angles give different frames, or the comparison below would prove nothing.
    ASSERT_FALSE(bit_equal(alone[0], alone[1]));

    std::vector<render::RenderedFrame> pipelined;
    for (double a : angles) {
        renderer.submit(orbit_camera(a));
        if (renderer.in_flight() == renderer.frames_in_flight()) pipelined.push_back(renderer.collect());
    }
    while (renderer.in_flight() > 0) pipelined.push_back(renderer.collect());
    ASSERT_EQ(pipelined.size(), angles.size());
    for (std::size_t i = 0; i < angles.size(); ++i) {
        EXPECT_TRUE(bit_equal(pipelined[i].frame, alone[i])) << "frame " << i;
        ASSERT_TRUE(pipelined[i].error.has_value());
        EXPECT_EQ(pipelined[i].error->rms, alone_error[i].rms) << "frame " << i;
        EXPECT_GT(pipelined[i].timing.dispatch_ms, 0.0);
    }
}

TEST_F(FramesInFlight, ASettingsChangeReachesOnlyTheFramesSubmittedAfterIt) {
    scene::RenderSettings fine = settings_;
    fine.step = 0.25;
    const scene::Camera camera = orbit_camera(30);
    const Frame coarse_alone = GpuTest::render(volume_, blob_tf(), settings_, camera);
    const Frame fine_alone = GpuTest::render(volume_, blob_tf(), fine, camera);
    ASSERT_FALSE(bit_equal(coarse_alone, fine_alone));

    render::Renderer renderer(context(), volume_, blob_tf(), settings_, scene::Projection::perspective);
    renderer.submit(camera);
    renderer.update(fine);  // while the coarse frame is in flight
    renderer.submit(camera);
    const render::RenderedFrame first = renderer.collect();
    const render::RenderedFrame second = renderer.collect();
    EXPECT_TRUE(bit_equal(first.frame, coarse_alone));
    EXPECT_TRUE(bit_equal(second.frame, fine_alone));
    EXPECT_DOUBLE_EQ(first.step_world, 0.5);
    EXPECT_DOUBLE_EQ(second.step_world, 0.25);
    // Back to the coarse step: the slot that marched fine must take the coarse tables up again.
    renderer.update(settings_);
    renderer.submit(camera);
    renderer.submit(camera);
    EXPECT_TRUE(bit_equal(renderer.collect().frame, coarse_alone));
    EXPECT_TRUE(bit_equal(renderer.collect().frame, coarse_alone));
}

TEST_F(FramesInFlight, SubmittingPastTheLimitOrCollectingNothingIsALogicError) {
    render::Renderer renderer(context(), volume_, blob_tf(), settings_, scene::Projection::perspective);
    EXPECT_THROW(renderer.collect(), RuntimeError);
    for (std::size_t i = 0; i < renderer.frames_in_flight(); ++i) renderer.submit(orbit_camera(double(i)));
    EXPECT_THROW(renderer.submit(orbit_camera(99)), RuntimeError);
    EXPECT_THROW(renderer.render(orbit_camera(99)), RuntimeError);
    // The renderer may be destroyed with frames in flight: it waits for them (the validation layer
    // checks that nothing is destroyed while in use).
}

// A frame too large to hold twice keeps one in flight, and renders the same.
TEST_F(FramesInFlight, AFrameOverTheBudgetKeepsOneInFlight) {
    render::Renderer two(context(), volume_, blob_tf(), settings_, scene::Projection::perspective);
    EXPECT_EQ(two.frames_in_flight(), 2u);
    render::RendererOptions tight;
    tight.second_frame_budget = 1024;  // bytes: less than any frame
    render::Renderer one(context(), volume_, blob_tf(), settings_, scene::Projection::perspective, tight);
    ASSERT_EQ(one.frames_in_flight(), 1u);
    one.submit(orbit_camera(20));
    EXPECT_THROW(one.submit(orbit_camera(40)), RuntimeError);
    const Frame first = one.collect().frame;
    EXPECT_TRUE(bit_equal(first, two.render(orbit_camera(20))));
    one.submit(orbit_camera(40));
    EXPECT_TRUE(bit_equal(one.collect().frame, two.render(orbit_camera(40))));
}

}  // namespace

TEST_F(FramesInFlight, RepeatRendersAreBitIdenticalInEveryModeWithTheirAovs) {
    // Same scene, same device, same build: the same bits, whether the frame comes from the renderer that
    // rendered it before, a fresh one, or between other frames in flight.
    for (const scene::Mode mode :
         {scene::Mode::dvr, scene::Mode::mip, scene::Mode::minip, scene::Mode::average, scene::Mode::iso}) {
        scene::RenderSettings s = settings_;
        s.mode = mode;
        if (mode == scene::Mode::iso) {
            s.isosurfaces = {{0.5, glm::dvec3(0.9, 0.6, 0.3), 0.6}, {0.8, glm::dvec3(0.2, 0.5, 1.0), 1.0}};
            s.aovs.normal = true;
        }
        if (mode != scene::Mode::mip && mode != scene::Mode::minip && mode != scene::Mode::average) s.aovs.depth = true;
        if (mode == scene::Mode::dvr) {
            // With every dvr feature that draws on more than the sample: jitter, lighting, pre-integration.
            s.aovs.transmittance = true;
            s.jitter = scene::Jitter{11};
            s.shading = scene::Shading::phong;
            s.classification = scene::Classification::preintegrated;
        }
        if (mode != scene::Mode::dvr) s.aovs.value = true;
        render::Renderer first(context(), volume_, blob_tf(), s, scene::Projection::perspective);
        const Frame once = first.render(orbit_camera(30));
        (void)first.render(orbit_camera(200));  // something else in between
        const Frame again = first.render(orbit_camera(30));
        render::Renderer fresh(context(), volume_, blob_tf(), s, scene::Projection::perspective);
        const Frame anew = fresh.render(orbit_camera(30));
        for (const Frame* other : {&again, &anew}) {
            EXPECT_TRUE(bit_equal(once, *other)) << scene::to_string(mode);
            ASSERT_EQ(once.aovs.size(), other->aovs.size());
            for (const auto& [name, plane] : once.aovs)
                EXPECT_EQ(std::memcmp(plane.data(), other->aovs.at(name).data(), plane.size() * sizeof(float)), 0)
                    << scene::to_string(mode) << " AOV " << name;
        }
        EXPECT_FALSE(once.aovs.empty());
    }
}
