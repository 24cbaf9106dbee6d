// Scene format v1: defaults, every key's checks, and the shape of every message
// ("FILE:LINE:COL: /json/pointer: what is wrong").
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "render/scene_volume.h"
#include "scene/parse.h"

namespace volcast::scene {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* const kMinimal = R"({
  "volume": {"procedural": "sphere", "dims": [8, 8, 8]},
  "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]},
  "camera": {"eye": [0, -3, 0], "target": [0, 0, 0]},
  "output": {"path": "out.exr"}
})";

const fs::path kOrigin = "scenes/head.json";

// The minimal scene with `edit` applied, pretty-printed (so locations exist but are not asserted).
std::string scene_with(const std::function<void(json&)>& edit) {
    json scene = json::parse(kMinimal);
    edit(scene);
    return scene.dump(2);
}

// The message parse_scene throws for `text`, or "" when it is accepted.
std::string error_of(const std::string& text) {
    try {
        parse_scene(text, kOrigin);
    } catch (const InputError& error) {
        return error.what();
    }
    return "";
}

// Whether `message` starts with "scenes/head.json:LINE:COL: POINTER: ".
bool has_prefix(const std::string& message, const std::string& pointer) {
    const std::string file = kOrigin.string() + ":";
    if (message.rfind(file, 0) != 0) return false;
    std::size_t pos = file.size();
    for (int number = 0; number < 2; ++number) {  // "LINE:" then "COL:"
        std::size_t end = message.find_first_not_of("0123456789", pos);
        if (end == pos || end == std::string::npos || message[end] != ':') return false;
        pos = end + 1;
    }
    return message.compare(pos, pointer.size() + 3, " " + pointer + ": ") == 0;
}

// Asserts that the message starts with "scenes/head.json:LINE:COL: POINTER: " and contains `what`.
void expect_error(const std::string& text, const std::string& pointer, const std::string& what) {
    std::string message = error_of(text);
    EXPECT_TRUE(has_prefix(message, pointer)) << "pointer " << pointer << "\nmessage: " << message;
    EXPECT_NE(message.find(what), std::string::npos) << "expected: " << what << "\nmessage: " << message;
}

TEST(SceneParse, MinimalSceneTakesTheDefaults) {
    Scene scene = parse_scene(kMinimal, kOrigin);
    EXPECT_EQ(scene.version, 1);
    EXPECT_EQ(scene.source, kOrigin);
    EXPECT_TRUE(scene.volume.file.empty());
    EXPECT_EQ(scene.volume.procedural, "sphere");
    EXPECT_EQ(scene.volume.options.dims, (std::array<std::int64_t, 3>{8, 8, 8}));
    EXPECT_FALSE(scene.volume.options.spacing) << "absent options stay absent: the generator has the default";
    ASSERT_EQ(scene.transfer_function.points.size(), 2u);
    EXPECT_EQ(scene.transfer_function.points[1].rgb, glm::dvec3(1.0));
    EXPECT_EQ(scene.transfer_function.points[1].alpha, 1.0);
    EXPECT_EQ(scene.transfer_function.opacity_unit, 1.0);
    EXPECT_EQ(scene.camera.eye, glm::dvec3(0, -3, 0));
    EXPECT_EQ(scene.camera.up, glm::dvec3(0, 0, 1));
    EXPECT_EQ(scene.camera.projection, Projection::perspective);
    EXPECT_EQ(scene.camera.fov_y_degrees, 36.0);
    EXPECT_EQ(scene.render.mode, Mode::dvr);
    EXPECT_EQ(scene.render.width, 512u);
    EXPECT_EQ(scene.render.height, 512u);
    EXPECT_EQ(scene.render.step, 0.5);
    EXPECT_EQ(scene.render.background, glm::dvec4(0.0));
    EXPECT_FALSE(scene.render.early_termination.has_value());
    EXPECT_EQ(scene.output.path, fs::path("scenes/out.exr"));
    EXPECT_EQ(scene.output.format, ImageFormat::exr);
    EXPECT_EQ(scene.output.pixel_type, PixelType::half);
}

TEST(SceneParse, EveryKeyReachesTheScene) {
    Scene scene = parse_scene(R"({
      "version": 1,
      "volume": {"file": "data/ct.raw", "dims": [4, 5, 6], "type": "int16", "spacing": [0.5, 0.5, 2],
                 "endian": "big", "offset": 352},
      "transfer_function": {"points": [[-1000, 0, 0, 0, 0], [0, 2.5, 1, 0.5, 0.25], [0, 1, 1, 1, 1]],
                            "opacity_unit": 0.1},
      "camera": {"eye": [1, 2, 3], "target": [0, 0, 0], "up": [0, 1, 0], "projection": "orthographic",
                 "ortho_height": 4},
      "render": {"mode": "dvr", "width": 64, "height": 32.0, "step": 0.25, "background": [0.1, 0.2, 0.3, 1],
                 "early_termination": 0.01},
      "output": {"path": "/abs/frame.EXR", "pixel_type": "float"}
    })",
                              kOrigin);
    EXPECT_EQ(scene.volume.file, fs::path("scenes/data/ct.raw"));
    EXPECT_EQ(scene.volume.options.dims, (std::array<std::int64_t, 3>{4, 5, 6}));
    EXPECT_EQ(scene.volume.options.type, VoxelType::int16);
    EXPECT_EQ(scene.volume.options.spacing, glm::dvec3(0.5, 0.5, 2));
    EXPECT_EQ(scene.volume.options.endian, Endian::big);
    EXPECT_EQ(scene.volume.options.offset, 352u);
    ASSERT_EQ(scene.transfer_function.points.size(), 3u);  // equal values make a step
    EXPECT_EQ(scene.transfer_function.points[1].rgb, glm::dvec3(2.5, 1, 0.5));
    EXPECT_EQ(scene.transfer_function.points[1].alpha, 0.25);
    EXPECT_EQ(scene.transfer_function.opacity_unit, 0.1);
    EXPECT_EQ(scene.camera.up, glm::dvec3(0, 1, 0));
    EXPECT_EQ(scene.camera.projection, Projection::orthographic);
    EXPECT_EQ(scene.camera.ortho_height, 4.0);
    EXPECT_EQ(scene.render.width, 64u);
    EXPECT_EQ(scene.render.height, 32u);  // 32.0 is the integer 32
    EXPECT_EQ(scene.render.step, 0.25);
    EXPECT_EQ(scene.render.background, glm::dvec4(0.1, 0.2, 0.3, 1));
    ASSERT_TRUE(scene.render.early_termination.has_value());
    EXPECT_EQ(*scene.render.early_termination, 0.01);
    EXPECT_EQ(scene.output.path, fs::path("/abs/frame.EXR"));  // absolute paths stay
    EXPECT_EQ(scene.output.format, ImageFormat::exr);
    EXPECT_EQ(scene.output.pixel_type, PixelType::float32);
}

