// The hard-case suite: valid inputs at the edges of what float and the scene contract allow, each rendered
// on the GPU in every mode it applies to and held to the exact CPU reference (tests/reference) within a
// stated tolerance, with every pixel finite. docs/robustness.md lists the cases and their tolerances.
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "core/error.h"
#include "gpu_test.h"
#include "reference.h"
#include "scene/camera_path.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

constexpr scene::Mode kAllModes[] = {scene::Mode::dvr, scene::Mode::mip, scene::Mode::minip, scene::Mode::average,
                                     scene::Mode::iso};

// A volume of type T from fn(i, j, k) (voxel indices).
template <typename T>
volume::Volume make_volume(std::array<std::int64_t, 3> dims, glm::dvec3 spacing, VoxelType type,
                           const std::function<double(std::int64_t, std::int64_t, std::int64_t)>& fn) {
    volume::Volume v;
    v.dims = dims;
    v.spacing = spacing;
    v.type = type;
    std::vector<T> voxels;
    for (std::int64_t k = 0; k < dims[2]; ++k)
        for (std::int64_t j = 0; j < dims[1]; ++j)
            for (std::int64_t i = 0; i < dims[0]; ++i) voxels.push_back(T(fn(i, j, k)));
    v.voxels.resize(voxels.size() * sizeof(T));
    std::memcpy(v.voxels.data(), voxels.data(), v.voxels.size());
    v.origin = "hard case";
    volume::finish_volume(v);
    return v;
}

volume::Volume float_volume(std::array<std::int64_t, 3> dims, glm::dvec3 spacing,
                            const std::function<double(std::int64_t, std::int64_t, std::int64_t)>& fn) {
    return make_volume<float>(dims, spacing, VoxelType::float32, fn);
}

// A smooth blob field in [0, 1] over the voxel grid, times `scale`.
volume::Volume blobs(std::int64_t n, double scale = 1.0) {
    return float_volume({n, n, n}, glm::dvec3(1.0), [=](std::int64_t i, std::int64_t j, std::int64_t k) {
        const double x = (double(i) + 0.5) / double(n) - 0.5, y = (double(j) + 0.5) / double(n) - 0.5,
                     z = (double(k) + 0.5) / double(n) - 0.5;
        const double a = std::exp(-((x - 0.12) * (x - 0.12) + y * y + (z + 0.05) * (z + 0.05)) / 0.02);
        const double b = std::exp(-((x + 0.15) * (x + 0.15) + (y - 0.1) * (y - 0.1) + z * z) / 0.01);
        return scale * std::min(1.0, a + 0.8 * b);
    });
}

scene::TransferFunction ramp_tf(double lo, double hi) {
    scene::TransferFunction tf;
    tf.points = {{lo, {0.2, 0.3, 1.0}, 0.0}, {0.5 * (lo + hi), {1.0, 0.6, 0.2}, 0.4}, {hi, {1, 1, 1}, 0.9}};
    tf.opacity_unit = 4.0;
    return tf;
}

scene::Camera looking(glm::dvec3 eye, glm::dvec3 target, scene::Projection projection, double fov_or_height) {
    scene::Camera c;
    c.eye = eye;
    c.target = target;
    c.up = std::abs(glm::normalize(target - eye).z) > 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    c.projection = projection;
    if (projection == scene::Projection::perspective)
        c.fov_y_degrees = fov_or_height;
    else
        c.ortho_height = fov_or_height;
    return c;
}

scene::RenderSettings settings_for(scene::Mode mode, std::uint32_t size, double isovalue) {
    scene::RenderSettings s;
    s.mode = mode;
    s.width = s.height = size;
    s.step = 0.25;
    s.early_termination = 0.0;
    s.background = {0.05, 0.1, 0.15, 0.25};
    if (mode == scene::Mode::iso) {
        s.isosurfaces = {{isovalue, glm::dvec3(0.9, 0.7, 0.4), 1.0}};
        s.shading = scene::Shading::phong;
        s.aovs.depth = s.aovs.normal = true;
    }
    return s;
}

