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
    // w: the step's opacity up to 1/2, minus its transmittance beyond.
    EXPECT_NEAR(table.entries[150].w, 1.0 - f <= 0.5 ? 1.0 - f : -f, 1e-7);
    EXPECT_NEAR(table.entries[150].x, c.r * (1.0 - f), 1e-6);
    EXPECT_EQ(table.entries[0].w, 0.0f);  // transparent: no opacity, no emission
    EXPECT_EQ(table.entries[0].x, 0.0f);
}

TEST(Classification, ThinMediaKeepTheirOpacityInTheStepTable) {
    // alpha 1e-9 per unit: 1 - f is 1e-9 h, which float holds to 7 digits; f itself would round to 1.
    scene::TransferFunction tf;
    tf.points = {{0, {1, 1, 1}, 1e-9}, {1, {1, 1, 1}, 1e-9}};
    const auto table = render::make_step_table(tf, 16, 0.5);
    for (const glm::vec4& e : table.entries) {
        EXPECT_NEAR(double(e.w), 0.5e-9, 1e-16);
        EXPECT_NEAR(double(e.x), 0.5e-9, 1e-16);
    }
    // A thick one keeps its transmittance: exp(-50) is no 1 - 1.
    tf.points = {{0, {1, 1, 1}, 1 - 1e-6}, {1, {1, 1, 1}, 1 - 1e-6}};
    tf.opacity_unit = 1.0 / 50.0 * -std::log(1e-6);
    const auto thick = render::make_step_table(tf, 4, 1.0);
    EXPECT_NEAR(double(thick.entries[0].w) / -std::exp(-50.0), 1.0, 1e-6);
}

// The kernel's lookup, in float as a GPU evaluates it: fma(texel - origin, scale, offset), truncated.
std::size_t kernel_entry(const render::TransferTable& table, const render::TexelLookup& lookup, float texel) {
    const float x = std::fma(texel - lookup.origin, float(lookup.scale), float(lookup.offset));
    return std::size_t(std::clamp(x, 0.0f, float(double(table.entries.size()) - 0.5)));
}

TEST(Classification, TheLookupKeepsHalfAnEntryOnNarrowRangesFarFromZero) {
    // A spike 1e-4 wide at 128 (and at 1e6), on data whose texels are the values: the entry a texel reads
    // is the nearest to its value, within the half entry the table promises.
    for (double centre : {128.0, 1e6}) {
        scene::TransferFunction tf;
        const double w = 1e-4 * centre / 128.0;
        tf.points = {{centre - w, {0, 0, 0}, 0}, {centre, {1, 1, 1}, 1}, {centre + w, {0, 0, 0}, 0}};
        const auto table = render::make_color_table(tf, 65536);
        const auto lookup = render::texel_lookup(table, 1.0, 0.0);
        for (float texel = float(centre - w); double(texel) <= table.last_value;
             texel = std::nextafter(texel, INFINITY)) {
            if (double(texel) < table.first_value) continue;
            const double exact = (double(texel) - table.first_value) * table.coordinate_scale;
            EXPECT_LE(std::abs(double(kernel_entry(table, lookup, texel)) - exact), 0.5 + 1e-3) << texel;
        }
        // The peak itself reads an entry next to it: 128 lies half way between two of them.
        EXPECT_NEAR(table.entries[kernel_entry(table, lookup, float(centre))].a, 1.0f, 1.0 / 32767 + 1e-7);
    }
}

TEST(Classification, ASingleStepSwitchesAtTheFirstFloatPastIt) {
    // [[0, transparent], [1e-40, opaque]]: a range no table can spread over. Zeros stay transparent;
    // the switch lands on the smallest normal float, since a GPU may flush subnormal texels to zero.
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0}, {1e-40, {1, 1, 1}, 1}};
    const auto table = render::make_color_table(tf, 65536);
    ASSERT_TRUE(table.single_step);
    const auto lookup = render::texel_lookup(table, 1.0, 0.0);
    EXPECT_EQ(kernel_entry(table, lookup, 0.0f), 0u);
    EXPECT_EQ(kernel_entry(table, lookup, -1.0f), 0u);
    EXPECT_EQ(kernel_entry(table, lookup, 0x1p-126f), 1u);
    EXPECT_EQ(kernel_entry(table, lookup, 1.0f), 1u);
    // A step at 64 on integer data, and the same data stored with slope -1 (texel -64 is value 64).
    tf.points = {{64, {0, 0, 0}, 0}, {64, {1, 1, 1}, 1}};
    const auto step = render::make_color_table(tf, 65536);
    const auto up = render::texel_lookup(step, 1.0, 0.0);
    EXPECT_EQ(kernel_entry(step, up, 63.0f), 0u);
    EXPECT_EQ(kernel_entry(step, up, std::nextafter(64.0f, 0.0f)), 0u);
    EXPECT_EQ(kernel_entry(step, up, 64.0f), 1u);
    const auto down = render::texel_lookup(step, -1.0, 0.0);
    EXPECT_EQ(kernel_entry(step, down, -63.0f), 0u);
    EXPECT_EQ(kernel_entry(step, down, -64.0f), 1u);
    EXPECT_EQ(kernel_entry(step, down, -65.0f), 1u);
}

TEST(Classification, PointTableSplitsEachPointIntoAFloatAndItsRest) {
    scene::TransferFunction tf;
    tf.points = {{128 - 1e-6, {0, 0, 0}, 0}, {128, {1, 0.5, 0.25}, 1}, {128 + 1e-6, {0, 0, 0}, 0}};
    // value = 2 * texel + 10: point k sits at texel (value - 10) / 2.
    const auto points = render::make_point_table(tf, 2.0, 10.0);
    ASSERT_EQ(points.count, 3u);
    ASSERT_EQ(points.entries.size(), 6u);
    EXPECT_EQ(points.sign, 1.0f);
    for (std::size_t k = 0; k < 3; ++k) {
        const double x = (tf.points[k].value - 10.0) / 2.0;
        EXPECT_NEAR(double(points.entries[2 * k].x) + double(points.entries[2 * k].y), x, 1e-15);
    }
    EXPECT_NEAR(double(points.entries[0].z), 1.0 / 0.5e-6, 1.0);
    EXPECT_EQ(points.entries[4].z, 0.0f);  // the last point has no next one
    EXPECT_EQ(points.entries[3], glm::vec4(1.0f, 0.5f, 0.25f, 1.0f));
    // A negative slope: x = -texel runs with the values.
    const auto down = render::make_point_table(tf, -2.0, 10.0);
    EXPECT_EQ(down.sign, -1.0f);
    EXPECT_LT(double(down.entries[0].x) + double(down.entries[0].y),
              double(down.entries[2].x) + double(down.entries[2].y));
}

TEST(Classification, APureStepTableSwitchesAtTheStep) {
    // [[100, 0,0,0,0], [100, 1,1,1,0.9]]: transparent below 100, opaque at and above it.
    scene::TransferFunction step;
    step.points = {{100, {0, 0, 0}, 0}, {100, {1, 1, 1}, 0.9}};
    const auto table = render::make_color_table(step, 65536);
    ASSERT_EQ(table.entries.size(), 2u);
    const auto lookup = render::texel_lookup(table, 1.0, 0.0);
    auto entry = [&](double v) { return table.entries[kernel_entry(table, lookup, float(v))]; };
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