TEST(SceneParse, LightingOfDvrAndIso) {
    EXPECT_EQ(parse_scene(kMinimal, kOrigin).render.shading, Shading::none) << "dvr stays unlit unless asked";
    Scene lit = parse_scene(scene_with([](json& s) {
                                s["render"] = {{"shading", "phong"},
                                               {"phong", {{"ks", 0.5}, {"gradient_threshold", 0.25}}},
                                               {"light", {{"direction", {0, 0, -2}}, {"space", "world"}}}};
                            }),
                            kOrigin);
    EXPECT_EQ(lit.render.shading, Shading::phong);
    EXPECT_EQ(lit.render.phong.ks, 0.5);
    EXPECT_EQ(lit.render.phong.kd, 0.7);
    EXPECT_EQ(lit.render.phong.gradient_threshold, 0.25);
    ASSERT_TRUE(lit.render.light.has_value());
    EXPECT_EQ(lit.render.light->direction, glm::dvec3(0, 0, -1)) << "made unit length";
    EXPECT_EQ(lit.render.light->space, LightSpace::world);
    Scene iso = parse_scene(scene_with([](json& s) {
                                s["render"] = {{"mode", "iso"}, {"isosurfaces", {{{"value", 1}}}}};
                            }),
                            kOrigin);
    EXPECT_EQ(iso.render.shading, Shading::phong) << "iso surfaces are lit unless asked not to be";
    EXPECT_FALSE(iso.render.light.has_value());

    expect_error(scene_with([](json& s) {
                     s["render"] = {{"mode", "mip"}, {"shading", "phong"}};
                 }),
                 "/render/shading", "modes \"dvr\" and \"iso\" only");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"light", {{"direction", {1, 0, 0}}}}};
                 }),
                 "/render/light", "\"shading\": \"phong\" only");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"shading", "phong"}, {"light", {{"direction", {0, 0, 0}}}}};
                 }),
                 "/render/light/direction", "must not be zero");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"shading", "phong"}, {"light", json::object()}};
                 }),
                 "/render/light", "direction");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"shading", "phong"}, {"light", {{"direction", {1, 0, 0}}, {"space", "eye"}}}};
                 }),
                 "/render/light/space", "camera");
    expect_error(
        scene_with([](json& s) {
            s["render"] = {{"mode", "iso"}, {"isosurfaces", {{{"value", 1}}}}, {"phong", {{"gradient_threshold", 1}}}};
        }),
        "/render/phong/gradient_threshold", "dvr");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"shading", "phong"}, {"phong", {{"gradient_threshold", -1}}}};
                 }),
                 "/render/phong/gradient_threshold", "");
}

TEST(SceneParse, ClassificationOfDvr) {
    EXPECT_EQ(parse_scene(kMinimal, kOrigin).render.classification, Classification::post);
    Scene pre = parse_scene(scene_with([](json& s) {
                                s["render"] = {{"classification", "preintegrated"}, {"preintegration_resolution", 64}};
                            }),
                            kOrigin);
    EXPECT_EQ(pre.render.classification, Classification::preintegrated);
    EXPECT_EQ(pre.render.preintegration_resolution, 64u);
    EXPECT_FALSE(parse_scene(kMinimal, kOrigin).render.preintegration_resolution.has_value());
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"classification", "pre"}};
                 }),
                 "/render/classification", "preintegrated");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"preintegration_resolution", 64}};
                 }),
                 "/render/preintegration_resolution", "\"preintegrated\" only");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"classification", "preintegrated"}, {"preintegration_resolution", 4}};
                 }),
                 "/render/preintegration_resolution", "");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"mode", "mip"}, {"classification", "post"}};
                 }),
                 "/render/classification", "mode \"dvr\" only");
}

TEST(SceneParse, ToleranceInsteadOfAStep) {
    EXPECT_FALSE(parse_scene(kMinimal, kOrigin).render.tolerance.has_value());
    const auto number = parse_scene(scene_with([](json& s) { s["render"] = {{"tolerance", 0.002}}; }), kOrigin);
    ASSERT_TRUE(number.render.tolerance.has_value());
    EXPECT_EQ(number.render.tolerance->measure, Tolerance::Measure::rmse);
    EXPECT_EQ(number.render.tolerance->value, 0.002);
    const auto max = parse_scene(scene_with([](json& s) { s["render"] = {{"tolerance", {{"max", 0.01}}}}; }), kOrigin);
    EXPECT_EQ(max.render.tolerance->measure, Tolerance::Measure::max);
    EXPECT_EQ(max.render.tolerance->value, 0.01);
    const auto rmse = parse_scene(scene_with([](json& s) {
                                      s["render"] = {{"tolerance", {{"rmse", 1e-3}}}};
                                  }),
                                  kOrigin);
    EXPECT_EQ(rmse.render.tolerance->measure, Tolerance::Measure::rmse);
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"step", 0.5}, {"tolerance", 0.002}};
                 }),
                 "/render/tolerance", "not both");
    expect_error(scene_with([](json& s) { s["render"] = {{"tolerance", 0}}; }), "/render/tolerance", "[1e-6, 0.5]");
    expect_error(scene_with([](json& s) { s["render"] = {{"tolerance", 0.9}}; }), "/render/tolerance", "0.5");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"tolerance", "tight"}};
                 }),
                 "/render/tolerance", "expected a number");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"tolerance", {{"rmse", 1e-3}, {"max", 1e-2}}}};
                 }),
                 "/render/tolerance", "one of \"rmse\" or \"max\"");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"tolerance", {{"mean", 1e-3}}}};
                 }),
                 "/render/tolerance/mean", "mean");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"tolerance", 0.002}};
                     const json key = {{"frame", 0}, {"camera", s["camera"]}, {"step", 1.0}};
                     s["animation"] = {{"frames", 4}, {"keyframes", json::array({key})}};
                 }),
                 "/animation/keyframes/0/step", "render.tolerance");
}

TEST(SceneParse, CropAndClipPlanesInEveryMode) {
    Scene cut = parse_scene(scene_with([](json& s) {
                                s["render"] = {{"mode", "minip"},
                                               {"crop", {{"min", {-1, -2, -3}}, {"max", {1, 2, 3}}}},
                                               {"clip_planes", {{{"point", {0, 0, 1}}, {"normal", {0, 0, -5}}}}}};
                            }),
                            kOrigin);
    ASSERT_TRUE(cut.render.crop.has_value());
    EXPECT_EQ(cut.render.crop->min, glm::dvec3(-1, -2, -3));
    EXPECT_EQ(cut.render.crop->max, glm::dvec3(1, 2, 3));
    ASSERT_EQ(cut.render.clip_planes.size(), 1u);
    EXPECT_EQ(cut.render.clip_planes[0].point, glm::dvec3(0, 0, 1));
    EXPECT_EQ(cut.render.clip_planes[0].normal, glm::dvec3(0, 0, -1)) << "made unit length";
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"crop", {{"min", {0, 0, 0}}, {"max", {1, 0, 1}}}}};
                 }),
                 "/render/crop/max/1", "axis y");
    expect_error(scene_with([](json& s) { s["render"] = {{"crop", {{"min", {0, 0, 0}}}}}; }), "/render/crop", "max");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"clip_planes", {{{"point", {0, 0, 0}}, {"normal", {0, 0, 0}}}}}};
                 }),
                 "/render/clip_planes/0/normal", "must not be zero");
    json seven = json::array();
    for (int i = 0; i < 7; ++i) seven.push_back({{"point", {0, 0, 0}}, {"normal", {1, 0, 0}}});
    expect_error(scene_with([&](json& s) {
                     s["render"] = {{"clip_planes", seven}};
                 }),
                 "/render/clip_planes", "at most 6");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"crop", {{"min", {-1e16, 0, 0}}, {"max", {1, 1, 1}}}}};
                 }),
                 "/render/crop/min/0", "within");
}

