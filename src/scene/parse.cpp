// Scene format v1 (docs/scene-format.md) in three steps: parse (JsonDocument) -> validate -> fill Scene.
// Validation and filling happen in one pass over a small reader layer: ObjectReader knows the keys an
// object may have, reports unknown ones with a did-you-mean hint, and checks at the end that every key
// present was consumed; Node's typed getters return values or throw with the value's location.
#include "scene/parse.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "core/frame_pattern.h"
#include "core/suggest.h"
#include "scene/framing.h"
#include "scene/json_document.h"
#include "scene/json_reader.h"
#include "scene/presets.h"
#include "scene/transfer_curves.h"

namespace volcast::scene {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace reader;

// ---------------------------------------------------------------------------------------------------------
// Schema v1

// Adding a mode ("mip", "iso") is one line here plus its enum value in scene.h.
constexpr std::array<Named<Aov>, 4> kAovs{
    {{"Z", Aov::depth}, {"N", Aov::normal}, {"value", Aov::value}, {"T", Aov::transmittance}}};
constexpr std::array<Named<Mode>, 5> kModes{
    {{"dvr", Mode::dvr}, {"mip", Mode::mip}, {"minip", Mode::minip}, {"average", Mode::average}, {"iso", Mode::iso}}};
constexpr std::array<Named<Shading>, 2> kShadings{{{"none", Shading::none}, {"phong", Shading::phong}}};
constexpr std::array<Named<LightSpace>, 2> kLightSpaces{{{"camera", LightSpace::camera}, {"world", LightSpace::world}}};
constexpr std::array<Named<Classification>, 2> kClassifications{
    {{"post", Classification::post}, {"preintegrated", Classification::preintegrated}}};
constexpr std::array<Named<Reconstruction>, 2> kReconstructions{
    {{"fast", Reconstruction::fast}, {"exact", Reconstruction::exact}}};
constexpr std::array<Named<ShapeKind>, 2> kShapeKinds{{{"box", ShapeKind::box}, {"gaussian", ShapeKind::gaussian}}};
constexpr std::size_t kMaxShapes = 8;  // VC_MAX_SHAPES in glsl/shared/layout.h
constexpr std::size_t kMaxIsosurfaces = 8;
constexpr std::size_t kMaxClipPlanes =
    6;  // VC_MAX_CLIP_PLANES in glsl/shared/layout.h  // VC_MAX_ISOSURFACES in glsl/shared/layout.h

constexpr std::array<Named<VoxelType>, 8> kVoxelTypes{{{to_string(VoxelType::uint8), VoxelType::uint8},
                                                       {to_string(VoxelType::int8), VoxelType::int8},
                                                       {to_string(VoxelType::uint16), VoxelType::uint16},
                                                       {to_string(VoxelType::int16), VoxelType::int16},
                                                       {to_string(VoxelType::uint32), VoxelType::uint32},
                                                       {to_string(VoxelType::int32), VoxelType::int32},
                                                       {to_string(VoxelType::float32), VoxelType::float32},
                                                       {to_string(VoxelType::float64), VoxelType::float64}}};

constexpr std::array<Named<Endian>, 2> kEndians{{{"little", Endian::little}, {"big", Endian::big}}};

constexpr std::array<Named<Projection>, 2> kProjections{
    {{"perspective", Projection::perspective}, {"orthographic", Projection::orthographic}}};

constexpr std::array<Named<PixelType>, 2> kPixelTypes{{{"half", PixelType::half}, {"float", PixelType::float32}}};
constexpr std::array<Named<PixelType>, 2> kPngPixelTypes{{{"uint8", PixelType::uint8}, {"uint16", PixelType::uint16}}};
constexpr std::array<Named<ExrCompression>, 5> kExrCompressions{{{"none", ExrCompression::none},
                                                                 {"rle", ExrCompression::rle},
                                                                 {"zips", ExrCompression::zips},
                                                                 {"zip", ExrCompression::zip},
                                                                 {"piz", ExrCompression::piz}}};

// The image sizes we accept; bounds the framebuffer a typo can ask for (16384^2 RGBA float is 4 GiB).
constexpr std::int64_t kMaxImageSize = 16384;
// A step of more than a thousand voxels skips whole volumes; it is a typo, not a setting.
constexpr double kMaxStep = 1e3;
constexpr std::int64_t kMaxFrames = 1000000;
constexpr std::array<Named<Placement>, 2> kPlacements{{{"file", Placement::file}, {"centred", Placement::centred}}};
constexpr std::array<Named<View>, 7> kViews{{{"front", View::front},
                                             {"back", View::back},
                                             {"left", View::left},
                                             {"right", View::right},
                                             {"top", View::top},
                                             {"bottom", View::bottom},
                                             {"iso", View::iso}}};

constexpr std::array<Named<Interpolation>, 3> kInterpolations{
    {{"smooth", Interpolation::smooth}, {"linear", Interpolation::linear}, {"orbit", Interpolation::orbit}}};

// Bounds that keep what the float32 renderer computes finite (float32 reaches 3.4e38). Every value the
// parser accepts must survive the conversion; beyond these a scene is a typo, not a setting.
// Data values (transfer function points, value_range): the renderer maps values to transfer function
// entries in float32, so they stay eight orders of magnitude below its overflow.
constexpr double kMaxDataValue = 1e30;
// Emitted radiance of a transfer function point: ample for HDR work, far from float32 overflow.
constexpr double kMaxRadiance = 1e6;
// Background radiance: 65504 is the largest finite half float, the default EXR pixel type; above it a
// pixel that shows only the background would be written as infinity.
constexpr double kMaxBackground = 65504;
// Camera coordinates and lengths (eye, target, up, ortho_height): the basis squares them (dot products
// for normalize), and 3 * (2e15)^2 = 1.2e31 stays far below float overflow.
constexpr double kMaxCoordinate = 1e15;
// Voxel spacing, in world units: volume extents and the step (step * smallest spacing) stay well inside
// float32's range and precision at both ends.
constexpr double kMinSpacing = 1e-9;
constexpr double kMaxSpacing = 1e9;

// Scene files are a few kilobytes; a transfer function of a hundred thousand points is under 16 MiB. The
// cap bounds what a wrong path (a volume given as the scene, say) makes us read and parse.
constexpr std::uintmax_t kMaxSceneBytes = 16u << 20;

fs::path resolve(const fs::path& base, const std::string& name) {
    fs::path path(name);
    // Normalized so messages and printed output paths read "out/head.exr", not "scenes/../out/head.exr".
    return (path.is_absolute() ? path : base / path).lexically_normal();
}

std::array<std::int64_t, 3> read_dims(const Node& node) {
    node.array(3, "integers");
    std::array<std::int64_t, 3> dims{};
    for (std::size_t i = 0; i < 3; ++i) {
        Node element = node.element(i);
        dims[i] = element.integer();
        if (dims[i] < 1) element.fail("dims must be >= 1 (got " + std::to_string(dims[i]) + ")");
    }
    return dims;
}

// [[x0, y0, z0], [x1, y1, z1]]: voxel indices, the begin inclusive, the end exclusive and past it.
VoxelRegion read_region(const Node& node) {
    node.array(2, "corners [[x0, y0, z0], [x1, y1, z1]] (voxel indices, the end exclusive)");
    VoxelRegion region;
    for (std::size_t c = 0; c < 2; ++c) {
        Node corner = node.element(c);
        corner.array(3, "integers");
        for (std::size_t a = 0; a < 3; ++a)
            (c == 0 ? region.begin : region.end)[a] = corner.element(a).integer_in(0, std::int64_t(1) << 40);
    }
    for (std::size_t a = 0; a < 3; ++a) {
        if (region.end[a] <= region.begin[a])
            node.element(1).element(a).fail("the region's end must be past its begin on every axis (got " +
                                            std::to_string(region.begin[a]) + " .. " + std::to_string(region.end[a]) +
                                            "; the end is exclusive)");
    }
    return region;
}

glm::dvec3 read_spacing(const Node& node) {
    node.array(3, "numbers");
    glm::dvec3 spacing;
    for (int i = 0; i < 3; ++i) spacing[i] = node.element(i).number_in(kMinSpacing, kMaxSpacing, "spacing");
    return spacing;
}

// A direction given as 3 numbers, made unit length. Scaled by its largest component first: [1e200, 1e200,
// 1e200] must not square to infinity, nor [1e-200, 0, 0] to zero, on the way to unit length.
glm::dvec3 unit_vector(const Node& node, const char* what) {
    const glm::dvec3 v = node.vec3();
    const double largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(largest > 0.0)) node.fail(std::string(what) + " must not be zero");
    return glm::normalize(v / largest);
}

