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
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 100).a, 0.9);   // at a step: the later point
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 150).r, 3.0);
    EXPECT_DOUBLE_EQ(render::evaluate_transfer_function(tf, 1e9).a, 1.0);
}

TEST(Classification, ExtinctionFollowsContractWithClamp) {
    const auto tf = ramp();
    EXPECT_DOUBLE_EQ(render::extinction(tf, 0.0), 0.0);
    EXPECT_NEAR(render::extinction(tf, 0.5), std::log(2.0) / 2.0, 1e-15);
    EXPECT_NEAR(render::extinction(tf, 1.0), -std::log(1e-6) / 2.0, 1e-9);
}

TEST(Classification, TableCoordinatesHitEntries) {
    const auto tf = ramp();
    const auto table = render::make_transfer_table(tf, 201);
    ASSERT_EQ(table.entries.size(), 201u);
    // Entry i holds value i (range 0..200).
    for (int i : {0, 37, 150, 200}) EXPECT_NEAR(i * table.coordinate_scale + table.coordinate_offset, i, 1e-12);
    const auto c = render::evaluate_transfer_function(tf, 150);
    const double w = render::extinction(tf, c.a) / std::log(2.0);
    EXPECT_NEAR(table.entries[150].w, w, 1e-5 * w);
    EXPECT_NEAR(table.entries[150].x, c.r, 1e-6);
}

TEST(Classification, DefaultEarlyTerminationBoundsTheError) {
    auto tf = ramp();
    scene::RenderSettings s;
    const double eps = render::early_termination_threshold(tf, s);
    EXPECT_LE(eps * 4.0, 1e-3);   // the remainder is at most eps * max rgb (4 here)
    EXPECT_GT(eps, 0.0);
    s.early_termination = 0.0;
    EXPECT_EQ(render::early_termination_threshold(tf, s), 0.0);
}

TEST(Classification, PiecesReproduceTheTransferFunction) {
    const auto tf = ramp();
    const auto pieces = render::transfer_pieces(tf);
    ASSERT_EQ(pieces.pieces.size(), 3u);
    auto eval = [&](double v) {
        glm::dvec4 rgba = pieces.base;
        for (const auto& p : pieces.pieces)
            rgba += std::clamp((v - p.start) * p.inv_width + p.shift, 0.0, 1.0) * p.delta;
        return rgba;
    };
    for (double v : {-10.0, 0.0, 12.5, 50.0, 99.0, 99.99, 100.0, 100.5, 150.0, 200.0, 300.0}) {
        const auto want = render::evaluate_transfer_function(tf, v);
        const auto got = eval(v);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], 1e-9) << "value " << v << " channel " << c;
    }
}
