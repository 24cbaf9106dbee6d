#pragma once
// The scene model: plain structs, parsed from JSON and validated, knowing nothing of Vulkan or voxels.
// The contract these fields obey is written in docs/scene-format.md.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "core/image_format.h"
#include "core/volume_options.h"
#include "core/voxel_type.h"

namespace volcast::scene {

class JsonDocument;

// Where the voxels come from: a file (its format is the volume room's to recognise) or a generator, with
// the options the scene gave. Exactly one of `file` and `procedural` is set.
// volume.placement: file (the voxels brought into the world's axes by the frame the file states, so that
// anatomy shows as the file says; the default) or centred (voxel axes as world axes, the file's frame
// ignored). The box is centred on the origin either way.
enum class Placement : std::uint8_t { file, centred };

struct VolumeSpec {
    std::filesystem::path file;  // resolved against the scene file's folder
    std::string procedural;      // a generator's name ("blobs")
    VolumeOptions options;       // as written; the format or generator judges them
    Placement placement = Placement::file;
};

struct ControlPoint {
    double value = 0;     // data units: values as stored, after NIfTI scaling
    glm::dvec3 rgb{0.0};  // >= 0, may exceed 1
    double alpha = 0;     // [0, 1]
};

// One shape of a 2-D transfer function over (data value, gradient magnitude): a closed box, or a Gaussian
// cut to zero beyond 6 sigma on either axis (so that what lies outside is exactly transparent).
enum class ShapeKind : std::uint8_t { box, gaussian };
struct TransferShape {
    ShapeKind kind = ShapeKind::box;
    glm::dvec2 value{0.0};     // box: [lo, hi]; gaussian: [centre, sigma], data units
    glm::dvec2 gradient{0.0};  // the same over the gradient magnitude, data units per world length
    glm::dvec3 rgb{1.0};       // >= 0
    double alpha = 1.0;        // peak alpha, [0, 1]
};

// A 2-D transfer function given as a picture (transfer_function.image): x runs over data values, y over
// gradient magnitudes (up), each pixel's centre at its place, read bilinearly, clamped at the edges.
struct TransferImage {
    std::filesystem::path file;      // resolved against the scene file's folder
    glm::dvec2 value_range{0.0};     // the values of the left and right edges of the picture (lo < hi)
    glm::dvec2 gradient_range{0.0};  // the gradient magnitudes of its bottom and top edges (lo < hi)
    // Filled by the prepare stage (the scene parser reads no images): linear rgb, straight alpha, row 0
    // the picture's bottom row (the lowest gradients).
    std::uint32_t width = 0, height = 0;
    std::vector<glm::vec4> pixels;
};

struct TransferFunction {
    std::vector<ControlPoint> points;  // non-decreasing values; two equal values make a step
    double opacity_unit = 1.0;         // world length over which alpha is reached: kappa = -ln(1-a)/unit
    // A 2-D transfer function (dvr only), instead of points: at value v and gradient magnitude g, shape i
    // has alpha a_i (its alpha inside a box, alpha * exp(-(dv^2 + dg^2) / 2) for a Gaussian in units of
    // its sigmas); the TF's alpha is 1 - prod(1 - a_i) and its colour sum(a_i rgb_i) / sum(a_i).
    std::vector<TransferShape> shapes;
    std::optional<TransferImage> image;  // the same as a picture (dvr only), instead of points and shapes
    // transfer_function.preset (scene/presets.h): its points are filled from the volume's value range once
    // the volume is loaded (resolve_preset); opacity_unit_override is the scene's own opacity_unit.
    std::optional<std::string> preset;
    std::optional<double> opacity_unit_override;
    bool two_dimensional() const { return !shapes.empty() || image.has_value(); }
};

enum class Projection : std::uint8_t { perspective, orthographic };

// The scene format's own spelling ("perspective", "orthographic").
constexpr const char* to_string(Projection projection) {
    return projection == Projection::perspective ? "perspective" : "orthographic";
}

// The named views of automatic framing (scene/framing.h).
enum class View : std::uint8_t { front, back, left, right, top, bottom, iso };

constexpr const char* to_string(View view) {
    constexpr const char* names[] = {"front", "back", "left", "right", "top", "bottom", "iso"};
    return names[int(view)];
}

// camera.frame = "auto": the eye, the target and (orthographic) the height are fitted to the volume's box
// once the volume is loaded (scene/framing.h); until then they hold the request's direction.
struct AutoFrame {
    std::optional<View> view;  // absent: the direction from the request's target to its eye
    double margin = 0.05;      // of the half-image, on every side
    bool up_given = false;     // camera.up was written; else the view's up
};

struct Camera {
    std::optional<AutoFrame> frame;
    glm::dvec3 eye{0.0};
    glm::dvec3 target{0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    Projection projection = Projection::perspective;
    double fov_y_degrees = 36.0;  // perspective
    double ortho_height = 1.0;    // orthographic, world units
};

// dvr: emission-absorption; mip / minip: the maximum / minimum value along the chord; average: its mean;
// iso: isosurfaces.
enum class Mode : std::uint8_t { dvr, mip, minip, average, iso };

// The scene format's own spelling of render.mode.
constexpr const char* to_string(Mode mode) {
    switch (mode) {
        case Mode::dvr:
            return "dvr";
        case Mode::mip:
            return "mip";
        case Mode::minip:
            return "minip";
        case Mode::average:
            return "average";
        case Mode::iso:
            return "iso";
    }
    return "?";
}

struct IsoSurface {
    double value = 0.0;               // data units
    std::optional<glm::dvec3> color;  // default: the TF's rgb at the isovalue
    double opacity = 1.0;
};

enum class Shading : std::uint8_t { none, phong };

struct Phong {  // two-sided Blinn-Phong: c = color (ka + kd |n.l|) + ks |n.h|^shininess
    double ka = 0.2, kd = 0.7, ks = 0.3, shininess = 32.0;
    // dvr: the gradient magnitude (data units per world length) from which a sample is fully shaded; below
    // it shading fades out smoothly to the unlit colour. Absent: 1/100 of the TF's value span per smallest
    // voxel spacing (docs/scene-format.md).
    std::optional<double> gradient_threshold;
};

// A directional light (render.light): the direction toward it, in world space or in the camera's frame
// (x right, y up, z toward the viewer). Without one, the light is a headlight at the eye.
enum class LightSpace : std::uint8_t { camera, world };
struct Light {
    glm::dvec3 direction{0.0, 0.0, 1.0};  // unit length
    LightSpace space = LightSpace::camera;
};

// render.crop: the box [min, max] (world units) that rays see of the volume, in every mode.
struct Crop {
    glm::dvec3 min{0.0}, max{0.0};  // min < max on every axis
};

// render.clip_planes: each keeps the half-space dot(x - point, normal) >= 0 (the normal points into
// what is kept), in every mode.
struct ClipPlane {
    glm::dvec3 point{0.0};
    glm::dvec3 normal{0.0, 0.0, 1.0};  // unit length
};

// render.jitter (dvr): each ray's steps start a fraction of a step into its chord, from a hash of the
// pixel, the frame number and the seed: deterministic, and the rings of a uniform step turn into noise.
struct Jitter {
    std::uint32_t seed = 0;
};

// render.tolerance (dvr, average): the error a frame may have against the exact integral, over RGBA, as
// the frame's own error estimate measures it; each frame's step is the largest that meets it
// (render/step_search.h). Instead of render.step.
struct Tolerance {
    enum class Measure : std::uint8_t { rmse, max } measure = Measure::rmse;
    double value = 0.0;  // > 0
};

// dvr and average: how a sample of the trilinear field is taken. fast: the texture unit's filter; exact:
// the 8 texels blended with float weights (mip, minip and iso read cell corners: always exact).
enum class Reconstruction : std::uint8_t { fast, exact };

// dvr: how a march step is classified. post: the TF at the step's centre; preintegrated: the integral
// over the line of values from the step's front sample to its back one (render/preintegration.h).
enum class Classification : std::uint8_t { post, preintegrated };

// Extra float channels of the EXR (render.aovs); each is computed only when asked for.
enum class Aov : std::uint8_t { depth, normal, value, transmittance };  // "Z", "N", "value", "T"

struct AovSet {
    bool depth = false;          // Z: distance to where accumulated opacity reaches depth_opacity (dvr)
    bool normal = false;         // N.X, N.Y, N.Z (iso)
    bool value = false;          // the data value behind the pixel (mip, minip, average)
    bool transmittance = false;  // T: what the volume leaves of the background (dvr)
    bool any() const { return depth || normal || value || transmittance; }
};

struct RenderSettings {
    Mode mode = Mode::dvr;
    std::uint32_t width = 512;
    std::uint32_t height = 512;
    double step = 0.5;                        // in units of the smallest voxel spacing
    std::optional<Tolerance> tolerance;       // instead of a step: each frame's step is chosen to meet it
    glm::dvec4 background{0.0};               // premultiplied RGBA, composited under the volume
    std::optional<double> early_termination;  // transmittance below which a ray stops; 0 = off
    std::optional<glm::dvec2> value_range;    // average only: values outside [lo, hi] do not count
    AovSet aovs;
    std::vector<IsoSurface> isosurfaces;  // iso: 1 to 8, in any order
    // dvr and iso; the parser's default is phong for iso and none for dvr, so a scene written before lit
    // DVR renders as it did.
    Shading shading = Shading::none;
    Phong phong;                                           // with phong shading
    std::optional<Light> light;                            // with phong shading; absent: the headlight
    double depth_opacity = 0.5;                            // dvr with Z: the accumulated opacity that defines depth
    Classification classification = Classification::post;  // dvr
    // dvr, preintegrated: table entries per axis; absent: from the TF's narrowest piece
    // (render::preintegration_resolution).
    std::optional<std::uint32_t> preintegration_resolution;
    std::optional<Crop> crop;
    std::vector<ClipPlane> clip_planes;  // at most 6
    std::optional<Jitter> jitter;        // dvr
    // dvr, post-classified: the step grows where the transmittance has fallen (render/march_params.h,
    // adaptive_steps); absent: on with a tolerance, off with a step.
    std::optional<bool> adaptive_steps;
    Reconstruction reconstruction = Reconstruction::fast;  // dvr, average
};

// output.path resolved against the scene file's folder (its own % signs escaped as %%) and parsed once;
// the format follows its extension, pixel_type applies to EXR only.
struct OutputSpec : OutputTarget {
    std::filesystem::path path;  // frame 0's file
};

// A camera that orbits its target: frame f of n is turned by degrees * f / n about `axis` through the
// target (eye and up alike), so a 360-degree orbit does not repeat its first frame.
struct Orbit {
    glm::dvec3 axis{0.0, 0.0, 1.0};
    double degrees = 360.0;
};

// A camera (and optionally numeric settings) pinned to a frame; frames between keyframes interpolate.
struct Keyframe {
    std::int64_t frame = 0;
    Camera camera;                   // a full camera, validated like the scene's
    std::optional<double> isovalue;  // iso: the first isosurface's value
    std::optional<double> step;      // render.step
};

// smooth: centripetal Catmull-Rom through the keyframes' eyes and targets; linear: straight lines;
// orbit: the eye about the target in spherical coordinates (scene/camera_path.cpp).
enum class Interpolation : std::uint8_t { smooth, linear, orbit };

struct Animation {
    std::int64_t frames = 1;
    std::optional<Orbit> orbit;
    std::vector<Keyframe> keyframes;  // increasing frames; empty: the scene's camera throughout
    Interpolation interpolation = Interpolation::smooth;
};

struct Scene {
    int version = 1;
    std::filesystem::path source;  // the scene file ("<string>" when parsed from text)
    VolumeSpec volume;
    TransferFunction transfer_function;
    Camera camera;
    RenderSettings render;
    OutputSpec output;
    std::optional<Animation> animation;  // absent: a single frame, number 0
    std::string canonical_json;          // the parsed document, re-serialized: the basis of the scene hash
    // The document it was read from, so that what later stages find wrong (an option the volume's format
    // refuses) can still be shown at its line and column; null for scenes built by hand.
    std::shared_ptr<const JsonDocument> document;
};

}  // namespace volcast::scene