TEST(SceneParse, ReconstructionOfDvrAndAverage) {
    EXPECT_EQ(parse_scene(kMinimal, kOrigin).render.reconstruction, Reconstruction::fast);
    EXPECT_EQ(parse_scene(scene_with([](json& s) {
                              s["render"] = {{"mode", "average"}, {"reconstruction", "exact"}};
                          }),
                          kOrigin)
                  .render.reconstruction,
              Reconstruction::exact);
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"mode", "mip"}, {"reconstruction", "exact"}};
                 }),
                 "/render/reconstruction", "always exact");
    expect_error(scene_with([](json& s) {
                     s["render"] = {{"reconstruction", "cubic"}};
                 }),
                 "/render/reconstruction", "exact");
}

TEST(SceneParse, TwoDimensionalTransferFunctions) {
    auto with_shapes = [](json shapes, json render = json::object()) {
        return scene_with([&](json& s) {
            s["transfer_function"] = {{"shapes", shapes}, {"opacity_unit", 2}};
            if (!render.empty()) s["render"] = render;
        });
    };
    const json box = {{"value", {0.2, 0.8}}, {"gradient", {0.1, 5}}, {"color", {1, 0.5, 0}}, {"alpha", 0.4}};
    const json gaussian = {{"kind", "gaussian"}, {"value", {0.5, 0.1}}, {"gradient", {0, 0.2}}};
    Scene scene = parse_scene(with_shapes({box, gaussian}), kOrigin);
    const auto& shapes = scene.transfer_function.shapes;
    ASSERT_EQ(shapes.size(), 2u);
    EXPECT_TRUE(scene.transfer_function.points.empty());
    EXPECT_EQ(shapes[0].kind, ShapeKind::box);
    EXPECT_EQ(shapes[0].value, glm::dvec2(0.2, 0.8));
    EXPECT_EQ(shapes[0].gradient, glm::dvec2(0.1, 5));
    EXPECT_EQ(shapes[0].rgb, glm::dvec3(1, 0.5, 0));
    EXPECT_EQ(shapes[0].alpha, 0.4);
    EXPECT_EQ(shapes[1].kind, ShapeKind::gaussian);
    EXPECT_EQ(shapes[1].alpha, 1.0);
    EXPECT_EQ(scene.transfer_function.opacity_unit, 2.0);

    // json::array: braces around one json are that json itself for clang (CWG 1467), an array for gcc.
    expect_error(scene_with([&](json& s) { s["transfer_function"]["shapes"] = json::array({box}); }),
                 "/transfer_function/points", "not both");
    expect_error(scene_with([](json& s) { s["transfer_function"] = json::object(); }), "/transfer_function", "shapes");
    expect_error(with_shapes(json::array()), "/transfer_function/shapes", "1 to 8");
    expect_error(with_shapes({{{"value", {0.8, 0.2}}, {"gradient", {0, 1}}}}), "/transfer_function/shapes/0/value",
                 "lo <= hi");
    expect_error(with_shapes({{{"kind", "gaussian"}, {"value", {0.5, 0}}, {"gradient", {0, 1}}}}),
                 "/transfer_function/shapes/0/value/1", "sigma");
    expect_error(with_shapes({{{"kind", "cone"}, {"value", {0, 1}}, {"gradient", {0, 1}}}}),
                 "/transfer_function/shapes/0/kind", "gaussian");
    expect_error(with_shapes(json::array({box}), {{"mode", "mip"}}), "/transfer_function/shapes", "mode \"dvr\" only");
    expect_error(with_shapes(json::array({box}), {{"classification", "preintegrated"}}), "/transfer_function/shapes",
                 "post-classified");

    Scene picture = parse_scene(
        scene_with([](json& s) {
            s["transfer_function"] = {{"image", "tf/2d.png"}, {"value_range", {0, 255}}, {"gradient_range", {0, 40}}};
        }),
        kOrigin);
    ASSERT_TRUE(picture.transfer_function.image.has_value());
    EXPECT_EQ(picture.transfer_function.image->file, fs::path("scenes/tf/2d.png")) << "beside the scene";
    EXPECT_EQ(picture.transfer_function.image->value_range, glm::dvec2(0, 255));
    EXPECT_EQ(picture.transfer_function.image->gradient_range, glm::dvec2(0, 40));
    EXPECT_TRUE(picture.transfer_function.image->pixels.empty()) << "the parser reads no images";
    expect_error(scene_with([](json& s) {
                     s["transfer_function"] = {{"image", "a.png"}, {"value_range", {0, 1}}};
                 }),
                 "/transfer_function", "gradient_range");
    expect_error(scene_with([](json& s) {
                     s["transfer_function"] = {{"image", "a.png"}, {"value_range", {1, 1}}, {"gradient_range", {0, 1}}};
                 }),
                 "/transfer_function/value_range", "lo < hi");
    expect_error(
        scene_with([](json& s) {
            s["transfer_function"] = {{"image", "a.png"}, {"value_range", {0, 1}}, {"gradient_range", {-1, 1}}};
        }),
        "/transfer_function/gradient_range/0", "");
    expect_error(scene_with([](json& s) {
                     s["transfer_function"]["value_range"] = {0, 1};
                 }),
                 "/transfer_function/value_range", "\"image\" transfer function only");
    expect_error(scene_with([](json& s) {
                     s["transfer_function"] = {{"image", "a.png"}, {"value_range", {0, 1}}, {"gradient_range", {0, 1}}};
                     s["render"] = {{"mode", "average"}};
                 }),
                 "/transfer_function/image", "mode \"dvr\" only");
}

TEST(SceneParse, ColourAndOpacityApartMergeExactly) {
    // Colour steps at 100; opacity ramps 50 -> 150: merged, a point at 50, two at 100 (the step), one
    // at 150, each channel linear between them as both curves are.
    Scene s = parse_scene(scene_with([](json& j) {
                              j["transfer_function"] = {
                                  {"color", {{0, 1, 0, 0}, {100, 1, 0, 0}, {100, 0, 0, 1}, {200, 0, 1, 1}}},
                                  {"opacity", {{50, 0}, {150, 1}}}};
                          }),
                          kOrigin);
    const auto& p = s.transfer_function.points;
    ASSERT_EQ(p.size(), 6u);
    EXPECT_EQ(p[0].value, 0);
    EXPECT_EQ(p[0].alpha, 0);
    EXPECT_EQ(p[1].value, 50);
    EXPECT_EQ(p[1].rgb, glm::dvec3(1, 0, 0));
    EXPECT_EQ(p[2].value, 100);
    EXPECT_EQ(p[2].rgb, glm::dvec3(1, 0, 0));
    EXPECT_EQ(p[3].value, 100);
    EXPECT_EQ(p[3].rgb, glm::dvec3(0, 0, 1));
    EXPECT_DOUBLE_EQ(p[3].alpha, 0.5);
    EXPECT_EQ(p[4].value, 150);
    EXPECT_DOUBLE_EQ(p[4].rgb.g, 0.5);
    EXPECT_EQ(p[4].alpha, 1);
    EXPECT_EQ(p[5].value, 200);
    // A colormap over a window, opaque by default; level/width is the same window.
    Scene map = parse_scene(scene_with([](json& j) {
                                j["transfer_function"] = {{"colormap", "viridis"}, {"window", {-100, 300}}};
                            }),
                            kOrigin);
    ASSERT_EQ(map.transfer_function.points.size(), 9u);
    EXPECT_EQ(map.transfer_function.points.front().value, -100);
    EXPECT_EQ(map.transfer_function.points.back().value, 300);
    EXPECT_NEAR(map.transfer_function.points.back().rgb.r, 0.9848, 1e-3) << "viridis' yellow, decoded to linear";
    EXPECT_EQ(map.transfer_function.points.front().alpha, 1);
    Scene level = parse_scene(
        scene_with([](json& j) {
            j["transfer_function"] = {{"colormap", "viridis"}, {"window", {{"level", 100}, {"width", 400}}}};
        }),
        kOrigin);
    EXPECT_EQ(level.transfer_function.points.front().value, -100);
    EXPECT_EQ(level.transfer_function.points.back().value, 300);
    expect_error(scene_with([](json& j) {
                     j["transfer_function"] = {{"colormap", "jet"}, {"window", {0, 1}}};
                 }),
                 "/transfer_function/colormap", "viridis");
    expect_error(scene_with([](json& j) {
                     j["transfer_function"] = {{"colormap", "gray"}};
                 }),
                 "/transfer_function", "window");
    expect_error(scene_with([](json& j) {
                     j["transfer_function"] = {{"colormap", "gray"}, {"window", {1, 1}}};
                 }),
                 "/transfer_function/window", "lo < hi");
    expect_error(scene_with([](json& j) {
                     j["transfer_function"]["opacity"] = {{0, 1}};
                 }),
                 "/transfer_function/points", "apart");
    expect_error(scene_with([](json& j) {
                     j["transfer_function"] = {{"color", {{1, 0, 0, 0}, {0, 1, 1, 1}}}};
                 }),
                 "/transfer_function/color/1", "non-decreasing");
    expect_error(scene_with([](json& j) {
                     j["transfer_function"] = {{"color", {{0, 0, 0, 0}}}, {"opacity", {{0, 1.5}}}};
                 }),
                 "/transfer_function/opacity/0/1", "");
}

