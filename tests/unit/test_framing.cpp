// Automatic framing, named views and transfer-function presets: geometry checked against the contract's
// camera model, presets against their published points, and the scene keys' checks.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "core/error.h"
#include "scene/framing.h"
#include "scene/parse.h"
#include "scene/presets.h"

namespace volcast::scene {
namespace {

// Where corner p lands in the image of `camera`, in units of the image's half width and half height
// (inside: both in [-1, 1]), by the contract's basis; and its depth along the view.
struct Projected {
    double u = 0, v = 0, depth = 0;
};
Projected project(const Camera& c, glm::dvec3 p, double aspect) {
    const glm::dvec3 forward = glm::normalize(c.target - c.eye);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, c.up));
    const glm::dvec3 up = glm::cross(right, forward);
    const glm::dvec3 d = p - c.eye;
    const double depth = glm::dot(d, forward);
    if (c.projection == Projection::perspective) {
        const double t = std::tan(c.fov_y_degrees * std::numbers::pi / 360.0);
        return {glm::dot(d, right) / (depth * t * aspect), glm::dot(d, up) / (depth * t), depth};
    }
    return {glm::dot(d, right) / (0.5 * c.ortho_height * aspect), glm::dot(d, up) / (0.5 * c.ortho_height), depth};
}

// The largest |u| or |v| over the box's corners: 1 - margin when the box is fitted tightly.
double widest_corner(const Camera& c, const Box& box, double aspect) {
    double most = 0.0;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 p{(k & 1) ? box.max.x : box.min.x, (k & 2) ? box.max.y : box.min.y,
                           (k & 4) ? box.max.z : box.min.z};
        const Projected q = project(c, p, aspect);
        EXPECT_GT(q.depth, 0.0) << "every corner in front of the eye";
        most = std::max({most, std::abs(q.u), std::abs(q.v)});
    }
    return most;
}

TEST(Framing, EveryViewFitsTheBoxTightlyInBothProjectionsAndAspects) {
    const Box box{{-90.5, -108.5, -90.5}, {90.5, 108.5, 90.5}};
    for (const Projection projection : {Projection::perspective, Projection::orthographic})
        for (const double aspect : {1.0, 2.0, 0.5})
            for (int v = 0; v <= int(View::iso); ++v) {
                Camera request;
                request.projection = projection;
                request.frame = AutoFrame{View(v), 0.05, false};
                const Camera c = frame_camera(request, box, aspect);
                SCOPED_TRACE(std::string(to_string(View(v))) + " " + to_string(projection) + " aspect " +
                             std::to_string(aspect));
                EXPECT_NEAR(widest_corner(c, box, aspect), 0.95, 1e-9) << "inside, touching the margin";
                EXPECT_EQ(c.target, glm::dvec3(0.0));
                const glm::dvec3 toward = glm::normalize(c.eye - c.target);
                EXPECT_NEAR(glm::dot(toward, view_direction(View(v)).toward_eye), 1.0, 1e-12);
            }
}

TEST(Framing, NamedViewsLookFromTheirAnatomicalSides) {
    EXPECT_EQ(view_direction(View::front).toward_eye, glm::dvec3(0, 1, 0));  // anterior is +y
    EXPECT_EQ(view_direction(View::left).toward_eye, glm::dvec3(-1, 0, 0));  // the subject's left, -x
    EXPECT_EQ(view_direction(View::right).toward_eye, glm::dvec3(1, 0, 0));
    EXPECT_EQ(view_direction(View::top).toward_eye, glm::dvec3(0, 0, 1));
    EXPECT_EQ(view_direction(View::top).up, glm::dvec3(0, 1, 0)) << "seen from above, the face at the top";
    EXPECT_EQ(view_direction(View::bottom).toward_eye, glm::dvec3(0, 0, -1));
    EXPECT_EQ(view_named("iso"), View::iso);
    EXPECT_FALSE(view_named("sideways"));
}

