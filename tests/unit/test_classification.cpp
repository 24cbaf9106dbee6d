#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/classification.h"

using namespace volcast;

namespace {
scene::TransferFunction ramp() {
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0}, {100, {1, 0.5, 0.25}, 0.5}, {100, {2, 2, 2}, 0.9}, {200, {4, 4, 4}, 1.0}};
    tf.opacity_unit = 2.0;
    return tf;
}
}  // namespace

TEST(Classification, PiecewiseLinearClampedWithSteps) {
    const auto tf = ramp();
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, -5).a, 0.0);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 50).a, 0.25);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 50).r, 0.5);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 99.999999).a, 0.5 * 0.99999999);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 100).a, 0.9);  // at a step: the later point
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 150).r, 3.0);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 1e9).a, 1.0);
}

TEST(Classification, ExtinctionFollowsContractWithClamp) {
    const auto tf = ramp();
    EXPECT_DOUBLE_EQ(render::extinction(tf, 0.0), 0.0);
    EXPECT_NEAR(render::extinction(tf, 0.5), std::log(2.0) / 2.0, 1e-15);
    EXPECT_NEAR(render::extinction(tf, 1.0), -std::log(1e-6) / 2.0, 1e-9);
}

TEST(Classification, StepTableHoldsOneHomogeneousStepPerValue) {
    const auto tf = ramp();
    const double h = 0.5;
    const auto table = render::make_step_table(tf, 201, h);
    ASSERT_EQ(table.entries.size(), 201u);
    // Entry i holds value i (range 0..200).
    for (int i : {0, 37, 150, 200}) EXPECT_NEAR(i * table.coordinate_scale + table.coordinate_offset, i, 1e-12);
    const auto c = render::evaluate_transfer_function(tf, 150);
    const double f = std::exp(-render::extinction(tf, c.a) * h);
    EXPECT_NEAR(table.entries[150].w, f, 1e-7);
    EXPECT_NEAR(table.entries[150].x, c.r * (1.0 - f), 1e-6);
    EXPECT_FLOAT_EQ(table.entries[0].w, 1.0f);  // transparent: transmits everything, emits nothing
    EXPECT_FLOAT_EQ(table.entries[0].x, 0.0f);
}

TEST(Classification, APureStepTableSwitchesAtTheStep) {
    // [[100, 0,0,0,0], [100, 1,1,1,0.9]]: transparent below 100, opaque at and above it.
    scene::TransferFunction step;
    step.points = {{100, {0, 0, 0}, 0}, {100, {1, 1, 1}, 0.9}};
    const auto table = render::make_color_table(step, 65536);
    ASSERT_EQ(table.entries.size(), 2u);
    auto entry = [&](double v) {  // the kernel's nearest lookup: index round(x), clamped
        const double x = v * table.coordinate_scale + table.coordinate_offset + 0.5;
        return table.entries[std::size_t(std::clamp(x, 0.0, 1.5))];
    };
    EXPECT_EQ(entry(0).a, 0.0f);
    EXPECT_EQ(entry(99.9).a, 0.0f);
    EXPECT_FLOAT_EQ(entry(100).a, 0.9f);
    EXPECT_FLOAT_EQ(entry(200).a, 0.9f);
    // One point: the same value everywhere.
    scene::TransferFunction one;
    one.points = {{5, {1, 1, 1}, 0.5}};
    const auto flat = render::make_color_table(one, 65536);
    EXPECT_FLOAT_EQ(flat.entries.front().a, 0.5f);
    EXPECT_FLOAT_EQ(flat.entries.back().a, 0.5f);
}

TEST(Classification, DefaultEarlyTerminationBoundsTheError) {
    auto tf = ramp();
    scene::RenderSettings s;
    const double eps = render::early_termination_threshold(render::max_emission(tf), s);
    EXPECT_LE(eps * 4.0, 1e-3);  // the remainder is at most eps * max rgb (4 here)
    EXPECT_GT(eps, 0.0);
    s.early_termination = 0.0;
    EXPECT_EQ(render::early_termination_threshold(render::max_emission(tf), s), 0.0);
}