void check_version(const Node& root) {
    // Checked before unknown keys: a newer file's new keys are better explained by its version.
    if (!root.value().is_object() || !root.value().contains("version")) return;
    Node version(root.document(), "/version", root.value().at("version"));
    const json& value = version.value();
    bool is_one = value.is_number() && !value.is_boolean() && value.get<double>() == 1.0;
    if (!is_one) {
        version.fail("unsupported scene version " + (value.is_number() ? value.dump() : "(" + describe(value) + ")") +
                     "; only version 1 is known");
    }
}

// The volume's source and options as written: which options a file's format or a generator takes is
// the volume room's to judge (render/scene_volume.cpp maps its refusals back to these keys).
VolumeSpec read_volume(ObjectReader volume, const fs::path& base) {
    VolumeSpec spec;
    auto file = volume.optional("file");
    auto procedural = volume.optional("procedural");
    if (file && procedural) {
        procedural->fail_at_key("give either \"file\" or \"procedural\", not both");
    }
    if (!file && !procedural) volume.fail("missing required key \"file\" or \"procedural\" (exactly one)");
    if (procedural) spec.procedural = procedural->nonempty_string();
    if (file) spec.file = resolve(base, file->nonempty_string());

    VolumeOptions& options = spec.options;
    if (auto dims = volume.optional("dims")) options.dims = read_dims(*dims);
    if (auto type = volume.optional("type")) options.type = choice(*type, kVoxelTypes, "voxel type");
    if (auto spacing = volume.optional("spacing")) options.spacing = read_spacing(*spacing);
    if (auto endian = volume.optional("endian")) options.endian = choice(*endian, kEndians, "byte order");
    if (auto offset = volume.optional("offset")) {
        options.offset = static_cast<std::uint64_t>(offset->integer_in(0, std::numeric_limits<std::int64_t>::max()));
    }
    if (auto index = volume.optional("index")) options.index = index->integer_in(0, 32766);
    if (auto region = volume.optional("region")) options.region = read_region(*region);
    if (auto downsample = volume.optional("downsample")) options.downsample = downsample->integer_in(1, 64);
    if (auto nan = volume.optional("nan")) {
        if (nan->is_string()) {
            const std::string text = nan->string();
            if (text != "transparent")
                nan->fail("expected a number (what NaN voxels become, data units) or \"transparent\", got \"" + text +
                          "\"");
            options.nan = std::numeric_limits<double>::quiet_NaN();  // kept: keeps_nan
        } else {
            options.nan = nan->number_in(-kMaxDataValue, kMaxDataValue, "nan");
        }
    }
    if (auto grid = volume.optional("grid")) options.grid = grid->nonempty_string();
    if (auto placement = volume.optional("placement")) spec.placement = choice(*placement, kPlacements, "placement");
    volume.finish();
    return spec;
}

ControlPoint read_control_point(const Node& node) {
    node.array(5, "numbers [value, r, g, b, a]");
    ControlPoint point;
    point.value = node.element(0).number_in(-kMaxDataValue, kMaxDataValue, "value");
    static constexpr const char* kChannels[] = {"red", "green", "blue"};
    for (int c = 0; c < 3; ++c) {
        point.rgb[c] = node.element(1 + c).number_in(0, kMaxRadiance, kChannels[c]);
    }
    Node alpha = node.element(4);
    point.alpha = alpha.number();
    if (point.alpha < 0 || point.alpha > 1)
        alpha.fail("alpha must be in [0, 1] (got " + format_number(point.alpha) + ")");
    return point;
}

// A list of [value, ...] rows of `width` numbers, values non-decreasing.
template <typename Row>
std::vector<Row> read_rows(const Node& list, std::size_t width, const char* shape, Row (*row)(const Node&)) {
    if (!list.value().is_array() || list.value().empty())
        list.fail(std::string("expected a non-empty array of ") + shape);
    std::vector<Row> rows;
    for (std::size_t i = 0; i < list.value().size(); ++i) {
        Node node = list.element(i);
        node.array(width, shape);
        Row r = row(node);
        if (!rows.empty() && r.value < rows.back().value)
            node.fail("values must be non-decreasing (" + format_number(r.value) + " after " +
                      format_number(rows.back().value) + ")");
        rows.push_back(r);
    }
    return rows;
}