TEST(SceneParse, UnknownKeyIsReportedAtTheKeyWithAHint) {
    const std::string text =
        "{\n"
        "  \"volume\": {\"procedural\": \"sphere\", \"dims\": [8, 8, 8],\n"
        "             \"spcing\": [1, 1, 1]},\n"
        "  \"transfer_function\": {\"points\": [[0, 0, 0, 0, 0]]},\n"
        "  \"camera\": {\"eye\": [0, -3, 0], \"target\": [0, 0, 0]},\n"
        "  \"output\": {\"path\": \"out.exr\"}\n"
        "}";
    EXPECT_EQ(error_of(text),
              "scenes/head.json:3:14: /volume/spcing: unknown key \"spcing\" (did you mean \"spacing\"?)");
}

TEST(SceneParse, UnknownKeyWithoutACloseMatchListsTheKnownKeys) {
    expect_error(scene_with([](json& s) { s["output"]["colour_space"] = "srgb"; }), "/output/colour_space",
                 "unknown key \"colour_space\"; known keys here: \"path\", \"pixel_type\", \"compression\"");
    expect_error(scene_with([](json& s) { s["camara"] = json::object(); }), "/camara",
                 "unknown key \"camara\" (did you mean \"camera\"?)");
}

TEST(SceneParse, MissingKeyIsReportedAtTheEnclosingObject) {
    const std::string text =
        "{\n"
        "  \"volume\": {\"procedural\": \"sphere\", \"dims\": [8, 8, 8]},\n"
        "  \"transfer_function\": {\"points\": [[0, 0, 0, 0, 0]]},\n"
        "  \"camera\": {\"eye\": [0, -3, 0]},\n"
        "  \"output\": {\"path\": \"out.exr\"}\n"
        "}";
    EXPECT_EQ(error_of(text), "scenes/head.json:4:13: /camera: missing required key \"target\"");
    EXPECT_EQ(error_of(R"({"volume": {"procedural": "sphere", "dims": [8, 8, 8]}})"),
              "scenes/head.json:1:1: /: missing required key \"transfer_function\"");
}

TEST(SceneParse, WrongTypesAreReportedAtTheValue) {
    expect_error(scene_with([](json& s) { s["volume"]["dims"] = "8"; }), "/volume/dims",
                 "expected an array of 3 integers, got the string \"8\"");
    expect_error(scene_with([](json& s) {
                     s["volume"]["dims"] = {8, 8};
                 }),
                 "/volume/dims", "expected an array of 3 integers, got 2 elements");
    expect_error(scene_with([](json& s) { s["volume"]["dims"][1] = 1.5; }), "/volume/dims/1",
                 "expected an integer, got the number 1.5");
    expect_error(scene_with([](json& s) { s["camera"]["eye"][2] = true; }), "/camera/eye/2",
                 "expected a number, got true");
    expect_error(scene_with([](json& s) { s["camera"] = json::array(); }), "/camera",
                 "expected an object, got an array");
    expect_error(scene_with([](json& s) { s["output"]["path"] = 3; }), "/output/path", "expected a string");
    expect_error("[1, 2]", "/", "a scene must be a JSON object, got an array");
}

TEST(SceneParse, Version) {
    EXPECT_EQ(error_of(scene_with([](json& s) { s["version"] = 1; })), "");
    expect_error(scene_with([](json& s) { s["version"] = 2; }), "/version",
                 "unsupported scene version 2; only version 1 is known");
    expect_error(scene_with([](json& s) { s["version"] = "1"; }), "/version",
                 "unsupported scene version (the string \"1\"); only version 1 is known");
    // A newer file's new keys are explained by its version, not reported as unknown.
    expect_error(scene_with([](json& s) {
                     s["version"] = 2;
                     s["lights"] = json::array();
                 }),
                 "/version", "only version 1 is known");
}

TEST(SceneParse, VolumeNeedsExactlyOneSource) {
    expect_error(scene_with([](json& s) { s["volume"]["file"] = "a.raw"; }), "/volume/procedural",
                 "give either \"file\" or \"procedural\", not both");
    expect_error(scene_with([](json& s) {
                     s["volume"] = {{"dims", {1, 1, 1}}};
                 }),
                 "/volume", "missing required key \"file\" or \"procedural\"");
}