// The reference's image of the same scene.
Frame reference_frame(const volume::Volume& v, const scene::TransferFunction& tf, const scene::RenderSettings& s,
                      const scene::Camera& camera) {
    const reference::Field field(v);
    switch (s.mode) {
        case scene::Mode::dvr:
            return reference::render_dvr(camera, tf, s, field);
        case scene::Mode::mip:
        case scene::Mode::minip:
        case scene::Mode::average: {
            const auto mode = s.mode == scene::Mode::mip     ? reference::ProjectionMode::maximum
                              : s.mode == scene::Mode::minip ? reference::ProjectionMode::minimum
                                                             : reference::ProjectionMode::average;
            return reference::render_projection(camera, tf, s, field, mode);
        }
        case scene::Mode::iso: {
            std::vector<reference::IsoSurface> surfaces;
            for (const auto& iso : s.isosurfaces) surfaces.push_back({iso.value, *iso.color, iso.opacity});
            reference::Shading shading;
            shading.model =
                s.shading == scene::Shading::phong ? reference::ShadingModel::phong : reference::ShadingModel::none;
            return reference::render_iso(camera, s, field, surfaces, shading).frame;
        }
    }
    return {};
}

struct Difference {
    double max_abs = 0.0;
    std::size_t over = 0;  // pixels with any channel off by more than the tolerance
    std::size_t nonfinite = 0;
};

Difference difference(const Frame& gpu, const Frame& ref, double tolerance) {
    Difference d;
    for (std::size_t i = 0; i < gpu.rgba.size(); ++i) {
        bool over = false;
        for (int c = 0; c < 4; ++c) {
            if (!std::isfinite(gpu.rgba[i][c])) {
                ++d.nonfinite;
                continue;
            }
            const double e = std::abs(double(gpu.rgba[i][c]) - double(ref.rgba[i][c]));
            d.max_abs = std::max(d.max_abs, e);
            over = over || e > tolerance;
        }
        d.over += over;
    }
    return d;
}

// What each mode is held to against the exact reference. dvr and average: the quadrature's own error at
// step 0.25 (midpoint and trapezoid rules, second order) on these fields, the rough ones included;
// mip and minip: float rounding of exact extremes; iso: shading at float resolution (a pixel whose ray
// grazes a surface may flip, see `allowed_over`).
double tolerance_of(scene::Mode mode) {
    switch (mode) {
        case scene::Mode::dvr:
        case scene::Mode::average:
            return 5e-3;
        case scene::Mode::mip:
        case scene::Mode::minip:
            return 1e-5;
        case scene::Mode::iso:
            return 1e-3;
    }
    return 0.0;
}

class HardCase : public GpuTest {
protected:
    // Renders on the GPU and by the reference, and holds the GPU to it: every pixel finite, at most
    // `allowed_over` pixels off by more than the mode's tolerance (times `loosen`, where a case says why).
    Difference expect_matches_reference(const volume::Volume& v, const scene::TransferFunction& tf,
                                        const scene::RenderSettings& s, const scene::Camera& camera,
                                        const std::string& what, std::size_t allowed_over = 0, double loosen = 1) {
        const Frame gpu = render(v, tf, s, camera);
        const Frame ref = reference_frame(v, tf, s, camera);
        const double tolerance = tolerance_of(s.mode) * loosen;
        const Difference d = difference(gpu, ref, tolerance);
        EXPECT_EQ(d.nonfinite, 0u) << what << " (" << scene::to_string(s.mode) << ")";
        EXPECT_LE(d.over, allowed_over) << what << " (" << scene::to_string(s.mode) << "): worst " << d.max_abs
                                        << ", tolerance " << tolerance;
        return d;
    }
};

// ------------------------------------------------------------------------------------ distant cameras