ColorPoint read_color_point(const Node& node) {
    ColorPoint p;
    p.value = node.element(0).number_in(-kMaxDataValue, kMaxDataValue, "value");
    for (std::size_t c = 0; c < 3; ++c) p.rgb[int(c)] = node.element(1 + c).number_in(0, kMaxRadiance, "channel");
    return p;
}

OpacityPoint read_opacity_point(const Node& node) {
    OpacityPoint p;
    p.value = node.element(0).number_in(-kMaxDataValue, kMaxDataValue, "value");
    p.alpha = node.element(1).number_in(0, 1, "alpha");
    return p;
}

// transfer_function.color or .colormap with .window, and .opacity (default: opaque throughout), merged.
std::vector<ControlPoint> read_curves(ObjectReader& tf) {
    std::vector<ColorPoint> color;
    if (auto list = tf.optional("color")) {
        tf.reject("colormap", "give \"color\" points or a \"colormap\", not both");
        tf.reject("window", "window applies to a \"colormap\" only");
        color = read_rows<ColorPoint>(*list, 4, "[value, r, g, b] rows", read_color_point);
    } else {
        Node name = tf.required("colormap", "the colour: \"color\" points or a named \"colormap\"");
        Node window = tf.required("window", "the values the colormap spans: [lo, hi] or {\"level\": l, \"width\": w}");
        double lo = 0, hi = 0;
        if (window.value().is_object()) {
            ObjectReader lw(window, {"level", "width"});
            const double level = lw.required("level").number_in(-kMaxDataValue, kMaxDataValue, "level");
            const double width = lw.required("width").number_in(0, kMaxDataValue, "width");
            lw.finish();
            lo = level - 0.5 * width;
            hi = level + 0.5 * width;
        } else {
            window.array(2, "numbers [lo, hi], or {\"level\": l, \"width\": w}");
            lo = window.element(0).number_in(-kMaxDataValue, kMaxDataValue, "lo");
            hi = window.element(1).number_in(-kMaxDataValue, kMaxDataValue, "hi");
        }
        if (!(lo < hi)) window.fail("the window must be wider than 0 (lo < hi)");
        const std::string map = name.nonempty_string();
        auto samples = colormap(map, lo, hi);
        if (!samples) name.fail("unknown colormap " + in_quotes(map) + "; known: " + kColormapNames);
        color = *samples;
    }
    std::vector<OpacityPoint> opacity = {{color.front().value, 1.0}};  // opaque: adds no point of its own
    if (auto list = tf.optional("opacity"))
        opacity = read_rows<OpacityPoint>(*list, 2, "[value, alpha] rows", read_opacity_point);
    return merge_curves(color, opacity);
}

TransferShape read_shape(const Node& node) {
    ObjectReader reader(node, {"kind", "value", "gradient", "color", "alpha"});
    TransferShape shape;
    if (auto kind = reader.optional("kind")) shape.kind = choice(*kind, kShapeKinds, "shape kind");
    const bool box = shape.kind == ShapeKind::box;
    auto axis = [&](const char* key, double hi_limit) {
        Node n = reader.required(key, box ? "[lo, hi]" : "[centre, sigma]");
        n.array(2, box ? "numbers [lo, hi]" : "numbers [centre, sigma]");
        glm::dvec2 v;
        for (std::size_t i = 0; i < 2; ++i) v[int(i)] = n.element(i).number_in(-hi_limit, hi_limit, key);
        if (box && !(v[0] <= v[1])) n.fail(std::string(key) + " must be [lo, hi] with lo <= hi");
        if (!box && !(v[1] > 0)) n.element(1).fail("sigma must be > 0");
        return v;
    };
    shape.value = axis("value", kMaxDataValue);
    shape.gradient = axis("gradient", kMaxDataValue);
    if (auto color = reader.optional("color")) {
        color->array(3, "numbers [r, g, b]");
        for (std::size_t c = 0; c < 3; ++c) shape.rgb[int(c)] = color->element(c).number_in(0, kMaxRadiance, "channel");
    }
    if (auto alpha = reader.optional("alpha")) shape.alpha = alpha->number_in(0, 1, "alpha");
    reader.finish();
    return shape;
}

TransferFunction read_transfer_function(ObjectReader tf, const fs::path& base) {
    TransferFunction out;
    if (auto preset = tf.optional("preset")) {
        for (const char* other :
             {"points", "shapes", "image", "value_range", "gradient_range", "color", "colormap", "window", "opacity"})
            tf.reject(other, "a preset is the whole transfer function; only \"opacity_unit\" may go with it");
        const std::string name = preset->nonempty_string();
        if (!preset_named(name)) {
            std::vector<std::string_view> names;
            for (const Preset& p : presets()) names.push_back(p.name);
            const auto hint = closest(name, names);
            preset->fail("unknown preset " + in_quotes(name) +
                         (hint ? " (did you mean " + in_quotes(*hint) + "?)" : "") + "; expected one of " +
                         preset_names());
        }
        out.preset = name;
        if (auto unit = tf.optional("opacity_unit")) out.opacity_unit_override = unit->positive();
        tf.finish();
        return out;
    }
    if (auto image = tf.optional("image")) {
        for (const char* other : {"points", "shapes"})
            tf.reject(other, "a transfer function takes \"points\" (1-D), \"shapes\" or \"image\" (2-D): one of them");
        TransferImage value;
        value.file = resolve(base, image->nonempty_string());
        auto range = [&](const char* key, const char* what, double lo_limit) {
            Node n = tf.required(key, what);
            n.array(2, "numbers [lo, hi]");
            glm::dvec2 v;
            for (std::size_t i = 0; i < 2; ++i) v[int(i)] = n.element(i).number_in(lo_limit, kMaxDataValue, key);
            if (!(v[0] < v[1])) n.fail(std::string(key) + " must be [lo, hi] with lo < hi");
            return v;
        };
        value.value_range = range("value_range", "the data values of the image's left and right edges", -kMaxDataValue);
        value.gradient_range =
            range("gradient_range", "the gradient magnitudes of the image's bottom and top edges", 0.0);
        out.image = value;
        if (auto unit = tf.optional("opacity_unit")) out.opacity_unit = unit->positive();
        tf.finish();
        return out;
    }
    for (const char* key : {"value_range", "gradient_range"})
        tf.reject(key, std::string(key) + " applies to an \"image\" transfer function only");
    if (tf.has("color") || tf.has("colormap") || tf.has("opacity")) {
        for (const char* other : {"points", "shapes"})
            tf.reject(other,
                      "colour and opacity are given as \"points\", or apart as \"color\" (or \"colormap\") "
                      "and \"opacity\": one of the two");
        out.points = read_curves(tf);
        if (auto unit = tf.optional("opacity_unit")) out.opacity_unit = unit->positive();
        tf.finish();
        return out;
    }
    tf.reject("window", "window applies to a \"colormap\" only");
    if (auto shapes = tf.optional("shapes")) {
        tf.reject("points", "a transfer function takes \"points\" (1-D) or \"shapes\" (2-D), not both");
        if (!shapes->value().is_array() || shapes->value().empty() || shapes->value().size() > kMaxShapes)
            shapes->fail("expected an array of 1 to " + std::to_string(kMaxShapes) + " shapes");
        for (std::size_t i = 0; i < shapes->value().size(); ++i) out.shapes.push_back(read_shape(shapes->element(i)));
        if (auto unit = tf.optional("opacity_unit")) out.opacity_unit = unit->positive();
        tf.finish();
        return out;
    }
    Node points = tf.required("points",
                              "the TF's control points; or \"color\" (or \"colormap\") and \"opacity\" apart; or a 2-D "
                              "TF's \"shapes\" or \"image\"");
    if (!points.value().is_array()) points.fail("expected an array of control points, got " + describe(points.value()));
    if (points.value().empty()) points.fail("needs at least one control point [value, r, g, b, a]");
    for (std::size_t i = 0; i < points.value().size(); ++i) {
        Node node = points.element(i);
        ControlPoint point = read_control_point(node);
        if (!out.points.empty() && point.value < out.points.back().value) {
            node.fail("values must be non-decreasing (" + format_number(point.value) + " after " +
                      format_number(out.points.back().value) + ")");
        }
        out.points.push_back(point);
    }
    if (auto unit = tf.optional("opacity_unit")) out.opacity_unit = unit->positive();
    tf.finish();
    return out;
}