TEST(SceneParse, VolumeOptionsAreCheckedAsWritten) {
    auto raw = [](json& s) { s["volume"] = {{"file", "ct.raw"}, {"dims", {2, 2, 2}}, {"type", "uint8"}}; };
    Scene scene = parse_scene(scene_with(raw), kOrigin);
    EXPECT_FALSE(scene.volume.options.endian) << "the raw loader has the defaults";
    EXPECT_FALSE(scene.volume.options.offset);
    EXPECT_EQ(parse_scene(scene_with([](json& s) {
                              s["volume"] = {{"file", "Brain.NII.GZ"}};
                          }),
                          kOrigin)
                  .volume.file,
              fs::path("scenes/Brain.NII.GZ"));

    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["type"] = "unit8"; }), "/volume/type",
                 "unknown voxel type \"unit8\" (did you mean \"uint8\"?); expected one of \"uint8\", \"int8\"");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["dims"][2] = 0; }), "/volume/dims/2",
                 "dims must be >= 1 (got 0)");
    expect_error(scene_with([&](json& s) {
                     raw(s), s["volume"]["spacing"] = {1, -1, 1};
                 }),
                 "/volume/spacing/1", "spacing must be in [1e-9, 1000000000] (got -1)");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["endian"] = "middle"; }), "/volume/endian",
                 "unknown byte order \"middle\"");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["offset"] = -4; }), "/volume/offset",
                 "must be an integer in [0, ");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["file"] = ""; }), "/volume/file", "must not be empty");

    // What every source takes: a region of voxels and a downsampling factor.
    Scene reduced = parse_scene(scene_with([&](json& s) {
                                    raw(s), s["volume"]["region"] = {{0, 1, 0}, {2, 2, 1}};
                                    s["volume"]["downsample"] = 2;
                                }),
                                kOrigin);
    ASSERT_TRUE(reduced.volume.options.region);
    EXPECT_EQ(reduced.volume.options.region->begin, (std::array<std::int64_t, 3>{0, 1, 0}));
    EXPECT_EQ(reduced.volume.options.region->end, (std::array<std::int64_t, 3>{2, 2, 1}));
    EXPECT_EQ(reduced.volume.options.downsample, 2);
    expect_error(scene_with([&](json& s) {
                     raw(s), s["volume"]["region"] = {{0, 0, 0}, {2, 0, 2}};
                 }),
                 "/volume/region/1/1", "the region's end must be past its begin on every axis (got 0 .. 0");
    expect_error(scene_with([&](json& s) {
                     raw(s), s["volume"]["region"] = {{0, 0, -1}, {2, 2, 2}};
                 }),
                 "/volume/region/0/2", "must be an integer in [0, ");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["region"] = {0, 0, 0, 2, 2, 2}; }), "/volume/region",
                 "corners [[x0, y0, z0], [x1, y1, z1]]");
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["downsample"] = 0; }), "/volume/downsample",
                 "must be an integer in [1, 64]");
    EXPECT_EQ(parse_scene(scene_with([&](json& s) { raw(s), s["volume"]["nan"] = -1.5; }), kOrigin).volume.options.nan,
              -1.5);
    const auto kept = parse_scene(scene_with([&](json& s) { raw(s), s["volume"]["nan"] = "transparent"; }), kOrigin);
    EXPECT_TRUE(keeps_nan(kept.volume.options.nan));
    EXPECT_FALSE(keeps_nan(std::optional<double>(0.0)));
    expect_error(scene_with([&](json& s) { raw(s), s["volume"]["nan"] = "clear"; }), "/volume/nan",
                 R"(expected a number (what NaN voxels become, data units) or "transparent", got "clear")");
}

// Which options a source takes is the volume registry's to judge; the message still points into the scene.
std::string load_error_of(const std::string& text) {
    try {
        render::load_scene_volume(parse_scene(text, kOrigin));
    } catch (const InputError& error) {
        return error.what();
    }
    return "";
}

void expect_load_error(const std::string& text, const std::string& pointer, const std::string& what) {
    const std::string message = load_error_of(text);
    EXPECT_TRUE(has_prefix(message, pointer)) << "pointer " << pointer << "\nmessage: " << message;
    EXPECT_NE(message.find(what), std::string::npos) << "expected: " << what << "\nmessage: " << message;
}

TEST(VolumeSources, EachSourceJudgesItsOptionsAtTheirPlaceInTheScene) {
    expect_load_error(scene_with([](json& s) { s["volume"]["procedural"] = "spheres"; }), "/volume/procedural",
                      "unknown procedural volume \"spheres\" (did you mean \"sphere\"?)");
    expect_load_error(scene_with([](json& s) { s["volume"]["type"] = "uint8"; }), "/volume/type",
                      "\"type\" is not allowed here: it applies to raw files");
    expect_load_error(scene_with([](json& s) { s["volume"].erase("dims"); }), "/volume",
                      "missing required key \"dims\"");
    // Raw is taken for a raw layout or a .raw name, then needs both dims and type.
    expect_load_error(scene_with([](json& s) {
                          s["volume"] = {{"file", "ct.raw"}, {"dims", {2, 2, 2}}};
                      }),
                      "/volume", "missing required key \"type\" (a raw file needs its voxel type)");
    expect_load_error(scene_with([](json& s) {
                          s["volume"] = {{"file", "ct.raw"}};
                      }),
                      "/volume", "missing required key \"dims\" (a raw file needs its dims)");
    expect_load_error(scene_with([](json& s) {
                          s["volume"] = {{"file", "b.nii"}, {"spacing", {1, 1, 1}}};
                      }),
                      "/volume/spacing", "dims, type and spacing come from the NIfTI header");
    expect_load_error(scene_with([](json& s) { s["volume"]["nan"] = 0; }), "/volume/nan",
                      "\"nan\" is not allowed here: it applies to raw files");
    // Every source takes a region, and holds it to its dims once they are known.
    expect_load_error(scene_with([](json& s) {
                          s["volume"]["region"] = {{0, 0, 0}, {9, 8, 8}};
                      }),
                      "/volume/region", "region [[0, 0, 0], [9, 8, 8]] reaches past the volume's dims 8x8x8");
    // The location is the scene's own: file, line and column of the key.
    const std::string message = load_error_of(
        "{\"volume\": {\"file\": \"b.nii\",\n \"spacing\": [1, 1, 1]},"
        "\"transfer_function\": {\"points\": [[0, 0, 0, 0, 0]]},"
        "\"camera\": {\"eye\": [0, -3, 0], \"target\": [0, 0, 0]},"
        "\"output\": {\"path\": \"out.exr\"}}");
    EXPECT_NE(message.find("scenes/head.json:2:2: /volume/spacing"), std::string::npos) << message;
}

TEST(SceneParse, PathsResolveAgainstTheSceneFolder) {
    Scene nested = parse_scene(scene_with([](json& s) {
                                   s["volume"] = {{"file", "../data/v.nii"}};
                                   s["output"]["path"] = "renders/f.png";
                               }),
                               "/work/scenes/a.json");
    EXPECT_EQ(nested.volume.file, fs::path("/work/data/v.nii"));
    EXPECT_EQ(nested.output.path, fs::path("/work/scenes/renders/f.png"));
    Scene bare = parse_scene(scene_with([](json& s) { s["volume"] = {{"file", "v.nii"}}; }), "a.json");
    EXPECT_EQ(bare.volume.file, fs::path("v.nii"));
    Scene absolute = parse_scene(scene_with([](json& s) { s["volume"] = {{"file", "/data/v.nii"}}; }), kOrigin);
    EXPECT_EQ(absolute.volume.file, fs::path("/data/v.nii"));
}

TEST(SceneParse, TransferFunctionChecks) {
    const std::string text =
        "{\n"
        "  \"volume\": {\"procedural\": \"blobs\", \"dims\": [8, 8, 8]},\n"
        "  \"transfer_function\": {\"points\": [\n"
        "    [0.0, 0, 0, 0, 0],\n"
        "    [0.5, 1, 0, 0, 0.1],\n"
        "    [0.9, 1, 1, 0, 0.5],\n"
        "    [0.8, 1, 1, 1, 1]]},\n"
        "  \"camera\": {\"eye\": [0, -3, 0], \"target\": [0, 0, 0]},\n"
        "  \"output\": {\"path\": \"out.exr\"}\n"
        "}";
    EXPECT_EQ(error_of(text),
              "scenes/head.json:7:5: /transfer_function/points/3: values must be non-decreasing (0.8 after 0.9)");

    expect_error(scene_with([](json& s) {
                     s["transfer_function"]["points"][1] = {1, 1, 1, 1};
                 }),
                 "/transfer_function/points/1", "expected an array of 5 numbers [value, r, g, b, a], got 4 elements");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"][1][2] = -0.5; }),
                 "/transfer_function/points/1/2", "green must be in [0, 1000000] (got -0.5)");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"][1][4] = 1.5; }),
                 "/transfer_function/points/1/4", "alpha must be in [0, 1] (got 1.5)");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"] = json::array(); }),
                 "/transfer_function/points", "needs at least one control point");
    expect_error(scene_with([](json& s) { s["transfer_function"]["opacity_unit"] = 0; }),
                 "/transfer_function/opacity_unit", "must be > 0 (got 0)");
    Scene rgb_above_one = parse_scene(scene_with([](json& s) { s["transfer_function"]["points"][1][1] = 7; }), kOrigin);
    EXPECT_EQ(rgb_above_one.transfer_function.points[1].rgb.r, 7.0);
}