TEST_F(HardCase, DistantCamerasKeepTheVolume) {
    // The same 32^3 volume framed from distance d along an oblique axis, the fov shrinking with it: every
    // distance renders as well as the nearest, in every mode.
    const volume::Volume v = blobs(32);
    const glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 0.7, 0.4));
    for (const scene::Mode mode : kAllModes) {
        const scene::RenderSettings s = settings_for(mode, 24, 0.5);
        for (double d : {1e2, 1e4, 1e6, 1e8, 1e10}) {
            const double fov = 2.0 * std::atan(24.0 / d) * 180.0 / M_PI;
            expect_matches_reference(v, ramp_tf(0.0, 1.0), s,
                                     looking(d * axis, {0, 0, 0}, scene::Projection::perspective, fov),
                                     "perspective at distance " + std::to_string(d), mode == scene::Mode::iso ? 2 : 0);
        }
        expect_matches_reference(v, ramp_tf(0.0, 1.0), s,
                                 looking(1e8 * axis, {0, 0, 0}, scene::Projection::orthographic, 48.0),
                                 "orthographic at distance 1e8", mode == scene::Mode::iso ? 2 : 0);
    }
}

// ------------------------------------------------------------------------------- boxes, eyes, chords

TEST_F(HardCase, RaysInFacesAlongEdgesAndThroughCorners) {
    // 17 x 17 pixels over an orthographic height of 17 on a 16^3 box: pixel centres at -8 .. 8, so the
    // outer rows and columns lie exactly in the faces and the corner pixels along the edges.
    const volume::Volume v = blobs(16);
    for (const scene::Mode mode : kAllModes) {
        const scene::RenderSettings s = settings_for(mode, 17, 0.5);
        for (const glm::dvec3 eye : {glm::dvec3(0, 0, 40), glm::dvec3(40, 0, 0), glm::dvec3(0, -40, 0)})
            expect_matches_reference(v, ramp_tf(0.0, 1.0), s,
                                     looking(eye, {0, 0, 0}, scene::Projection::orthographic, 17.0),
                                     "axis-aligned rays on faces and edges", mode == scene::Mode::iso ? 2 : 0);
    }
}

TEST_F(HardCase, EyesInsideOnAFaceAndOnACorner) {
    const volume::Volume v = blobs(16);
    struct Eye {
        glm::dvec3 eye, target;
        const char* what;
    };
    const Eye eyes[] = {{{1, 2, 0.5}, {-3, -2, 0}, "inside"},
                        {{8, 0.3, 0.2}, {0, 0, 0}, "on a face, looking in"},
                        {{8, 8, 8}, {0, 0, 0}, "on a corner, looking in"},
                        {{0.5, -8, 0.2}, {0, -20, 0}, "on a face, looking out"}};
    for (const scene::Mode mode : kAllModes) {
        const scene::RenderSettings s = settings_for(mode, 24, 0.5);
        for (const Eye& e : eyes)
            expect_matches_reference(v, ramp_tf(0.0, 1.0), s,
                                     looking(e.eye, e.target, scene::Projection::perspective, 60), e.what,
                                     mode == scene::Mode::iso ? 3 : 0);
    }
}

TEST_F(HardCase, AChordOfLengthZeroContributesNothing) {
    // An eye exactly on a face looking straight out, orthographic rays in that face's plane pointing away:
    // every chord is a point, every mode shows the background alone.
    const volume::Volume v = float_volume({8, 8, 8}, glm::dvec3(1.0), [](auto, auto, auto) { return 1.0; });
    scene::TransferFunction tf = ramp_tf(0.0, 1.0);
    for (const scene::Mode mode : kAllModes) {
        const scene::RenderSettings s = settings_for(mode, 8, 0.5);
        for (const auto& camera : {looking({4, 0.5, 0.25}, {10, 0.5, 0.25}, scene::Projection::perspective, 30),
                                   looking({4, 0, 0}, {5, 0, 0}, scene::Projection::orthographic, 4)}) {
            const Frame f = render(v, tf, s, camera);
            for (const glm::vec4& px : f.rgba) EXPECT_EQ(px, glm::vec4(s.background)) << scene::to_string(mode);
        }
    }
}