// camera.frame = "auto": what the request says of the direction, the margin and up; the eye, target and
// height come from the volume's box later (scene/framing.h).
Camera read_auto_camera(ObjectReader& camera, const Node& frame) {
    if (frame.string() != "auto") frame.fail("frame must be \"auto\" (the camera fitted to the volume's box)");
    Camera out;
    AutoFrame request;
    if (auto view = camera.optional("view")) {
        for (const char* key : {"eye", "target"})
            camera.reject(key,
                          "\"view\" sets the direction and the framing the eye: give \"view\", or \"eye\" and "
                          "\"target\" for a direction of your own");
        request.view = choice(*view, kViews, "view");
    } else if (camera.has("eye") || camera.has("target")) {
        Node eye = camera.required("eye", "with \"target\" it gives the direction the framing looks from");
        Node target = camera.required("target", "with \"eye\" it gives the direction the framing looks from");
        out.eye = eye.vec3_within(kMaxCoordinate, "eye component");
        out.target = target.vec3_within(kMaxCoordinate, "target component");
        if (!(glm::length(out.target - out.eye) > 0))
            target.fail("target equals eye; the camera needs a view direction");
    } else {
        request.view = View::iso;
    }
    std::optional<Node> up = camera.optional("up");
    if (up) {
        out.up = up->vec3_within(kMaxCoordinate, "up component");
        if (!(glm::length(out.up) > 0)) up->fail("up must not be the zero vector");
        request.up_given = true;
    }
    if (auto margin = camera.optional("margin")) request.margin = margin->number_in(0, 0.45, "margin");
    if (auto projection = camera.optional("projection"))
        out.projection = choice(*projection, kProjections, "projection");
    if (out.projection == Projection::perspective) {
        if (auto fov = camera.optional("fov_y")) {
            out.fov_y_degrees = fov->number();
            if (!(out.fov_y_degrees > 0 && out.fov_y_degrees < 180))
                fov->fail("fov_y must be in (0, 180) degrees (got " + format_number(out.fov_y_degrees) + ")");
        }
    } else {
        camera.reject("fov_y", "it applies to perspective cameras; orthographic cameras take \"ortho_height\"");
    }
    camera.reject("ortho_height", "\"frame\": \"auto\" fits the height to the volume; leave it out");
    camera.finish();
    const glm::dvec3 toward_eye = request.view ? view_direction(*request.view).toward_eye : out.eye - out.target;
    if (request.up_given || !request.view) {
        if (glm::length(glm::cross(glm::normalize(toward_eye), glm::normalize(out.up))) < 1e-6)
            (up ? *up : camera.node()).fail("up is parallel to the view direction");
    } else {
        out.up = view_direction(*request.view).up;
    }
    out.frame = request;
    return out;
}

Camera read_camera(ObjectReader camera, bool may_frame) {
    if (auto frame = camera.optional("frame")) {
        if (!may_frame)
            frame->fail("a keyframe's camera is explicit: \"frame\": \"auto\" applies to the scene's camera only");
        return read_auto_camera(camera, *frame);
    }
    for (const char* key : {"view", "margin"})
        camera.reject(key, std::string(key) + " applies to \"frame\": \"auto\" only");
    Camera out;
    Node eye = camera.required("eye", "or \"frame\": \"auto\" to fit the camera to the volume");
    Node target = camera.required("target");
    out.eye = eye.vec3_within(kMaxCoordinate, "eye component");
    out.target = target.vec3_within(kMaxCoordinate, "target component");
    std::optional<Node> up = camera.optional("up");
    if (up) out.up = up->vec3_within(kMaxCoordinate, "up component");
    if (auto projection = camera.optional("projection"))
        out.projection = choice(*projection, kProjections, "projection");

    if (out.projection == Projection::perspective) {
        camera.reject("ortho_height", "it applies to orthographic cameras; perspective cameras take \"fov_y\"");
        if (auto fov = camera.optional("fov_y")) {
            out.fov_y_degrees = fov->number();
            if (!(out.fov_y_degrees > 0 && out.fov_y_degrees < 180)) {
                fov->fail("fov_y must be in (0, 180) degrees (got " + format_number(out.fov_y_degrees) + ")");
            }
        }
    } else {
        camera.reject("fov_y", "it applies to perspective cameras; orthographic cameras take \"ortho_height\"");
        Node height = camera.required("ortho_height", "an orthographic camera needs it");
        out.ortho_height = height.positive();
        if (out.ortho_height > kMaxCoordinate) {
            height.fail("ortho_height must be <= " + format_number(kMaxCoordinate) + " (got " +
                        format_number(out.ortho_height) + ")");
        }
    }
    camera.finish();

    // The contract's basis: forward = normalize(target - eye), right = normalize(cross(forward, up)).
    // Lengths that underflow a double would make those normalizations NaN downstream; kMaxCoordinate
    // keeps them from overflowing.
    glm::dvec3 view = out.target - out.eye;
    if (view == glm::dvec3(0.0)) target.fail("target equals eye; the camera needs a view direction");
    if (glm::length(view) == 0) target.fail("target is too close to eye");
    const Node& up_node = up ? *up : camera.node();
    if (out.up == glm::dvec3(0.0)) up_node.fail("up must not be the zero vector");
    if (glm::length(out.up) == 0) up_node.fail("up is too short to normalize");
    // 1e-6: below this the right vector is numerically meaningless (the contract calls parallel up an error).
    if (glm::length(glm::cross(glm::normalize(view), glm::normalize(out.up))) < 1e-6) {
        up_node.fail("up is parallel to the view direction (target - eye)");
    }
    return out;
}

