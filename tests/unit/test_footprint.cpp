// box_footprint (render/march_params.h): the pixels outside it must see no box, and it should be no larger
// than the box's own pixels by more than its margin. Held against the contract's rays in double precision,
// for random cameras of both projections.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/geometric.hpp>

#include "render/march_params.h"

using namespace volcast;
using render::box_footprint;
using render::PixelRect;

namespace {

// Whether the contract's ray through pixel (px, py) meets the box [lo, hi] in front of the eye (its plane,
// for orthographic rays).
bool ray_meets_box(const scene::Camera& camera, std::uint32_t w, std::uint32_t h, std::uint32_t px, std::uint32_t py,
                   glm::dvec3 lo, glm::dvec3 hi) {
    const render::CameraBasis b = render::camera_basis(camera, w, h);
    const double u = (2.0 * (px + 0.5) / w - 1.0) * b.u_scale, v = (1.0 - 2.0 * (py + 0.5) / h) * b.v_scale;
    glm::dvec3 origin = camera.eye, dir = b.forward;
    if (camera.projection == scene::Projection::perspective)
        dir = glm::normalize(b.forward + u * b.right + v * b.true_up);
    else
        origin += u * b.right + v * b.true_up;
    double t0 = 0.0, t1 = HUGE_VAL;
    for (int a = 0; a < 3; ++a) {
        if (dir[a] == 0.0) {
            if (origin[a] < lo[a] || origin[a] > hi[a]) return false;
            continue;
        }
        const double ta = (lo[a] - origin[a]) / dir[a], tb = (hi[a] - origin[a]) / dir[a];
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
    }
    return t0 < t1;
}

scene::Camera camera_at(glm::dvec3 eye, glm::dvec3 target, bool perspective) {
    scene::Camera c;
    c.eye = eye;
    c.target = target;
    c.fov_y_degrees = 35.0;
    c.projection = perspective ? scene::Projection::perspective : scene::Projection::orthographic;
    c.ortho_height = 60.0;
    return c;
}

TEST(BoxFootprint, HoldsEveryPixelThatSeesTheBoxAndLittleMore) {
    const glm::dvec3 lo{-20.0, -15.0, -10.0}, hi{20.0, 15.0, 10.0};
    const std::uint32_t w = 72, h = 50;
    std::mt19937 rng(12);
    std::uniform_real_distribution<double> around(-1.0, 1.0);
    int within = 0, seen = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const bool perspective = trial % 3 != 0;
        glm::dvec3 eye{around(rng), around(rng), around(rng)};
        eye = glm::normalize(eye) * (60.0 + 100.0 * std::abs(around(rng)));
        const glm::dvec3 target{30.0 * around(rng), 30.0 * around(rng), 30.0 * around(rng)};
        const scene::Camera c = camera_at(eye, target, perspective);
        const PixelRect r = box_footprint(c, w, h, lo, hi);
        std::uint32_t x0 = w, y0 = h, x1 = 0, y1 = 0;
        for (std::uint32_t y = 0; y < h; ++y)
            for (std::uint32_t x = 0; x < w; ++x) {
                if (!ray_meets_box(c, w, h, x, y, lo, hi)) continue;
                ASSERT_TRUE(x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
                    << "trial " << trial << ": pixel (" << x << ", " << y << ") sees the box outside [" << r.x0 << ", "
                    << r.x1 << ") x [" << r.y0 << ", " << r.y1 << ")";
                x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1), y1 = std::max(y1, y + 1);
            }
        if (x1 == 0) continue;  // the box is off the image: the rectangle may hold only its margin
        ++seen;
        // Cut by the image's edge, the box's visible pixels may span less than its whole projection.
        if (r.x0 == 0 || r.y0 == 0 || r.x1 == w || r.y1 == h) continue;
        ++within;
        // At most the margin of two pixels on each side, plus on each side the pixel the corners'
        // rounding out adds and one whose centre misses the hull's vertex.
        EXPECT_LE(r.x1 - r.x0, x1 - x0 + 8) << "trial " << trial;
        EXPECT_LE(r.y1 - r.y0, y1 - y0 + 8) << "trial " << trial;
    }
    EXPECT_GT(seen, 100);
    EXPECT_GT(within, 50);  // and many lie wholly within the image
}

TEST(BoxFootprint, EmptyBehindTheEyeAndOffTheImageWholeAroundTheEye) {
    const glm::dvec3 lo{-1.0}, hi{1.0};
    EXPECT_TRUE(box_footprint(camera_at({0, -10, 0}, {0, -20, 0}, true), 64, 64, lo, hi).empty());
    EXPECT_TRUE(box_footprint(camera_at({-5, -10, 0}, {30, -10, 0}, true), 64, 64, lo, hi).empty());
    EXPECT_TRUE(box_footprint(camera_at({0, -10, 0}, {0, -20, 0}, false), 64, 64, lo, hi).empty());
    const PixelRect inside = box_footprint(camera_at({0.5, 0, 0}, {3, 1, 0}, true), 64, 48, lo, hi);
    EXPECT_EQ(inside.x0, 0u);
    EXPECT_EQ(inside.y0, 0u);
    EXPECT_EQ(inside.x1, 64u);
    EXPECT_EQ(inside.y1, 48u);
}

TEST(BoxFootprint, GroupsCoverTheRectangleOnEachPassGrid) {
    const PixelRect r{13, 9, 40, 31};
    // The whole frame in groups of 8: pixels 13..39 are groups 1..4.
    const render::GroupRect g = render::groups_covering(r, {1, 0, 64, 48}, 8);
    EXPECT_EQ(g.x0, 1u);
    EXPECT_EQ(g.x1, 5u);
    EXPECT_EQ(g.y0, 1u);
    EXPECT_EQ(g.y1, 4u);
    // The probe's grid, pixel 8 g + 4: pixels 13..39 hold grid pixels 2..4 (20, 28, 36), 9..30 hold 1..3.
    const render::GroupRect probe = render::groups_covering(r, {8, 4, 8, 6}, 2);
    EXPECT_EQ(probe.x0, 1u);
    EXPECT_EQ(probe.x1, 3u);
    EXPECT_EQ(probe.y0, 0u);
    EXPECT_EQ(probe.y1, 2u);
    EXPECT_EQ(render::groups_covering({}, {1, 0, 64, 48}, 8).x1, 0u);
}

}  // namespace