TEST_F(HardCase, TinyAndSkewedVolumes) {
    // `loosen`: a box 8000 long and 8 wide holds float positions to 5e-4 of a voxel of its short axes.
    struct Shape {
        std::array<std::int64_t, 3> dims;
        glm::dvec3 spacing;
        double loosen = 1;
    };
    const Shape shapes[] = {{{1, 1, 1}, {1, 1, 1}},       {{2, 1, 1}, {1, 1, 1}},
                            {{1000, 3, 2}, {1, 1, 1}},    {{8, 8, 8}, {1000, 1, 1}, 100},
                            {{8, 8, 8}, {1e-3, 1, 1e-3}}, {{4, 4, 4}, {1e-9, 1e-9, 1e-9}}};
    for (const Shape& shape : shapes) {
        const volume::Volume v =
            float_volume(shape.dims, shape.spacing, [](std::int64_t i, std::int64_t j, std::int64_t k) {
                return 0.5 + 0.4 * std::sin(0.35 * double(i) + 0.65 * double(j) - 0.45 * double(k));
            });
        const glm::dvec3 extent = v.extent();
        const double size = glm::length(extent);
        for (const scene::Mode mode : kAllModes) {
            scene::RenderSettings s = settings_for(mode, 16, 0.5);
            // A step of 0.25 of the smallest spacing across the longest axis: keep the ray within the
            // kernel's step limit on the skewed boxes.
            if (mode == scene::Mode::dvr)
                s.step = std::max(0.25,
                                  2.0 * size / std::min({shape.spacing.x, shape.spacing.y, shape.spacing.z}) / 60000.0);
            const std::string what = std::to_string(shape.dims[0]) + "x" + std::to_string(shape.dims[1]) + "x" +
                                     std::to_string(shape.dims[2]) + " spacing " + std::to_string(shape.spacing.x);
            scene::TransferFunction tf = ramp_tf(0.0, 1.0);
            tf.opacity_unit = size / 8.0;  // the same optical depth whatever the box's size
            expect_matches_reference(
                v, tf, s, looking(glm::dvec3(1.1, 0.8, 0.6) * size, {0, 0, 0}, scene::Projection::perspective, 50),
                what, mode == scene::Mode::iso ? 3 : 0, shape.loosen);
        }
    }
}

// ------------------------------------------------------------------------------------- surfaces

// Orthographic, straight down z through every voxel centre of an n x n layer.
scene::Camera down_the_centres(std::int64_t n) {
    scene::Camera c = looking({0, 0, 100}, {0, 0, 0}, scene::Projection::orthographic, double(n));
    c.up = {0, 1, 0};
    return c;
}