// render.crop and render.clip_planes: what of the volume rays see, in every mode.
void read_clipping(ObjectReader& render, RenderSettings& out) {
    auto point = [](const Node& node) {
        const glm::dvec3 v = node.vec3();
        for (int i = 0; i < 3; ++i)
            if (!(std::abs(v[i]) <= kMaxCoordinate))
                node.element(std::size_t(i)).fail("coordinates must be within +-" + format_number(kMaxCoordinate));
        return v;
    };
    if (auto crop = render.optional("crop")) {
        ObjectReader box(*crop, {"min", "max"});
        Crop value;
        value.min = point(box.required("min", "the crop box's lower corner, world units"));
        Node max = box.required("max", "the crop box's upper corner, world units");
        value.max = point(max);
        for (int i = 0; i < 3; ++i)
            if (!(value.min[i] < value.max[i]))
                max.element(std::size_t(i))
                    .fail("crop max must exceed min on every axis (axis " + std::string(1, "xyz"[i]) + ": min " +
                          format_number(value.min[i]) + ", max " + format_number(value.max[i]) + ")");
        box.finish();
        out.crop = value;
    }
    if (auto planes = render.optional("clip_planes")) {
        if (!planes->value().is_array() || planes->value().size() > kMaxClipPlanes)
            planes->fail("expected an array of at most " + std::to_string(kMaxClipPlanes) + " clip planes");
        for (std::size_t i = 0; i < planes->value().size(); ++i) {
            ObjectReader plane(planes->element(i), {"point", "normal"});
            ClipPlane value;
            value.point = point(plane.required("point", "a point on the plane, world units"));
            value.normal = unit_vector(plane.required("normal", "pointing into the half-space kept"), "normal");
            plane.finish();
            out.clip_planes.push_back(value);
        }
    }
}

// render.shading, render.phong and render.light: lighting of iso surfaces and of dvr samples.
void read_shading(ObjectReader& render, RenderSettings& out) {
    const bool lightable = out.mode == Mode::iso || out.mode == Mode::dvr;
    out.shading = out.mode == Mode::iso ? Shading::phong : Shading::none;
    if (!lightable) {
        for (const char* key : {"shading", "phong", "light"})
            render.reject(key, std::string(key) + " applies to modes \"dvr\" and \"iso\" only");
        return;
    }
    if (auto shading = render.optional("shading")) out.shading = choice(*shading, kShadings, "shading");
    if (out.shading != Shading::phong) {
        for (const char* key : {"phong", "light"})
            render.reject(key, std::string(key) + " applies to \"shading\": \"phong\" only");
        return;
    }
    if (auto phong = render.optional("phong")) {
        ObjectReader terms(*phong, {"ka", "kd", "ks", "shininess", "gradient_threshold"});
        if (auto v = terms.optional("ka")) out.phong.ka = v->number_in(0, kMaxRadiance, "ka");
        if (auto v = terms.optional("kd")) out.phong.kd = v->number_in(0, kMaxRadiance, "kd");
        if (auto v = terms.optional("ks")) out.phong.ks = v->number_in(0, kMaxRadiance, "ks");
        if (auto v = terms.optional("shininess")) out.phong.shininess = v->number_in(0, 1e4, "shininess");
        if (out.mode == Mode::dvr) {
            if (auto v = terms.optional("gradient_threshold"))
                out.phong.gradient_threshold = v->number_in(0, kMaxDataValue, "gradient_threshold");
        } else {
            terms.reject("gradient_threshold",
                         "gradient_threshold applies to mode \"dvr\" only (a surface always has a normal)");
        }
        terms.finish();
    }
    if (auto light = render.optional("light")) {
        ObjectReader reader(*light, {"direction", "space"});
        Light value;
        value.direction = unit_vector(reader.required("direction", "the direction toward the light"), "direction");
        if (auto space = reader.optional("space")) value.space = choice(*space, kLightSpaces, "light space");
        reader.finish();
        out.light = value;
    }
}

// A number is an RGBA RMSE; {"rmse": x} says so, {"max": x} bounds every pixel's channels instead.
// Below 1e-6 no float32 march can promise anything; above 0.5 nothing is left to promise.
Tolerance read_tolerance(const Node& node) {
    Tolerance out;
    if (node.value().is_object()) {
        ObjectReader reader(node, {"rmse", "max"});
        auto rmse = reader.optional("rmse");
        auto max = reader.optional("max");
        if (rmse.has_value() == max.has_value()) node.fail("expected one of \"rmse\" or \"max\"");
        out.measure = max ? Tolerance::Measure::max : Tolerance::Measure::rmse;
        out.value = (max ? *max : *rmse).number_in(1e-6, 0.5, "tolerance");
        reader.finish();
    } else {
        out.value = node.number_in(1e-6, 0.5, "tolerance");
    }
    return out;
}