TEST(Framing, AGivenDirectionAndUpAreKeptAndAnOffCentreBoxIsCentred) {
    const Box box{{10, 20, 30}, {14, 22, 40}};
    Camera request;
    request.eye = {5, -5, 1};
    request.target = {0, 0, 0};
    request.up = {0, 0, 1};
    request.fov_y_degrees = 20;
    request.frame = AutoFrame{std::nullopt, 0.1, true};
    const Camera c = frame_camera(request, box, 1.5);
    EXPECT_EQ(c.target, glm::dvec3(12, 21, 35));
    EXPECT_NEAR(glm::dot(glm::normalize(c.eye - c.target), glm::normalize(request.eye - request.target)), 1.0, 1e-12);
    EXPECT_EQ(c.up, request.up);
    EXPECT_NEAR(widest_corner(c, box, 1.5), 0.9, 1e-9);
}

std::string parse_error(const std::string& camera) {
    const std::string text = R"({"volume": {"procedural": "sphere", "dims": [8, 8, 8]},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}, "camera": )" +
                             camera + R"(, "output": {"path": "out.exr"}})";
    try {
        (void)parse_scene(text, "s.json");
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(Framing, SceneKeysAreCheckedWithReasons) {
    EXPECT_EQ(parse_error(R"({"frame": "auto"})"), "");
    EXPECT_EQ(parse_error(R"({"frame": "auto", "view": "left", "projection": "orthographic", "margin": 0.2})"), "");
    EXPECT_EQ(parse_error(R"({"frame": "auto", "eye": [1, 2, 3], "target": [0, 0, 0]})"), "");
    EXPECT_NE(parse_error(R"({"frame": "manual"})").find("frame must be \"auto\""), std::string::npos);
    EXPECT_NE(parse_error(R"({"frame": "auto", "view": "lft"})").find("did you mean \"left\""), std::string::npos);
    EXPECT_NE(parse_error(R"({"frame": "auto", "view": "left", "eye": [1, 0, 0]})").find("\"view\" sets the direction"),
              std::string::npos);
    EXPECT_NE(parse_error(R"({"frame": "auto", "eye": [1, 0, 0]})").find("missing required key \"target\""),
              std::string::npos);
    EXPECT_NE(
        parse_error(R"({"frame": "auto", "projection": "orthographic", "ortho_height": 3})").find("fits the height"),
        std::string::npos);
    EXPECT_NE(parse_error(R"({"frame": "auto", "view": "top", "up": [0, 0, 2]})").find("parallel"), std::string::npos);
    EXPECT_NE(parse_error(R"({"frame": "auto", "margin": 0.5})").find("margin"), std::string::npos);
    EXPECT_NE(parse_error(R"({"eye": [0, -3, 0], "target": [0, 0, 0], "view": "left"})").find("applies to \"frame\""),
              std::string::npos);
}

TEST(Presets, HounsfieldPresetsKeepTheirValuesAndOthersStretchOntoTheVolume) {
    const Preset* bone = preset_named("ct-bone");
    ASSERT_NE(bone, nullptr);
    const TransferFunction ct = preset_transfer_function(*bone, -1024, 3071, 0.5);
    ASSERT_FALSE(ct.points.empty());
    EXPECT_EQ(ct.points[1].value, -16.4458) << "HU as published, whatever the volume's range";
    EXPECT_EQ(ct.opacity_unit, 0.5) << "the published opacities are per smallest voxel spacing";
    EXPECT_NEAR(ct.points[2].alpha, 0.715686, 1e-12);
    // sRGB 0.905882 decoded to linear radiance.
    EXPECT_NEAR(ct.points[2].rgb.r, std::pow((0.905882 + 0.055) / 1.055, 2.4), 1e-12);

    const Preset* mr = preset_named("mr-default");
    ASSERT_NE(mr, nullptr);
    const TransferFunction a = preset_transfer_function(*mr, 0, 255, 1);
    const TransferFunction b = preset_transfer_function(*mr, 100, 610, 1);  // twice as wide, shifted
    ASSERT_EQ(a.points.size(), b.points.size());
    for (std::size_t i = 0; i < a.points.size(); ++i) {
        EXPECT_NEAR(b.points[i].value, 100 + 2 * a.points[i].value, 1e-9);
        EXPECT_EQ(b.points[i].alpha, a.points[i].alpha);
    }
    EXPECT_NEAR(preset_isovalue(*mr, 100, 610), 180, 1e-9);
    EXPECT_EQ(preset_isovalue(*bone, 0, 1), 300) << "HU isovalue kept";
    for (const Preset& p : presets()) {
        const TransferFunction tf = preset_transfer_function(p, 0, 100, 1);  // constant or not, points increase
        for (std::size_t i = 1; i < tf.points.size(); ++i) EXPECT_LE(tf.points[i - 1].value, tf.points[i].value);
        const TransferFunction flat = preset_transfer_function(p, 7, 7, 1);
        for (std::size_t i = 1; i < flat.points.size(); ++i) EXPECT_LE(flat.points[i - 1].value, flat.points[i].value);
    }
}

TEST(Presets, SceneKeyResolvesWithTheVolumeAndKeepsAGivenOpacityUnit) {
    const std::string base = R"({"volume": {"procedural": "sphere", "dims": [8, 8, 8]}, "camera": {"frame": "auto"},
      "output": {"path": "out.exr"}, "transfer_function": )";
    Scene s = parse_scene(base + R"({"preset": "mr-angio", "opacity_unit": 3}})", "s.json");
    ASSERT_TRUE(s.transfer_function.preset);
    EXPECT_TRUE(s.transfer_function.points.empty()) << "filled once the volume's range is known";
    resolve_preset(s.transfer_function, 0, 255, 0.25);
    EXPECT_FALSE(s.transfer_function.points.empty());
    EXPECT_EQ(s.transfer_function.opacity_unit, 3.0);
    auto error = [&](const std::string& tf) {
        try {
            (void)parse_scene(base + tf + "}", "s.json");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(error(R"({"preset": "ct-bnoe"})").find("did you mean \"ct-bone\""), std::string::npos);
    EXPECT_NE(error(R"({"preset": "ct-bone", "points": [[0, 0, 0, 0, 0]]})").find("a preset is the whole"),
              std::string::npos);
}

TEST(Overrides, UnsetRemovesAKeyAndAMissingKeyNamesTheUnset) {
    const std::string text = R"({"volume": {"procedural": "sphere", "dims": [8, 8, 8]},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]},
      "camera": {"eye": [0, -3, 0], "target": [0, 0, 0]}, "render": {"width": 64}, "output": {"path": "out.exr"}})";
    const Override unset_width[] = {parse_unset("render.width")};
    EXPECT_EQ(parse_scene(text, "s.json", unset_width).render.width, 512u) << "back to the default";
    const Override unset_eye[] = {parse_unset("camera.eye")};
    try {
        (void)parse_scene(text, "s.json", unset_eye);
        FAIL() << "the camera needs an eye";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("--unset camera.eye: /camera: missing required key \"eye\"", 0), 0u)
            << e.what();
    }
    const Override unset_missing[] = {parse_unset("render.height")};
    EXPECT_THROW((void)parse_scene(text, "s.json", unset_missing), InputError);
    EXPECT_THROW((void)parse_unset("render.width=3"), InputError);
    // An element appended past an array's end makes the array's length wrong: the message names the --set.
    const Override appended[] = {parse_override("camera.eye.3=1")};
    try {
        (void)parse_scene(text, "s.json", appended);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("--set camera.eye.3=1: /camera/eye: expected an array of 3", 0), 0u)
            << e.what();
    }
    // A malformed value's place is its column, after the override, not glued onto the value.
    const Override malformed[] = {parse_override(R"(render.background=[1, 2)")};
    try {
        (void)parse_scene(text, "s.json", malformed);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(
            std::string(e.what()).rfind("--set render.background=[1, 2: the value is not valid JSON (at column 6): "
                                        "unexpected end of input",
                                        0),
            0u)
            << e.what();
    }
}

}  // namespace
}  // namespace volcast::scene