TEST(SceneParse, CameraChecks) {
    expect_error(scene_with([](json& s) {
                     s["camera"]["target"] = {0, -3, 0};
                 }),
                 "/camera/target", "target equals eye");
    expect_error(scene_with([](json& s) {
                     s["camera"]["up"] = {0, 2, 0};
                 }),
                 "/camera/up", "up is parallel to the view direction");
    expect_error(scene_with([](json& s) {
                     s["camera"]["up"] = {0, 0, 0};
                 }),
                 "/camera/up", "up must not be the zero vector");
    // Default up parallel to the view: reported at the camera, since the key is absent.
    expect_error(scene_with([](json& s) {
                     s["camera"]["eye"] = {0, 0, 5};
                 }),
                 "/camera", "up is parallel to the view direction");
    expect_error(scene_with([](json& s) { s["camera"]["fov_y"] = 180; }), "/camera/fov_y",
                 "fov_y must be in (0, 180) degrees (got 180)");
    expect_error(scene_with([](json& s) { s["camera"]["ortho_height"] = 2; }), "/camera/ortho_height",
                 "\"ortho_height\" is not allowed here: it applies to orthographic cameras");
    expect_error(scene_with([](json& s) { s["camera"]["projection"] = "orthographic"; }), "/camera",
                 "missing required key \"ortho_height\"");
    expect_error(scene_with([](json& s) {
                     s["camera"]["projection"] = "orthographic";
                     s["camera"]["ortho_height"] = 2;
                     s["camera"]["fov_y"] = 30;
                 }),
                 "/camera/fov_y", "it applies to perspective cameras");
    expect_error(scene_with([](json& s) { s["camera"]["projection"] = "orthgraphic"; }), "/camera/projection",
                 "(did you mean \"orthographic\"?)");
}

TEST(SceneParse, RenderChecks) {
    expect_error(scene_with([](json& s) { s["render"]["width"] = 0; }), "/render/width",
                 "must be an integer in [1, 16384] (got 0)");
    expect_error(scene_with([](json& s) { s["render"]["height"] = 16385; }), "/render/height", "got 16385");
    expect_error(scene_with([](json& s) { s["render"]["width"] = 100.5; }), "/render/width", "expected an integer");
    expect_error(scene_with([](json& s) { s["render"]["step"] = 0; }), "/render/step", "must be > 0");
    expect_error(scene_with([](json& s) { s["render"]["step"] = 1e4; }), "/render/step", "step must be <= 1000");
    expect_error(scene_with([](json& s) {
                     s["render"]["background"] = {0, 0, 0};
                 }),
                 "/render/background", "expected an array of 4 numbers");
    expect_error(scene_with([](json& s) {
                     s["render"]["background"] = {0, 0, 0, 1.5};
                 }),
                 "/render/background/3", "alpha must be in [0, 1]");
    expect_error(scene_with([](json& s) {
                     s["render"]["background"] = {2e6, 0, 0, 1};
                 }),
                 "/render/background/0", "channel must be in [0, 65504] (got 2000000)");
    expect_error(scene_with([](json& s) { s["render"]["early_termination"] = 1; }), "/render/early_termination",
                 "must be in [0, 1)");
    expect_error(scene_with([](json& s) { s["render"]["mode"] = "volume"; }), "/render/mode",
                 "unknown render mode \"volume\"");
    Scene mip = parse_scene(scene_with([](json& s) { s["render"]["mode"] = "mip"; }), kOrigin);
    EXPECT_EQ(mip.render.mode, Mode::mip);
    Scene ranged = parse_scene(scene_with([](json& s) {
                                   s["render"]["mode"] = "average";
                                   s["render"]["value_range"] = {-5, 7.5};
                               }),
                               kOrigin);
    ASSERT_TRUE(ranged.render.value_range.has_value());
    EXPECT_EQ(ranged.render.value_range->x, -5.0);
    EXPECT_EQ(ranged.render.value_range->y, 7.5);
    expect_error(scene_with([](json& s) {
                     s["render"]["value_range"] = {0, 1};
                 }),
                 "/render/value_range", "applies to mode \"average\" only");
    Scene off = parse_scene(scene_with([](json& s) { s["render"]["early_termination"] = 0; }), kOrigin);
    ASSERT_TRUE(off.render.early_termination.has_value());
    EXPECT_EQ(*off.render.early_termination, 0.0);
}

TEST(SceneParse, AdaptiveSteps) {
    EXPECT_FALSE(parse_scene(scene_with([](json&) {}), kOrigin).render.adaptive_steps.has_value());
    for (const bool value : {true, false}) {
        Scene scene = parse_scene(scene_with([&](json& s) { s["render"]["adaptive_steps"] = value; }), kOrigin);
        ASSERT_TRUE(scene.render.adaptive_steps.has_value());
        EXPECT_EQ(*scene.render.adaptive_steps, value);
    }
    expect_error(scene_with([](json& s) { s["render"]["adaptive_steps"] = 1; }), "/render/adaptive_steps",
                 "expected true or false");
    expect_error(scene_with([](json& s) {
                     s["render"]["mode"] = "mip";
                     s["render"]["adaptive_steps"] = true;
                 }),
                 "/render/adaptive_steps", "applies to mode \"dvr\" only");
    expect_error(scene_with([](json& s) {
                     s["render"]["classification"] = "preintegrated";
                     s["render"]["adaptive_steps"] = true;
                 }),
                 "/render/adaptive_steps", "a pre-integrated table holds one step length");
    // Off is what a pre-integrated march does anyway.
    EXPECT_FALSE(*parse_scene(scene_with([](json& s) {
                                  s["render"]["classification"] = "preintegrated";
                                  s["render"]["adaptive_steps"] = false;
                              }),
                              kOrigin)
                      .render.adaptive_steps);
}

TEST(SceneParse, OutputChecks) {
    Scene png = parse_scene(scene_with([](json& s) { s["output"]["path"] = "f_####.PNG"; }), kOrigin);
    EXPECT_EQ(png.output.format, ImageFormat::png);
    expect_error(scene_with([](json& s) { s["output"]["path"] = "f.tiff"; }), "/output/path",
                 "unsupported image extension \".tiff\"; use .exr or .png");
    expect_error(scene_with([](json& s) { s["output"]["path"] = "noextension"; }), "/output/path",
                 "unsupported image extension");
    expect_error(scene_with([](json& s) {
                     s["output"]["path"] = "f.png";
                     s["output"]["pixel_type"] = "half";
                 }),
                 "/output/pixel_type", "unknown PNG pixel type \"half\"; expected one of");
    Scene wide = parse_scene(scene_with([](json& s) {
                                 s["output"]["path"] = "f.png";
                                 s["output"]["pixel_type"] = "uint16";
                             }),
                             kOrigin);
    EXPECT_EQ(wide.output.pixel_type, PixelType::uint16);
    expect_error(scene_with([](json& s) { s["output"]["pixel_type"] = "float32"; }), "/output/pixel_type",
                 "unknown pixel type \"float32\" (did you mean \"float\"?)");
    expect_error(scene_with([](json& s) { s["output"].erase("path"); }), "/output", "missing required key \"path\"");
}