RenderSettings read_render(ObjectReader render) {
    RenderSettings out;
    if (auto mode = render.optional("mode")) out.mode = choice(*mode, kModes, "render mode");
    if (auto width = render.optional("width"))
        out.width = static_cast<std::uint32_t>(width->integer_in(1, kMaxImageSize));
    if (auto height = render.optional("height"))
        out.height = static_cast<std::uint32_t>(height->integer_in(1, kMaxImageSize));
    const bool step_given = render.optional("step").has_value();
    if (auto step = render.optional("step")) {
        out.step = step->positive();
        if (out.step > kMaxStep)
            step->fail("step must be <= " + format_number(kMaxStep) + " (got " + format_number(out.step) + ")");
    }
    if (auto tolerance = render.optional("tolerance")) {
        if (step_given) tolerance->fail("give render.step or render.tolerance, not both: the tolerance picks the step");
        out.tolerance = read_tolerance(*tolerance);
    }
    if (auto background = render.optional("background")) {
        background->array(4, "numbers [r, g, b, a]");
        for (std::size_t i = 0; i < 4; ++i) {
            Node channel = background->element(i);
            double value = channel.number();
            double hi = i == 3 ? 1.0 : kMaxBackground;
            if (value < 0 || value > hi) {
                channel.fail(std::string(i == 3 ? "alpha" : "channel") + " must be in [0, " + format_number(hi) +
                             "] (got " + format_number(value) + ")");
            }
            out.background[static_cast<int>(i)] = value;
        }
    }
    if (auto early = render.optional("early_termination")) {
        double value = early->number();
        if (!(value >= 0 && value < 1))
            early->fail("early_termination must be in [0, 1) (got " + format_number(value) + ")");
        if (out.mode == Mode::mip || out.mode == Mode::minip || out.mode == Mode::average)  // iso may stop early
            early->fail("early_termination does not apply to this mode: mip, minip and average read the whole chord");
        out.early_termination = value;
    }
    if (auto range = render.optional("value_range")) {
        if (out.mode != Mode::average) range->fail("value_range applies to mode \"average\" only");
        range->array(2, "numbers [lo, hi]");
        const double lo = range->element(0).number_in(-kMaxDataValue, kMaxDataValue, "lo");
        const double hi = range->element(1).number_in(-kMaxDataValue, kMaxDataValue, "hi");
        if (lo > hi)
            range->element(1).fail("hi must be >= lo (got " + format_number(hi) + " < " + format_number(lo) + ")");
        out.value_range = glm::dvec2(lo, hi);
    }
    if (auto aovs = render.optional("aovs")) {
        if (!aovs->value().is_array()) aovs->fail("expected an array of AOV names, got " + describe(aovs->value()));
        for (std::size_t i = 0; i < aovs->value().size(); ++i) {
            const Node name = aovs->element(i);
            const Aov aov = choice(name, kAovs, "AOV");
            const bool dvr = out.mode == Mode::dvr, iso = out.mode == Mode::iso;
            bool* flag = nullptr;
            const char* needs = "";
            switch (aov) {
                case Aov::depth:
                    flag = &out.aovs.depth;
                    needs = dvr || iso ? "" : "mode dvr or iso";
                    break;
                case Aov::transmittance:
                    flag = &out.aovs.transmittance;
                    needs = dvr ? "" : "mode dvr";
                    break;
                case Aov::value:
                    flag = &out.aovs.value;
                    needs = dvr ? "mode mip, minip, average or iso" : "";
                    break;
                case Aov::normal:
                    flag = &out.aovs.normal;
                    needs = iso ? "" : "mode iso";
                    break;
            }
            if (*needs) name.fail("AOV " + in_quotes(name.value().get<std::string>()) + " needs " + needs);
            if (*flag) name.fail("AOV " + in_quotes(name.value().get<std::string>()) + " is listed twice");
            *flag = true;
        }
    }
    if (auto depth_opacity = render.optional("depth_opacity")) {
        const double value = depth_opacity->number();
        if (!(value > 0 && value <= 1))
            depth_opacity->fail("depth_opacity must be in (0, 1] (got " + format_number(value) + ")");
        if (!out.aovs.depth || out.mode != Mode::dvr)
            depth_opacity->fail("depth_opacity applies to the Z AOV of mode dvr");
        out.depth_opacity = value;
    }
    if (out.mode == Mode::iso) {
        Node list = render.required("isosurfaces", "mode iso needs at least one isosurface");
        if (!list.value().is_array() || list.value().empty() || list.value().size() > kMaxIsosurfaces)
            list.fail("expected an array of 1 to " + std::to_string(kMaxIsosurfaces) + " isosurfaces");
        for (std::size_t i = 0; i < list.value().size(); ++i) {
            ObjectReader surface(list.element(i), {"value", "color", "opacity"});
            IsoSurface iso;
            iso.value = surface.required("value").number_in(-kMaxDataValue, kMaxDataValue, "value");
            if (auto color = surface.optional("color")) {
                color->array(3, "numbers [r, g, b]");
                glm::dvec3 rgb;
                for (std::size_t c = 0; c < 3; ++c)
                    rgb[int(c)] = color->element(c).number_in(0, kMaxRadiance, "channel");
                iso.color = rgb;
            }
            if (auto opacity = surface.optional("opacity")) iso.opacity = opacity->number_in(0, 1, "opacity");
            surface.finish();
            out.isosurfaces.push_back(iso);
        }
    } else {
        render.reject("isosurfaces", "isosurfaces applies to mode \"iso\" only");
    }
    read_shading(render, out);
    read_clipping(render, out);
    if (out.mode == Mode::dvr || out.mode == Mode::average) {
        if (auto reconstruction = render.optional("reconstruction"))
            out.reconstruction = choice(*reconstruction, kReconstructions, "reconstruction");
    } else {
        render.reject("reconstruction",
                      "reconstruction applies to modes \"dvr\" and \"average\" only (mip, minip and "
                      "iso read cell corners: always exact)");
    }
    if (out.mode == Mode::dvr) {
        if (auto classification = render.optional("classification"))
            out.classification = choice(*classification, kClassifications, "classification");
        if (out.classification == Classification::preintegrated) {
            // 2^12: a 256 MiB table; below 8 the bilinear blend is coarser than any TF.
            if (auto resolution = render.optional("preintegration_resolution"))
                out.preintegration_resolution = std::uint32_t(resolution->integer_in(8, 4096));
        } else {
            render.reject("preintegration_resolution",
                          "preintegration_resolution applies to \"classification\": "
                          "\"preintegrated\" only");
        }
        if (auto adaptive = render.optional("adaptive_steps")) {
            out.adaptive_steps = adaptive->boolean();
            if (*out.adaptive_steps && out.classification == Classification::preintegrated)
                adaptive->fail(
                    "adaptive_steps applies to \"classification\": \"post\" only: a pre-integrated table "
                    "holds one step length");
        }
        if (auto jitter = render.optional("jitter")) {
            ObjectReader reader(*jitter, {"seed"});
            Jitter value;
            if (auto seed = reader.optional("seed")) value.seed = std::uint32_t(seed->integer_in(0, 0xffffffffLL));
            reader.finish();
            out.jitter = value;
        }
    } else {
        for (const char* key : {"classification", "preintegration_resolution", "jitter", "adaptive_steps"})
            render.reject(key, std::string(key) + " applies to mode \"dvr\" only");
    }
    render.finish();
    return out;
}