TEST_F(HardCase, ATouchIsNoSurfaceAndAPlateauIsInside) {
    // A lone voxel of 200 in zeros, isovalue 200: the field reaches 200 at one point only.
    const volume::Volume lone =
        make_volume<std::uint8_t>({9, 9, 9}, glm::dvec3(1.0), VoxelType::uint8,
                                  [](auto i, auto j, auto k) { return i == 4 && j == 4 && k == 4 ? 200 : 0; });
    scene::RenderSettings s = settings_for(scene::Mode::iso, 9, 200);
    for (const auto& camera :
         {down_the_centres(9), looking({20, 13, 7}, {0, 0, 0}, scene::Projection::perspective, 30)}) {
        const Frame f = render(lone, ramp_tf(0, 255), s, camera);
        for (const glm::vec4& px : f.rgba) EXPECT_EQ(px, glm::vec4(s.background)) << "a touch shows a surface";
    }
    // A constant volume has no surface, whatever its value, from any side.
    const volume::Volume constant =
        make_volume<std::uint8_t>({16, 16, 16}, glm::dvec3(1.0), VoxelType::uint8, [](auto, auto, auto) { return 7; });
    s = settings_for(scene::Mode::iso, 64, 7);
    for (const glm::dvec3 eye : {glm::dvec3(0, 0, 40), glm::dvec3(30, -20, 11), glm::dvec3(3, 1, 2)}) {
        const Frame f =
            render(constant, ramp_tf(0, 255), s, looking(eye, {0, 0, 0}, scene::Projection::perspective, 50));
        for (const glm::vec4& px : f.rgba) EXPECT_EQ(px, glm::vec4(s.background)) << "constant 7 at isovalue 7";
    }
    // A 0/1 mask at isovalue 1 shows its boundary, as the reference (and marching cubes) does.
    const volume::Volume mask = make_volume<std::uint8_t>(
        {12, 12, 12}, glm::dvec3(1.0), VoxelType::uint8,
        [](auto i, auto j, auto k) { return i >= 3 && i < 8 && j >= 4 && j < 9 && k >= 2 && k < 10 ? 1 : 0; });
    s = settings_for(scene::Mode::iso, 48, 1);
    for (const auto& camera :
         {down_the_centres(12), looking({25, -18, 14}, {0, 0, 0}, scene::Projection::perspective, 35)}) {
        const Frame f = render(mask, ramp_tf(0, 1), s, camera);
        std::size_t hits = 0;
        for (const glm::vec4& px : f.rgba) hits += px != glm::vec4(s.background);
        EXPECT_GT(hits, 100u) << "the mask at 1 shows no boundary";
        expect_matches_reference(mask, ramp_tf(0, 1), s, camera, "0/1 mask at isovalue 1", 4);
    }
}

TEST_F(HardCase, IsovaluesAtTheDataMinimumMaximumAndVoxelValues) {
    const volume::Volume v = make_volume<std::int16_t>(
        {10, 10, 10}, glm::dvec3(1.0), VoxelType::int16,
        [](auto i, auto j, auto k) { return double((i * 37 + j * 11 + k * 5) % 23) * 100.0 - 1000.0; });
    for (double isovalue : {v.min_value, v.max_value, 300.0, -1000.0 + 1100.0, 0.5 * (v.min_value + v.max_value)}) {
        const scene::RenderSettings s = settings_for(scene::Mode::iso, 32, isovalue);
        expect_matches_reference(v, ramp_tf(v.min_value, v.max_value), s,
                                 looking({24, -17, 13}, {0, 0, 0}, scene::Projection::perspective, 40),
                                 "isovalue " + std::to_string(isovalue), 6);
    }
}

TEST_F(HardCase, NormalsHoldAtExtremeMagnitudes) {
    // Blobs scaled by 1e-22 and by 1e19, the isovalue with them: the same normals as at scale 1.
    for (double scale : {1e-22, 1.0, 1e19}) {
        const volume::Volume v = blobs(24, scale);
        scene::RenderSettings s = settings_for(scene::Mode::iso, 32, 0.5 * scale);
        expect_matches_reference(v, ramp_tf(0.0, scale), s,
                                 looking({30, -20, 15}, {0, 0, 0}, scene::Projection::perspective, 35),
                                 "blobs times " + std::to_string(scale), 3);
    }
    // A block of 2e19 in zeros: every hit has a unit normal.
    const volume::Volume block = float_volume({12, 12, 12}, glm::dvec3(1.0), [](auto i, auto j, auto k) {
        return i > 3 && i < 8 && j > 3 && j < 8 && k > 3 && k < 8 ? 2e19 : 0.0;
    });
    scene::RenderSettings s = settings_for(scene::Mode::iso, 32, 1e19);
    const Frame f =
        render(block, ramp_tf(0.0, 2e19), s, looking({20, -15, 11}, {0, 0, 0}, scene::Projection::perspective, 35));
    std::size_t hits = 0;
    for (std::size_t i = 0; i < f.rgba.size(); ++i) {
        if (!std::isfinite(f.aovs.at("Z")[i])) continue;
        ++hits;
        const glm::dvec3 n(f.aovs.at("N.X")[i], f.aovs.at("N.Y")[i], f.aovs.at("N.Z")[i]);
        EXPECT_NEAR(glm::length(n), 1.0, 1e-5) << "pixel " << i;
    }
    EXPECT_GT(hits, 50u);
    expect_matches_reference(block, ramp_tf(0.0, 2e19), s,
                             looking({20, -15, 11}, {0, 0, 0}, scene::Projection::perspective, 35), "a block of 2e19",
                             3);
}