TEST(SceneParse, ExrCompression) {
    EXPECT_EQ(parse_scene(scene_with([](json&) {}), kOrigin).output.compression, ExrCompression::zip);
    EXPECT_EQ(parse_scene(scene_with([](json& s) { s["output"]["compression"] = "none"; }), kOrigin).output.compression,
              ExrCompression::none);
    EXPECT_EQ(parse_scene(scene_with([](json& s) { s["output"]["compression"] = "piz"; }), kOrigin).output.compression,
              ExrCompression::piz);
    expect_error(scene_with([](json& s) { s["output"]["compression"] = "dwaa"; }), "/output/compression",
                 "unknown EXR compression \"dwaa\"; expected one of");
    expect_error(scene_with([](json& s) {
                     s["output"]["path"] = "f.png";
                     s["output"]["compression"] = "none";
                 }),
                 "/output/compression", "applies to EXR output only");
}

TEST(SceneParse, ValuesTheFloatRendererCannotHoldAreRejected) {
    // Transfer function: data values within 1e30, radiance within 1e6.
    EXPECT_EQ(error_of(scene_with([](json& s) {
                  s["transfer_function"]["points"] = {{-1e30, 0, 0, 0, 0}, {1e30, 1e6, 1e6, 1e6, 1}};
              })),
              "");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"][1][0] = 2e30; }),
                 "/transfer_function/points/1/0", "value must be in [-1e30, 1e30] (got 2e30)");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"][0][0] = -1e300; }),
                 "/transfer_function/points/0/0", "value must be in [-1e30, 1e30] (got -1e300)");
    expect_error(scene_with([](json& s) { s["transfer_function"]["points"][1][1] = 2e6; }),
                 "/transfer_function/points/1/1", "red must be in [0, 1000000] (got 2000000)");
    // Background: the largest finite half float.
    EXPECT_EQ(error_of(scene_with([](json& s) { s["render"]["background"] = {65504, 65504, 65504, 1}; })), "");
    expect_error(scene_with([](json& s) {
                     s["render"]["background"] = {0, 65505, 0, 1};
                 }),
                 "/render/background/1", "channel must be in [0, 65504] (got 65505)");
    // Camera coordinates within 1e15.
    EXPECT_EQ(error_of(scene_with([](json& s) {
                  s["camera"]["eye"] = {1e15, -1e15, 0};
                  s["camera"]["target"] = {-1e15, 1e15, 1e15};
                  s["camera"]["up"] = {0, 0, 1e15};
              })),
              "");
    expect_error(scene_with([](json& s) { s["camera"]["eye"][0] = 2e15; }), "/camera/eye/0",
                 "eye component must be in [-1e15, 1e15] (got 2e15)");
    expect_error(scene_with([](json& s) { s["camera"]["target"][2] = -1e300; }), "/camera/target/2",
                 "target component must be in [-1e15, 1e15] (got -1e300)");
    expect_error(scene_with([](json& s) {
                     s["camera"]["up"] = {0, 0, 1e300};
                 }),
                 "/camera/up/2", "up component must be in [-1e15, 1e15] (got 1e300)");
    expect_error(scene_with([](json& s) {
                     s["camera"]["up"] = {0, 0, 1e-300};
                 }),
                 "/camera/up", "up is too short to normalize");
    auto ortho = [](double height) {
        return scene_with([height](json& s) {
            s["camera"]["projection"] = "orthographic";
            s["camera"]["ortho_height"] = height;
        });
    };
    EXPECT_EQ(error_of(ortho(1e15)), "");
    expect_error(ortho(2e15), "/camera/ortho_height", "ortho_height must be <= 1e15 (got 2e15)");
    // Spacing in [1e-9, 1e9], for procedural and raw volumes alike.
    EXPECT_EQ(error_of(scene_with([](json& s) { s["volume"]["spacing"] = {1e-9, 1e9, 1}; })), "");
    expect_error(scene_with([](json& s) {
                     s["volume"]["spacing"] = {1, 1e-10, 1};
                 }),
                 "/volume/spacing/1", "spacing must be in [1e-9, 1000000000] (got 1e-10)");
    expect_error(
        scene_with([](json& s) {
            s["volume"] = {{"file", "v.raw"}, {"dims", {2, 2, 2}}, {"type", "uint8"}, {"spacing", {1, 1, 2e9}}};
        }),
        "/volume/spacing/2", "spacing must be in [1e-9, 1000000000] (got 2000000000)");
    // A number that underflows is zero, so a tiny spacing is a range error, not a JSON one.
    std::string tiny = scene_with([](json& s) { s["volume"]["spacing"] = {1, 1, 12345}; });
    tiny.replace(tiny.find("12345"), 5, "0." + std::string(400, '0') + "1e10");
    expect_error(tiny, "/volume/spacing/2", "spacing must be in [1e-9, 1000000000] (got 0)");
    // Step keeps (0, 1000]; value_range, in data units, is bounded like transfer function values.
    EXPECT_EQ(error_of(scene_with([](json& s) { s["render"]["step"] = 1000; })), "");
    expect_error(scene_with([](json& s) {
                     s["render"]["mode"] = "average";
                     s["render"]["value_range"] = {-1e31, 0};
                 }),
                 "/render/value_range/0", "lo must be in [-1e30, 1e30] (got -1e31)");
}

TEST(SceneParse, LongNamesAreCutInMessagesAndGetNoHint) {
    // A megabyte-long key: no did-you-mean (whose edit distance would cost length squared), and the key is
    // echoed once, cut, in the pointer and in the message.
    const std::string key = "spacing" + std::string(1'000'000, 'g');
    std::string message = error_of(scene_with([&](json& s) { s["volume"][key] = 1; }));
    const std::string shown = key.substr(0, 60) + "...";
    EXPECT_TRUE(has_prefix(message, "/volume/" + key.substr(0, 59) + "...")) << message;
    EXPECT_NE(message.find("unknown key \"" + shown + "\"; known keys here: "), std::string::npos) << message;
    EXPECT_LT(message.size(), 400u);
    // Just over the hint limit: even a name one letter from a key gets the list instead.
    std::string near_miss(65, 'x');
    message = error_of(scene_with([&](json& s) { s["volume"][near_miss] = 1; }));
    EXPECT_EQ(message.find("did you mean"), std::string::npos) << message;
    // Enum values the same way.
    message = error_of(scene_with([](json& s) { s["render"]["mode"] = "mip" + std::string(1'000'000, 'p'); }));
    EXPECT_TRUE(has_prefix(message, "/render/mode")) << message.substr(0, 300);
    EXPECT_NE(message.find("unknown render mode \"mip" + std::string(57, 'p') + "...\"; expected one of \"dvr\""),
              std::string::npos)
        << message;
    EXPECT_LT(message.size(), 400u);
    message = error_of(scene_with([](json& s) { s["output"]["path"] = "f." + std::string(1'000'000, 'x'); }));
    EXPECT_NE(message.find("unsupported image extension \"." + std::string(59, 'x') + "...\""), std::string::npos);
    EXPECT_LT(message.size(), 400u);
}

TEST(SceneParse, NulInAPathIsRejected) {
    // C APIs end a path at NUL: "nul\u0000.exr" would write a file named "nul".
    std::string text = scene_with([](json& s) { s["output"]["path"] = "nul@.exr"; });
    text.replace(text.find('@'), 1, "\\u0000");
    std::string message = error_of(text);
    EXPECT_EQ(message.rfind("scenes/head.json:", 0), 0u) << message;
    EXPECT_NE(message.find("malformed JSON: NUL character (\\u0000) in a string"), std::string::npos) << message;
}