OutputSpec read_output(ObjectReader output, const fs::path& base) {
    OutputSpec out;
    Node path = output.required("path");
    std::string name = path.nonempty_string();
    try {
        (void)FramePattern::parse(name);
    } catch (const InputError& e) {
        path.fail(e.what());
    }
    // The pattern joins the scene folder (its % signs escaped) and the path as written.
    std::string folder = fs::path(name).is_absolute() ? std::string() : base.string();
    std::string escaped;
    for (char c : folder) escaped += c == '%' ? std::string("%%") : std::string(1, c);
    out.pattern = FramePattern::parse(escaped.empty() ? fs::path(name).lexically_normal().string()
                                                      : (fs::path(escaped) / name).lexically_normal().string());
    out.path = out.pattern.name(0);
    const auto format = image_format_of(name);
    if (!format) {
        path.fail("unsupported image extension " + in_quotes(fs::path(name).extension().string()) + "; use " +
                  kImageExtensions);
    }
    out.format = *format;
    if (out.format == ImageFormat::png) {
        out.pixel_type = PixelType::uint8;
        if (auto pixel_type = output.optional("pixel_type"))
            out.pixel_type = choice(*pixel_type, kPngPixelTypes, "PNG pixel type");
        if (auto compression = output.optional("compression"))
            compression->fail("applies to EXR output only (PNG is always deflated)");
    } else {
        if (auto pixel_type = output.optional("pixel_type"))
            out.pixel_type = choice(*pixel_type, kPixelTypes, "pixel type");
        if (auto compression = output.optional("compression"))
            out.compression = choice(*compression, kExrCompressions, "EXR compression");
    }
    output.finish();
    return out;
}

// Validates the document and fills the Scene. Separate from parsing so that a patched document
// (JsonDocument::set) takes the same path.
Scene build_scene(const JsonDocument& document, const fs::path& origin) {
    Node root_node(document, "", document.root());
    if (!root_node.value().is_object())
        root_node.fail("a scene must be a JSON object, got " + describe(root_node.value()));
    check_version(root_node);
    ObjectReader root(root_node,
                      {"$schema", "version", "volume", "transfer_function", "camera", "render", "output", "animation"});
    // For editors (volcast schema): where the schema is, nothing volcast reads.
    if (auto schema = root.optional("$schema")) (void)schema->nonempty_string();
    fs::path base = origin.parent_path();

    Scene scene;
    scene.source = origin;
    if (root.optional("version")) scene.version = 1;  // check_version accepted it
    scene.volume = read_volume(
        ObjectReader(root.required("volume"), {"file", "procedural", "dims", "type", "spacing", "endian", "offset",
                                               "placement", "index", "region", "downsample", "nan", "grid"}),
        base);
    scene.transfer_function =
        read_transfer_function(ObjectReader(root.required("transfer_function"),
                                            {"points", "opacity_unit", "shapes", "image", "value_range",
                                             "gradient_range", "color", "colormap", "window", "opacity", "preset"}),
                               base);
    scene.camera = read_camera(ObjectReader(root.required("camera"), {"eye", "target", "up", "projection", "fov_y",
                                                                      "ortho_height", "frame", "view", "margin"}),
                               true);
    if (auto render = root.optional("render")) {
        scene.render =
            read_render(ObjectReader(*render, {"mode",           "width",          "height",
                                               "step",           "background",     "early_termination",
                                               "value_range",    "aovs",           "depth_opacity",
                                               "isosurfaces",    "shading",        "phong",
                                               "light",          "classification", "preintegration_resolution",
                                               "crop",           "clip_planes",    "jitter",
                                               "reconstruction", "tolerance",      "adaptive_steps"}));
    }
    if (scene.transfer_function.two_dimensional()) {
        // Only the dvr march classifies by gradient; a pre-integrated table is over values alone.
        const char* key = scene.transfer_function.image ? "image" : "shapes";
        const Node node(document, std::string("/transfer_function/") + key,
                        document.root().at("transfer_function").at(key));
        if (scene.render.mode != Mode::dvr)
            node.fail(std::string("a 2-D transfer function (") + key + ") applies to mode \"dvr\" only; mode " +
                      to_string(scene.render.mode) + " needs \"points\"");
        if (scene.render.classification == Classification::preintegrated)
            node.fail(std::string("a 2-D transfer function (") + key +
                      ") is post-classified only: pre-integration tabulates values alone");
    }
    // A path given on the command line (--set output.path=...) is the user's, relative to where they are.
    const fs::path output_base = document.is_patched("/output/path") ? fs::current_path() : base;
    scene.output =
        read_output(ObjectReader(root.required("output"), {"path", "pixel_type", "compression"}), output_base);
    if (auto animation = root.optional("animation")) {
        ObjectReader reader(*animation, {"frames", "orbit", "keyframes", "interpolation"});
        Animation out;
        Node frames = reader.required("frames");
        out.frames = frames.integer_in(1, kMaxFrames);
        if (auto keyframes = reader.optional("keyframes")) {
            if (!keyframes->value().is_array() || keyframes->value().empty())
                keyframes->fail("expected a non-empty array of keyframes");
            for (std::size_t i = 0; i < keyframes->value().size(); ++i) {
                ObjectReader k(keyframes->element(i), {"frame", "camera", "isovalue", "step"});
                Keyframe key;
                Node frame = k.required("frame");
                key.frame = frame.integer_in(0, out.frames - 1);
                if (!out.keyframes.empty() && key.frame <= out.keyframes.back().frame)
                    frame.fail("keyframe frames must increase (" + std::to_string(key.frame) + " after " +
                               std::to_string(out.keyframes.back().frame) + ")");
                key.camera =
                    read_camera(ObjectReader(k.required("camera"), {"eye", "target", "up", "projection", "fov_y",
                                                                    "ortho_height", "frame", "view", "margin"}),
                                false);
                if (key.camera.projection != scene.camera.projection)
                    k.required("camera").fail("a keyframe's camera must keep the scene camera's projection");
                if (auto iso = k.optional("isovalue")) {
                    if (scene.render.mode != Mode::iso) iso->fail("isovalue applies to mode \"iso\" only");
                    key.isovalue = iso->number_in(-kMaxDataValue, kMaxDataValue, "isovalue");
                }
                if (auto step = k.optional("step")) {
                    if (scene.render.tolerance)
                        step->fail("a keyframe's step conflicts with render.tolerance, which picks every frame's step");
                    key.step = step->positive();
                    if (*key.step > kMaxStep) step->fail("step must be <= " + format_number(kMaxStep));
                }
                k.finish();
                out.keyframes.push_back(key);
            }
        }
        if (auto interpolation = reader.optional("interpolation"))
            out.interpolation = choice(*interpolation, kInterpolations, "interpolation");
        if (auto orbit = reader.optional("orbit")) {
            ObjectReader o(*orbit, {"axis", "degrees"});
            Orbit value;
            if (auto axis = o.optional("axis")) {
                value.axis = unit_vector(*axis, "axis");
            }
            if (auto degrees = o.optional("degrees")) value.degrees = degrees->number_in(-1e6, 1e6, "degrees");
            o.finish();
            out.orbit = value;
        }
        reader.finish();
        if (out.frames > 1 && !scene.output.pattern.has_field())
            Node(document, "/output/path", document.root().at("output").at("path"))
                .fail("a sequence of " + std::to_string(out.frames) +
                      " frames needs a frame field in the output path, such as frame_%04d.exr");
        scene.animation = out;
    }
    root.finish();
    scene.canonical_json = document.root().dump();
    return scene;
}

}  // namespace