TEST_F(HardCase, ZeroGradientsFaceTheViewer) {
    // A checkerboard cell: the trilinear field is 0.5 with zero gradient at its centre (a saddle), where
    // rays through it hit isovalue 0.5. Shading there stays finite and agrees with the reference.
    const volume::Volume v =
        float_volume({2, 2, 2}, glm::dvec3(1.0), [](auto i, auto j, auto k) { return double((i + j + k) % 2); });
    const scene::RenderSettings s = settings_for(scene::Mode::iso, 15, 0.5);
    expect_matches_reference(v, ramp_tf(0, 1), s, looking({0, 0, 10}, {0, 0, 0}, scene::Projection::orthographic, 2.0),
                             "checkerboard saddle", 4);
}

// ------------------------------------------------------------------------------- transfer functions

TEST_F(HardCase, ANarrowSpikeIsExactWhereTheValueIsKnown) {
    // A volume of 128s in every integer type and in float, a spike TF of half-width w at 128: MIP and MinIP
    // know the value exactly and show the spike's full height; DVR's table keeps its half-entry bound.
    std::vector<volume::Volume> volumes;
    volumes.push_back(
        make_volume<std::uint8_t>({8, 8, 8}, glm::dvec3(1.0), VoxelType::uint8, [](auto, auto, auto) { return 128; }));
    volumes.push_back(
        make_volume<std::int16_t>({8, 8, 8}, glm::dvec3(1.0), VoxelType::int16, [](auto, auto, auto) { return 128; }));
    volumes.push_back(make_volume<std::uint16_t>({8, 8, 8}, glm::dvec3(1.0), VoxelType::uint16,
                                                 [](auto, auto, auto) { return 128; }));
    volumes.push_back(float_volume({8, 8, 8}, glm::dvec3(1.0), [](auto, auto, auto) { return 128.0; }));
    for (const volume::Volume& v : volumes)
        for (double w : {1e-2, 1e-4, 1e-6}) {  // every other decade: 48 renderers, not 80
            scene::TransferFunction spike;
            spike.points = {{128 - w, {0, 0, 0}, 0}, {128, {1, 1, 1}, 1}, {128 + w, {0, 0, 0}, 0}};
            for (const scene::Mode mode : {scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
                const scene::RenderSettings s = settings_for(mode, 8, 0);
                const Frame f = render(v, spike, s, down_the_centres(8));
                for (const glm::vec4& px : f.rgba)
                    EXPECT_EQ(px, glm::vec4(1.0f)) << scene::to_string(mode) << " " << to_string(v.type) << " w " << w;
            }
            expect_matches_reference(v, spike, settings_for(scene::Mode::dvr, 8, 0), down_the_centres(8),
                                     "spike of half-width " + std::to_string(w));
        }
}

TEST_F(HardCase, ATransferFunctionNarrowerThanDoublesIsAStepAtItsLastPoint) {
    // [[0, transparent], [1e-40, opaque]]: zeros lie below 1e-40 and stay transparent in every mode.
    const volume::Volume zeros = float_volume({8, 8, 8}, glm::dvec3(1.0), [](auto, auto, auto) { return 0.0; });
    scene::TransferFunction tf;
    tf.points = {{0, {0, 0, 0}, 0}, {1e-40, {1, 1, 1}, 1}};
    for (const scene::Mode mode : {scene::Mode::dvr, scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        const scene::RenderSettings s = settings_for(mode, 8, 0);
        const Frame f = render(zeros, tf, s, down_the_centres(8));
        for (const glm::vec4& px : f.rgba) EXPECT_EQ(px, glm::vec4(s.background)) << scene::to_string(mode);
    }
}

// ------------------------------------------------------------------------------------------ media

TEST_F(HardCase, ThinAndThickMediaKeepTheirOpacity) {
    // A homogeneous box crossed by 64-unit chords, alpha a per unit length: opacity 1 - (1 - a)^64 exactly.
    // Thin fog keeps its opacity to float's relative precision (its colour with it: premultiplied colour
    // never exceeds alpha); opaque media give alpha 1 and T >= 0, never NaN.
    const volume::Volume v = float_volume({64, 64, 64}, glm::dvec3(1.0), [](auto, auto, auto) { return 1.0; });
    for (double a : {1e-9, 4e-8, 1e-7, 1e-6, 1e-4, 0.5, 0.999}) {
        scene::TransferFunction tf;
        tf.points = {{0, {1, 1, 1}, a}, {1, {1, 1, 1}, a}};
        tf.opacity_unit = 1.0;
        scene::RenderSettings s = settings_for(scene::Mode::dvr, 4, 0);
        s.background = {0, 0, 0, 0};
        s.aovs.transmittance = true;
        const Frame f = render(v, tf, s, down_the_centres(64));
        const double exact = -std::expm1(64.0 * std::log1p(-a));
        for (std::size_t i = 0; i < f.rgba.size(); ++i) {
            const glm::vec4 px = f.rgba[i];
            EXPECT_NEAR(double(px.a), exact, 1e-5 * exact) << "alpha per unit " << a;
            EXPECT_NEAR(double(px.r), exact, 1e-5 * exact) << "alpha per unit " << a;
            EXPECT_LE(px.r, px.a * (1.0f + 1e-6f));
            const float t = f.aovs.at("T")[i];
            EXPECT_GE(t, 0.0f);
            EXPECT_NEAR(double(t), 1.0 - exact, 1e-7 + 1e-5 * (1.0 - exact)) << "alpha per unit " << a;
        }
    }
    // Extinction from 1e-6 to 1e4 per voxel, on data with structure: T in [0, 1] and every pixel finite
    // throughout; against the reference up to 1 per voxel (beyond, a step of 0.25 voxel resolves an
    // opaque surface only to its own length, which is the march's error, not a numerical one).
    const volume::Volume b = blobs(16);
    for (double kappa : {1e-6, 1e-3, 1.0, 1e2, 1e4}) {
        scene::TransferFunction tf = ramp_tf(0.0, 1.0);
        for (auto& p : tf.points) p.alpha = p.alpha > 0 ? 0.5 : 0.0;
        tf.opacity_unit = std::log(2.0) / kappa;  // kappa per voxel where alpha is 1/2
        scene::RenderSettings s = settings_for(scene::Mode::dvr, 16, 0);
        s.aovs.transmittance = true;
        const scene::Camera camera = looking({20, -14, 9}, {0, 0, 0}, scene::Projection::perspective, 45);
        const Frame f = render(b, tf, s, camera);
        for (const float t : f.aovs.at("T")) EXPECT_TRUE(t >= 0.0f && t <= 1.0f) << "kappa " << kappa;
        for (const glm::vec4& px : f.rgba)
            for (int c = 0; c < 4; ++c) EXPECT_TRUE(std::isfinite(px[c])) << "kappa " << kappa;
        if (kappa <= 1.0)
            expect_matches_reference(b, tf, s, camera, "extinction " + std::to_string(kappa) + " per voxel");
    }
}

// ------------------------------------------------------------------------------------------ data

TEST_F(HardCase, SixteenBitDataOverItsFullRange) {
    for (VoxelType type : {VoxelType::int16, VoxelType::uint16}) {
        const bool is_signed = type == VoxelType::int16;
        auto value = [=](std::int64_t i, std::int64_t j, std::int64_t k) {
            const double u = double((i * 7 + j * 13 + k * 3) % 32) / 31.0;  // 0 .. 1 with both ends
            return is_signed ? -32768.0 + u * 65535.0 : u * 65535.0;
        };
        const volume::Volume v = is_signed ? make_volume<std::int16_t>({12, 12, 12}, glm::dvec3(1.0), type, value)
                                           : make_volume<std::uint16_t>({12, 12, 12}, glm::dvec3(1.0), type, value);
        for (const scene::Mode mode : kAllModes) {
            const scene::RenderSettings s = settings_for(mode, 16, 0.5 * (v.min_value + v.max_value));
            expect_matches_reference(v, ramp_tf(v.min_value, v.max_value), s,
                                     looking({22, -16, 12}, {0, 0, 0}, scene::Projection::perspective, 40),
                                     std::string(to_string(type)) + " full range", mode == scene::Mode::iso ? 3 : 0);
        }
    }
}

TEST_F(HardCase, FloatDataNearItsLimits) {
    // Values near the largest volcast accepts (1e30) and near the smallest normal float.
    for (double scale : {1e29, 1e-37}) {
        const volume::Volume v = blobs(16, scale);
        for (const scene::Mode mode : kAllModes) {
            const scene::RenderSettings s = settings_for(mode, 16, 0.5 * scale);
            expect_matches_reference(v, ramp_tf(0.0, scale), s,
                                     looking({22, -16, 12}, {0, 0, 0}, scene::Projection::perspective, 40),
                                     "blobs times " + std::to_string(scale), mode == scene::Mode::iso ? 3 : 0);
        }
    }
}

// ------------------------------------------------------------------------------------------ paths

TEST(HardPaths, AntipodalKeyframesAreRefusedAtTheirFrameRepeatedOnesHold) {
    scene::Scene sc;
    sc.render.width = sc.render.height = 8;
    auto key = [](std::int64_t frame, glm::dvec3 eye) {
        scene::Keyframe k;
        k.frame = frame;
        k.camera.eye = eye;
        k.camera.up = {0, 0, 1};
        return k;
    };
    for (const auto interpolation : {scene::Interpolation::smooth, scene::Interpolation::linear}) {
        scene::Animation animation;
        animation.interpolation = interpolation;
        // Antipodal eyes: the path from one to the other runs through the target, where no camera exists.
        // That frame is named, not rendered as NaN.
        animation.frames = 11;
        animation.keyframes = {key(0, {10, 0, 0}), key(10, {-10, 0, 0})};
        sc.animation = animation;
        try {
            scene::check_camera_path(sc);
            ADD_FAILURE() << "an eye passing through the target was accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("at frame 5"), std::string::npos) << e.what();
        }
        // Half a turn through a point beside the target, a repeated camera, and a view nearly along up.
        animation.frames = 31;
        animation.keyframes = {key(0, {10, 0, 0}), key(5, {0, 10, 0}), key(10, {-10, 0, 0}), key(20, {-10, 0, 0}),
                               key(30, {0, 0.001, 10})};
        sc.animation = animation;
        scene::check_camera_path(sc);
        for (std::int64_t frame = 0; frame <= 30; ++frame) {
            const scene::Camera c = scene::camera_at(sc, frame);
            const glm::dvec3 forward = c.target - c.eye;
            ASSERT_TRUE(std::isfinite(glm::length(forward)) && glm::length(forward) > 0) << "frame " << frame;
            ASSERT_TRUE(std::isfinite(glm::length(c.up))) << "frame " << frame;
            EXPECT_GT(glm::length(glm::cross(glm::normalize(forward), glm::normalize(c.up))), 1e-9)
                << "frame " << frame;
        }
    }
}

}  // namespace