TEST(SceneParse, AVeryLongSingleLineSceneParses) {
    // About 2 MB on one line: 40000 transfer function points. Locating every value must stay linear in the
    // line's length (it once rescanned the line for each value: 21 s for 320 KB).
    json scene = json::parse(kMinimal);
    json points = json::array();
    for (int i = 0; i < 40'000; ++i) {
        points.push_back({i * 0.001234567, 0.1234567, 0.2345678, 0.3456789, 0.4567891});
    }
    scene["transfer_function"]["points"] = points;
    std::string text = scene.dump();
    ASSERT_GT(text.size(), 2'000'000u);
    ASSERT_EQ(text.find('\n'), std::string::npos);
    Scene parsed = parse_scene(text, kOrigin);
    EXPECT_EQ(parsed.transfer_function.points.size(), 40'000u);
    // An error at the far end of the line names its exact column.
    std::string last = "0.4567891]]";
    std::size_t at = text.rfind(last);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, last.size(), "1.5]]");
    EXPECT_EQ(error_of(text), "scenes/head.json:1:" + std::to_string(at + 1) +
                                  ": /transfer_function/points/39999/4: alpha must be in [0, 1] (got 1.5)");
}

TEST(SceneParse, LoadSceneReadsOnlyRegularFilesOfBoundedSize) {
    fs::path folder = fs::temp_directory_path() / ("volcast_scene_limits_" + std::to_string(::getpid()));
    fs::create_directories(folder);
    auto load_error = [](const fs::path& file) -> std::string {
        try {
            load_scene(file);
        } catch (const InputError& error) {
            return error.what();
        }
        return "";
    };

    // Devices, FIFOs and directories are refused before anything is read (/dev/zero never ends, a FIFO
    // blocks until someone writes).
    if (fs::exists("/dev/zero")) {
        EXPECT_EQ(load_error("/dev/zero"),
                  "/dev/zero: is not a regular file (a FIFO, device or socket), not a scene file");
    }
    fs::path fifo = folder / "fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_EQ(load_error(fifo), fifo.string() + ": is not a regular file (a FIFO, device or socket), not a scene file");
    EXPECT_EQ(load_error(folder), folder.string() + ": is a directory, not a scene file");

    // The size is checked before reading: a sparse file just over 16 MiB.
    fs::path big = folder / "big.json";
    std::ofstream(big).put(' ');
    fs::resize_file(big, (16u << 20) + 1);
    EXPECT_EQ(load_error(big),
              big.string() + ": scene file is 16777217 bytes, more than the limit of 16777216 bytes (16 MiB)");
    // Exactly 16 MiB is read (and fails as JSON, since it is all NUL bytes after the space).
    fs::resize_file(big, 16u << 20);
    EXPECT_NE(load_error(big).find("malformed JSON"), std::string::npos);

    // A file that delivers fewer bytes than its size says (sysfs files claim a page) is a short read.
    const fs::path sysfs = "/sys/devices/system/cpu/online";
    std::error_code ec;
    if (fs::is_regular_file(sysfs, ec) && fs::file_size(sysfs, ec) == 4096) {
        std::string message = load_error(sysfs);
        EXPECT_EQ(message.rfind(sysfs.string() + ": cannot read the scene file (read ", 0), 0u) << message;
        EXPECT_NE(message.find(" of 4096 bytes)"), std::string::npos) << message;
    }
    fs::remove_all(folder);
}

TEST(SceneParse, MalformedJsonAndDuplicateKeysNameTheFile) {
    EXPECT_EQ(
        error_of("{\n  \"volume\": {,}\n}"),
        "scenes/head.json:2:14: malformed JSON: unexpected ',', expected a key in double quotes (byte offset 15)");
    std::string duplicate = error_of("{\"output\": {\"path\": \"a.exr\", \"path\": \"b.exr\"}}");
    EXPECT_NE(duplicate.find("scenes/head.json:1:30: malformed JSON: duplicate key \"path\""), std::string::npos)
        << duplicate;
}

TEST(SceneParse, CanonicalJsonIgnoresFormattingAndKeyOrder) {
    Scene a = parse_scene(kMinimal, kOrigin);
    Scene b = parse_scene(json::parse(kMinimal).dump(), "elsewhere/b.json");
    EXPECT_EQ(a.canonical_json, b.canonical_json);
    EXPECT_EQ(a.canonical_json.find('\n'), std::string::npos);
    EXPECT_LT(a.canonical_json.find("\"camera\""), a.canonical_json.find("\"volume\""));  // keys sorted
    Scene c = parse_scene(scene_with([](json& s) { s["render"]["width"] = 64; }), kOrigin);
    EXPECT_NE(a.canonical_json, c.canonical_json);
}

TEST(SceneParse, LoadSceneReadsAFileAndNamesItInErrors) {
    fs::path folder = fs::temp_directory_path() / ("volcast_scene_test_" + std::to_string(::getpid()));
    fs::create_directories(folder);
    fs::path file = folder / "s.json";
    {
        std::ofstream out(file);
        out << scene_with([](json& s) { s["volume"] = {{"file", "v.nii"}}; });
    }
    Scene scene = load_scene(file);
    EXPECT_EQ(scene.source, file);
    EXPECT_EQ(scene.volume.file, folder / "v.nii");

    {
        std::ofstream out(file);
        out << "{\"volume\": 1}";
    }
    try {
        load_scene(file);
        ADD_FAILURE() << "a number is not a volume";
    } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()), file.string() + ":1:12: /volume: expected an object, got the number 1");
    }

    fs::path missing = folder / "missing.json";
    try {
        load_scene(missing);
        ADD_FAILURE() << "a missing file must fail";
    } catch (const InputError& error) {
        EXPECT_NE(std::string(error.what()).find(missing.string()), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find("not found"), std::string::npos) << error.what();
    }
    EXPECT_THROW(load_scene(folder), InputError);  // a directory
    fs::remove_all(folder);
}

TEST(SceneParse, AnOrbitAxisOfAnyFiniteSizeIsItsDirection) {
    auto orbit_axis = [](const json& axis) {
        const Scene s = parse_scene(scene_with([&](json& j) {
                                        j["animation"] = {{"frames", 4}, {"orbit", {{"axis", axis}}}};
                                        j["output"]["path"] = "out/f_%d.exr";
                                    }),
                                    kOrigin);
        return s.animation->orbit->axis;
    };
    const glm::dvec3 unit = glm::normalize(glm::dvec3(1, 1, 1));
    for (const double scale : {1.0, 1e200, 1e-200, 1e308}) {
        const glm::dvec3 axis = orbit_axis({scale, scale, scale});
        EXPECT_NEAR(axis.x, unit.x, 1e-15) << scale;
        EXPECT_NEAR(axis.y, unit.y, 1e-15) << scale;
        EXPECT_NEAR(axis.z, unit.z, 1e-15) << scale;
    }
    EXPECT_NE(error_of(scene_with([](json& j) {
                  j["animation"] = {{"frames", 4}, {"orbit", {{"axis", {0, 0, 0}}}}};
                  j["output"]["path"] = "out/f_%d.exr";
              })).find("/animation/orbit/axis"),
              std::string::npos);
}

}  // namespace
}  // namespace volcast::scene