namespace {

// `text` as a JSON string literal: quotes, backslashes and control characters escaped, other bytes as
// they are (so the strict parser still judges their UTF-8).
std::string json_string_literal(const std::string& text) {
    std::string quoted = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') {
            quoted += '\\';
            quoted += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char escape[8];
            std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
            quoted += escape;
        } else {
            quoted += c;
        }
    }
    return quoted + '"';
}

// The value of --set PATH=VALUE. An object, array or string in JSON syntax is parsed as strictly as a
// scene file (duplicate keys, NUL, bad UTF-8 are errors); a number, true, false or null is JSON when it
// parses as such; anything else is a plain string (--set output.path=a.png), which must still be UTF-8.
json override_value(const std::string& text, const std::string& label) {
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    const bool json_syntax =
        first != std::string::npos && (text[first] == '{' || text[first] == '[' || text[first] == '"');
    // The parser places its messages at "ORIGIN:LINE:COL"; for a one-line value the column is what tells,
    // and it goes after the override, not glued onto its value.
    auto parse = [&](const std::string& value) {
        try {
            return JsonDocument::parse(value, "").root();
        } catch (const InputError& e) {
            const std::string message = e.what();
            const std::size_t colon = message.find(':', 1), what = message.find(": ", colon + 1);
            const std::string column = colon == std::string::npos || what == std::string::npos
                                           ? ""
                                           : message.substr(colon + 1, what - colon - 1);
            std::string reason = what == std::string::npos ? message : message.substr(what + 2);
            if (reason.rfind("malformed JSON: ", 0) == 0) reason.erase(0, 16);
            throw InputError(label + ": the value is not valid JSON" +
                             (column.empty() ? "" : " (at column " + column + ")") + ": " + reason);
        }
    };
    try {
        return parse(text);
    } catch (const InputError&) {
        if (json_syntax) throw;
    }
    return parse(json_string_literal(text));
}

}  // namespace

Override parse_override(std::string_view text) {
    const std::size_t eq = text.find('=');
    if (eq == std::string_view::npos || eq == 0)
        throw InputError("--set " + shorten(text) + ": expected PATH=VALUE, e.g. --set render.width=256");
    return {std::string(text.substr(0, eq)), std::string(text.substr(eq + 1))};
}

Override parse_unset(std::string_view path) {
    if (path.empty() || path.find('=') != std::string_view::npos)
        throw InputError("--unset " + shorten(path) + ": expected a PATH alone, e.g. --unset render.light");
    return {std::string(path), {}, true};
}

Scene load_scene(const fs::path& file, std::span<const Override> overrides) {
    const std::string name = file.string();
    if (name.empty()) throw InputError("the scene file name is empty");
    // Only regular files: a FIFO or a device (/dev/zero) has no size to check and may never end.
    std::error_code ec;
    fs::file_status status = fs::status(file, ec);
    // A symlink loop or an unreadable folder is not "not found": say what the system said.
    if (ec && ec != std::errc::no_such_file_or_directory)
        throw InputError(name + ": cannot read the scene file (" + ec.message() + ")");
    if (!fs::exists(status)) throw InputError(name + ": scene file not found");
    if (fs::is_directory(status)) throw InputError(name + ": is a directory, not a scene file");
    if (!fs::is_regular_file(status)) {
        throw InputError(name + ": is not a regular file (a FIFO, device or socket), not a scene file");
    }
    std::uintmax_t size = fs::file_size(file, ec);
    if (ec) throw InputError(name + ": cannot read the scene file (" + ec.message() + ")");
    if (size > kMaxSceneBytes) {
        throw InputError(name + ": scene file is " + std::to_string(size) + " bytes, more than the limit of " +
                         std::to_string(kMaxSceneBytes) + " bytes (16 MiB)");
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(name + ": cannot open the scene file for reading");
    std::string text(static_cast<std::size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::uintmax_t>(in.gcount()) != size) {
        throw InputError(name + ": cannot read the scene file (read " + std::to_string(in.gcount()) + " of " +
                         std::to_string(size) + " bytes)");
    }
    return parse_scene(text, file, overrides);
}

SceneError scene_error(const Scene& scene, std::string_view pointer, std::string reason, bool at_key) {
    std::string where = !scene.document ? scene.source.string()
                        : at_key        ? scene.document->where_key(pointer)
                                        : scene.document->where(pointer);
    return SceneError(std::move(where), shorten_pointer(pointer), std::move(reason));
}

Scene parse_scene(std::string_view text, const fs::path& origin, std::span<const Override> overrides) {
    JsonDocument document = JsonDocument::parse(text, origin.string());
    for (const Override& o : overrides) {
        const std::string label = o.remove ? "--unset " + shorten(o.path) : "--set " + shorten(o.path + "=" + o.value);
        // Dotted paths become JSON pointers; a leading '/' is a pointer already.
        std::string pointer = o.path;
        if (pointer.empty() || pointer[0] != '/') {
            pointer = "/" + pointer;
            std::replace(pointer.begin(), pointer.end(), '.', '/');
        }
        if (o.remove)
            document.remove(pointer, label);
        else
            document.set(pointer, override_value(o.value, label), label);
    }
    Scene scene = build_scene(document, origin);
    scene.document = std::make_shared<const JsonDocument>(std::move(document));
    return scene;
}

}  // namespace volcast::scene
