// The reference renderer against closed forms. Each expected value below is computed here from the
// contract, not from the reference's own pieces (except where a test says it builds on an earlier one).
#include "reference.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <random>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "core/error.h"

namespace volcast::reference {
namespace {

using scene::Camera;
using scene::ControlPoint;
using scene::Projection;
using scene::RenderSettings;
using scene::TransferFunction;

// A float32 volume built by hand; `fn` gets the voxel centre in world coordinates.
volume::Volume make_volume(std::array<std::int64_t, 3> dims, glm::dvec3 spacing,
                           const std::function<double(glm::dvec3)>& fn) {
    volume::Volume v;
    v.dims = dims;
    v.spacing = spacing;
    v.type = VoxelType::float32;
    v.origin = "test";
    const glm::dvec3 extent = glm::dvec3(dims[0], dims[1], dims[2]) * spacing;
    v.voxels.resize(std::size_t(dims[0] * dims[1] * dims[2]) * sizeof(float));
    std::size_t n = 0;
    for (std::int64_t k = 0; k < dims[2]; ++k)
        for (std::int64_t j = 0; j < dims[1]; ++j)
            for (std::int64_t i = 0; i < dims[0]; ++i, ++n) {
                const glm::dvec3 centre = -extent / 2.0 + (glm::dvec3(i, j, k) + 0.5) * spacing;
                const float f = float(fn(centre));
                std::memcpy(v.voxels.data() + n * sizeof f, &f, sizeof f);
            }
    return v;
}

// One colour, reached with alpha `a` at data value 1 (and at every value >= 1).
TransferFunction flat_tf(glm::dvec3 rgb, double a, double opacity_unit) {
    TransferFunction tf;
    tf.points = {ControlPoint{0.0, glm::dvec3(0.0), 0.0}, ControlPoint{1.0, rgb, a}};
    tf.opacity_unit = opacity_unit;
    return tf;
}

// The alpha that gives extinction kappa (per world length) for a given opacity unit.
double alpha_for(double kappa, double unit) { return -std::expm1(-kappa * unit); }

Camera looking(glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up, Projection projection) {
    Camera c;
    c.eye = eye;
    c.target = target;
    c.up = up;
    c.projection = projection;
    return c;
}

void expect_vec_near(glm::dvec3 a, glm::dvec3 b, double tol) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}

// ---------------------------------------------------------------------------------------------- pixel rays

TEST(PixelRay, PerspectiveMatchesTheContractFormula) {
    // W=4, H=2, fov 90: tan = 1, aspect = 2. forward +y, right +x, true_up +z.
    Camera cam = looking({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, Projection::perspective);
    cam.fov_y_degrees = 90;
    const Ray r00 = pixel_ray(cam, 4, 2, 0, 0);   // u = (0.25 - 1) * 2 = -1.5, v = 0.5
    expect_vec_near(r00.origin, {0, -5, 0}, 0);
    expect_vec_near(r00.direction, glm::normalize(glm::dvec3(-1.5, 1, 0.5)), 1e-15);
    const Ray r31 = pixel_ray(cam, 4, 2, 3, 1);   // u = 0.75 * 2 = 1.5, v = -0.5
    expect_vec_near(r31.direction, glm::normalize(glm::dvec3(1.5, 1, -0.5)), 1e-15);
    const Ray r21 = pixel_ray(cam, 4, 2, 2, 1);   // u = 0.25 * 2 = 0.5, v = -0.5
    expect_vec_near(r21.direction, glm::normalize(glm::dvec3(0.5, 1, -0.5)), 1e-15);
}

TEST(PixelRay, OrthographicOffsetsTheOrigin) {
    Camera cam = looking({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 2;   // half height 1
    const Ray r00 = pixel_ray(cam, 4, 2, 0, 0);   // u' = -0.75 * 2 * 1 = -1.5, v' = 0.5
    expect_vec_near(r00.origin, {-1.5, -5, 0.5}, 1e-15);
    expect_vec_near(r00.direction, {0, 1, 0}, 0);
    const Ray r31 = pixel_ray(cam, 4, 2, 3, 1);
    expect_vec_near(r31.origin, {1.5, -5, -0.5}, 1e-15);
}

TEST(PixelRay, ObliqueCameraBasisIsOrthonormalAndCentredOnForward) {
    // A tilted up vector: true_up must be re-orthogonalised, and a 1x1 image looks straight forward.
    Camera cam = looking({1, 2, 3}, {0, 0, 0}, {0.3, 0, 1}, Projection::perspective);
    const glm::dvec3 forward = glm::normalize(glm::dvec3(-1, -2, -3));
    expect_vec_near(pixel_ray(cam, 1, 1, 0, 0).direction, forward, 1e-15);
    // Pixel (2, 0) of a 3x3 image at fov 90: u = (5/3 - 1) * tan 45 = 2/3, v = 2/3.
    cam.fov_y_degrees = 90;
    const glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(0.3, 0, 1)));
    const glm::dvec3 up = glm::cross(right, forward);
    EXPECT_NEAR(glm::dot(up, forward), 0, 1e-15);
    EXPECT_GT(glm::dot(up, glm::dvec3(0.3, 0, 1)), 0);
    expect_vec_near(pixel_ray(cam, 3, 3, 2, 0).direction,
                    glm::normalize(forward + (2.0 / 3) * right + (2.0 / 3) * up), 1e-15);
}

TEST(PixelRay, DegenerateCamerasAreErrors) {
    EXPECT_THROW(pixel_ray(looking({0, 0, 5}, {0, 0, 0}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0),
                 InputError);
    EXPECT_THROW(pixel_ray(looking({1, 1, 1}, {1, 1, 1}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0),
                 InputError);
    EXPECT_NO_THROW(pixel_ray(looking({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0));
}

// ---------------------------------------------------------------------------------------------- the chord

TEST(BoxChord, ThroughParallelInsideAndBehind) {
    const glm::dvec3 extent(2, 4, 6);
    Chord c = box_chord({{-10, 0, 0}, {1, 0, 0}}, extent);
    EXPECT_DOUBLE_EQ(c.t0, 9);
    EXPECT_DOUBLE_EQ(c.t1, 11);
    EXPECT_TRUE(box_chord({{-10, 2.5, 0}, {1, 0, 0}}, extent).empty());    // parallel, outside in y
    c = box_chord({{0.25, 0, 0}, {1, 0, 0}}, extent);                       // starts inside: t0 = 0
    EXPECT_EQ(c.t0, 0);
    EXPECT_DOUBLE_EQ(c.t1, 0.75);
    EXPECT_TRUE(box_chord({{10, 0, 0}, {1, 0, 0}}, extent).empty());       // box behind the ray
    c = box_chord({{0, 0, -10}, glm::normalize(glm::dvec3(0.05, 0.1, 1))}, extent);
    EXPECT_NEAR(c.length(), 6 * std::sqrt(1.0125), 1e-13);                    // enters z=-3, leaves z=+3
}

TEST(BoxChord, ClosedBoxKeepsFacesAndEdges) {
    const glm::dvec3 extent(2, 2, 2);
    // In the face plane y = +1: inside, the whole width.
    Chord c = box_chord({{-5, 1, 0}, {1, 0, 0}}, extent);
    EXPECT_FALSE(c.empty());
    EXPECT_DOUBLE_EQ(c.length(), 2);
    // Along the edge y = +1, z = -1.
    EXPECT_DOUBLE_EQ(box_chord({{-5, 1, -1}, {1, 0, 0}}, extent).length(), 2);
    // Just off the face: nothing.
    EXPECT_TRUE(box_chord({{-5, 1 + 1e-12, 0}, {1, 0, 0}}, extent).empty());
    // Through the edge x = 1, y = 1 only, diagonally: a zero-length chord.
    c = box_chord({{0, 2, 0}, glm::normalize(glm::dvec3(1, -1, 0))}, extent);
    EXPECT_FALSE(c.empty());
    EXPECT_NEAR(c.length(), 0, 1e-15);
}

// ------------------------------------------------------------------------------------ transfer function

TEST(TransferFunction, InterpolatesAndClampsOutside) {
    TransferFunction tf;
    tf.points = {ControlPoint{10, {1, 0, 0}, 0.2}, ControlPoint{20, {0, 2, 0}, 0.6}};
    Classified c = classify(tf, 12.5);
    expect_vec_near(c.rgb, {0.75, 0.5, 0}, 1e-15);
    EXPECT_NEAR(c.alpha, 0.3, 1e-15);
    c = classify(tf, -100);
    expect_vec_near(c.rgb, {1, 0, 0}, 0);
    EXPECT_EQ(c.alpha, 0.2);
    c = classify(tf, 1e9);
    expect_vec_near(c.rgb, {0, 2, 0}, 0);
    EXPECT_EQ(c.alpha, 0.6);
}

TEST(TransferFunction, EqualValuesMakeARightContinuousStep) {
    TransferFunction tf;
    tf.points = {ControlPoint{0, {1, 1, 1}, 0.1}, ControlPoint{5, {1, 1, 1}, 0.1},
                 ControlPoint{5, {0, 0, 3}, 0.9}, ControlPoint{10, {0, 0, 3}, 0.9}};
    EXPECT_EQ(classify(tf, 4.999999).alpha, 0.1);
    EXPECT_EQ(classify(tf, 5).alpha, 0.9);
    expect_vec_near(classify(tf, 5).rgb, {0, 0, 3}, 0);
    EXPECT_EQ(classify(tf, 5.000001).alpha, 0.9);
    expect_vec_near(classify(tf, 4.5).rgb, {1, 1, 1}, 0);
}

TEST(TransferFunction, ExtinctionFromAlphaWithTheClamp) {
    TransferFunction tf;
    tf.points = {ControlPoint{0, {1, 1, 1}, 0.0}, ControlPoint{1, {1, 1, 1}, 1.0}};
    tf.opacity_unit = 0.25;
    EXPECT_NEAR(extinction(tf, 0.5), -std::log(0.5) / 0.25, 1e-14);
    EXPECT_EQ(extinction(tf, 0), 0);
    // a = 1 is clamped to 1 - 1e-6.
    EXPECT_NEAR(classify(tf, 1).alpha, 1 - 1e-6, 1e-18);
    EXPECT_NEAR(extinction(tf, 1), -std::log(1e-6) / 0.25, 1e-8);
    EXPECT_TRUE(std::isfinite(extinction(tf, 2)));
}

// ---------------------------------------------------------------------------------------- reconstruction

TEST(Field, TrilinearBetweenCentresClampedAtTheEdge) {
    // value = x + 2y + 3z is reproduced exactly by trilinear interpolation between centres.
    const auto vol = make_volume({4, 3, 5}, {0.5, 1, 2}, [](glm::dvec3 p) { return p.x + 2 * p.y + 3 * p.z; });
    const Field field(vol);
    EXPECT_DOUBLE_EQ(field.voxel(0, 0, 0), -0.75 - 2 - 12);
    EXPECT_NEAR(field.sample({0.1, -0.3, 1.7}), 0.1 - 0.6 + 5.1, 1e-6);   // float32 voxels
    // In the half-voxel margin the value is held at the outer centre (x centre at -0.75).
    EXPECT_NEAR(field.sample({-0.99, 0, 0}), -0.75, 1e-6);
    EXPECT_NEAR(field.sample({0, 0, 4.9}), 3 * 4, 1e-6);
}

TEST(Field, DecodesNativeTypesWithScaleAndOffset) {
    volume::Volume v;
    v.dims = {2, 1, 1};
    v.type = VoxelType::uint16;
    v.scale = 0.5;
    v.offset = -3;
    const std::uint16_t raw[2] = {10, 65535};
    v.voxels.resize(sizeof raw);
    std::memcpy(v.voxels.data(), raw, sizeof raw);
    const Field field(v);
    EXPECT_EQ(field.voxel(0, 0, 0), 2);
    EXPECT_EQ(field.voxel(1, 0, 0), 0.5 * 65535 - 3);
    v.voxels.pop_back();
    EXPECT_THROW(Field{v}, InputError);
}

// ----------------------------------------------------------------------------------- homogeneous closed form

// A 2 x 2 x 2 box of value 1, anisotropic voxels.
volume::Volume unit_box() { return make_volume({4, 8, 5}, {0.5, 0.25, 0.4}, [](glm::dvec3) { return 1.0; }); }

TEST(Homogeneous, OrthographicAcrossKappaDecades) {
    const Field field(unit_box());
    const glm::dvec3 rgb(0.9, 0.5, 2.0);
    for (double kappa : {1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0}) {
        const double unit = 0.01;   // reaches kappa = 100 with a = 1 - e^-1, far from the alpha clamp
        const TransferFunction tf = flat_tf(rgb, alpha_for(kappa, unit), unit);
        // Along y through the box: L = 2, including a ray in the face plane x = +1.
        for (double x : {0.0, 0.37, 1.0}) {
            double t_end = 0;
            const glm::dvec4 c = integrate_ray({{x, -5, 0.2}, {0, 1, 0}}, field, tf, {}, &t_end);
            const double expected = -std::expm1(-kappa * 2);
            for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[i], rgb[i] * expected, 1e-13 * rgb[i]) << kappa;
            EXPECT_NEAR(c.a, expected, 1e-13) << kappa;
            EXPECT_NEAR(t_end, std::exp(-kappa * 2), 1e-13) << kappa;
        }
    }
}

TEST(Homogeneous, PerspectivePixelsSeeTheirChord) {
    const Field field(unit_box());
    Camera cam = looking({0, 0, -6}, {0, 0, 0}, {0, 1, 0}, Projection::perspective);
    cam.fov_y_degrees = 20;
    RenderSettings settings;
    settings.width = 9;
    settings.height = 7;
    for (double kappa : {1e-3, 0.3, 7.0}) {
        const TransferFunction tf = flat_tf({1, 1, 1}, alpha_for(kappa, 0.05), 0.05);
        const Frame frame = render_dvr(cam, tf, settings, unit_box());
        int checked = 0;
        for (std::uint32_t py = 0; py < settings.height; ++py)
            for (std::uint32_t px = 0; px < settings.width; ++px) {
                const Ray r = pixel_ray(cam, settings.width, settings.height, px, py);
                // Rays that enter through z = -1 and leave through z = +1 have L = 2 / dz.
                const glm::dvec3 in = r.origin + (5 / r.direction.z) * r.direction;
                const glm::dvec3 out = r.origin + (7 / r.direction.z) * r.direction;
                if (std::max({std::abs(in.x), std::abs(in.y), std::abs(out.x), std::abs(out.y)}) > 1) continue;
                const double expected = -std::expm1(-kappa * 2 / r.direction.z);
                EXPECT_NEAR(frame.at(px, py).r, expected, 2e-7) << px << "," << py;   // float32 frame
                EXPECT_NEAR(integrate_ray(r, field, tf).a, expected, 1e-13);
                ++checked;
            }
        EXPECT_GE(checked, 9);
    }
}

TEST(Homogeneous, CameraInsideTheBoxStartsAtTheEye) {
    const Field field(unit_box());
    const TransferFunction tf = flat_tf({1, 0.5, 0.25}, alpha_for(3.0, 0.1), 0.1);
    Camera cam = looking({0.3, 0.1, -0.2}, {5, 0.1, -0.2}, {0, 0, 1}, Projection::perspective);
    RenderSettings settings;
    settings.width = settings.height = 1;   // the one pixel looks along forward: L = 1 - 0.3
    const Frame f = render_dvr(cam, tf, settings, unit_box());
    EXPECT_NEAR(f.at(0, 0).a, -std::expm1(-3.0 * 0.7), 1e-7);
    EXPECT_NEAR(f.at(0, 0).g, 0.5 * -std::expm1(-3.0 * 0.7), 1e-7);
    // Oblique from inside: towards the corner region, leaving through x = +1 first.
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 0.2, 0.1));
    const double L = 0.7 / d.x;
    EXPECT_NEAR(integrate_ray({{0.3, 0.1, -0.2}, d}, field, tf).a, -std::expm1(-3.0 * L), 1e-13);
}

TEST(Homogeneous, GrazingRaysInFacesAndEdgesAreInside) {
    const Field field(unit_box());
    const TransferFunction tf = flat_tf({1, 1, 1}, alpha_for(0.8, 1), 1);
    Camera cam = looking({-6, 1, 0}, {0, 1, 0}, {0, 0, 1}, Projection::orthographic);
    RenderSettings settings;
    settings.width = settings.height = 1;   // the single pixel's origin is the eye: in the plane y = +1
    settings.background = {0, 0, 0, 0};
    EXPECT_NEAR(render_dvr(cam, tf, settings, field).at(0, 0).a, -std::expm1(-0.8 * 2), 1e-7);
    // Along the edge y = +1, z = +1.
    EXPECT_NEAR(integrate_ray({{-6, 1, 1}, {1, 0, 0}}, field, tf).a, -std::expm1(-0.8 * 2), 1e-13);
    // A hair outside the face: nothing.
    EXPECT_EQ(integrate_ray({{-6, 1 + 1e-9, 0}, {1, 0, 0}}, field, tf).a, 0);
    // Grazing the edge x = 1, y = 1 at 45 degrees: a zero-length chord, no contribution, no NaN.
    const glm::dvec4 c = integrate_ray({{0, 2, 0}, glm::normalize(glm::dvec3(1, -1, 0))}, field, tf);
    EXPECT_NEAR(c.a, 0, 1e-12);
    EXPECT_TRUE(std::isfinite(c.r));
}

TEST(Homogeneous, BackgroundIsCompositedUnderAllFourChannels) {
    const TransferFunction tf = flat_tf({0.6, 0.2, 0.1}, alpha_for(0.5, 1), 1);
    Camera cam = looking({0, -6, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 4;
    RenderSettings settings;
    settings.width = 4;
    settings.height = 2;   // aspect 2: pixel centres at x = -3, -1, 1, 3 and z = +1, -1
    settings.background = {0.1, 0.2, 0.3, 0.4};
    const Frame f = render_dvr(cam, tf, settings, unit_box());
    const double T = std::exp(-0.5 * 2);   // x, z = +-1 are edges of the closed box: inside, L = 2
    for (std::uint32_t py : {0u, 1u}) {
        for (std::uint32_t px : {1u, 2u}) {
            const glm::vec4 c = f.at(px, py);
            EXPECT_NEAR(c.r, 0.6 * (1 - T) + T * 0.1, 1e-7);
            EXPECT_NEAR(c.g, 0.2 * (1 - T) + T * 0.2, 1e-7);
            EXPECT_NEAR(c.b, 0.1 * (1 - T) + T * 0.3, 1e-7);
            EXPECT_NEAR(c.a, 1 - T + T * 0.4, 1e-7);
        }
        for (std::uint32_t px : {0u, 3u}) {   // x = +-3 misses the box: exactly the background
            EXPECT_EQ(f.at(px, py), glm::vec4(0.1f, 0.2f, 0.3f, 0.4f));
        }
    }
}

TEST(Homogeneous, StepAndEarlyTerminationAreIgnored) {
    const auto vol = make_volume({6, 5, 4}, {1, 1, 1}, [](glm::dvec3 p) { return std::sin(p.x) + p.y * p.z; });
    TransferFunction tf;
    tf.points = {ControlPoint{-1, {0, 1, 0}, 0.0}, ControlPoint{2, {1, 0, 0}, 0.7}};
    Camera cam = looking({3, -9, 4}, {0, 0, 0}, {0, 0, 1}, Projection::perspective);
    RenderSettings a, b;
    a.width = b.width = a.height = b.height = 8;
    b.step = 3;
    b.early_termination = 0.9;
    const Frame fa = render_dvr(cam, tf, a, vol), fb = render_dvr(cam, tf, b, vol);
    EXPECT_EQ(fa.rgba, fb.rgba);
    float max_alpha = 0;
    for (const glm::vec4& c : fa.rgba) max_alpha = std::max(max_alpha, c.a);
    EXPECT_GT(max_alpha, 0.2f);   // rays that early termination would have cut did reach T < 0.9
}

// ---------------------------------------------------------------------------------- linear ramp closed forms

// value = x on a 16 x 4 x 3 grid, spacing 0.5: centres from -3.75 to 3.75, box x in [-4, 4].
volume::Volume ramp() { return make_volume({16, 4, 3}, {0.5, 0.5, 0.5}, [](glm::dvec3 p) { return p.x; }); }
constexpr double kRampCentre = 3.75;   // outermost centre; clamp-to-edge beyond it
constexpr double kRampHalf = 4.0;      // box half width in x

// Integral over x in [x1, x2] of -ln(1 - a(x)), a(x) = a0 + s (x - v0): with y = 1 - a, dx = -dy / s,
// it is (1/s) [y ln y - y] from y(x1) to y(x2).
double log_integral(double x1, double x2, double a0, double v0, double s) {
    auto G = [](double y) { return y * std::log(y) - y; };
    return (G(1 - (a0 + s * (x2 - v0))) - G(1 - (a0 + s * (x1 - v0)))) / s;
}

TEST(Ramp, LinearAlphaHasAClosedFormOpticalDepth) {
    const Field field(ramp());
    // Linear alpha over [-5, 5] (wider than the data, so no control point lies in the data range).
    const double a0 = 0.05, a1 = 0.85, v0 = -5, v1 = 5, s = (a1 - a0) / (v1 - v0), unit = 0.7;
    TransferFunction tf;
    tf.points = {ControlPoint{v0, {2, 1, 0.5}, a0}, ControlPoint{v1, {2, 1, 0.5}, a1}};
    tf.opacity_unit = unit;
    auto kappa = [&](double x) { return -std::log(1 - (a0 + s * (x - v0))) / unit; };
    // Optical depth per unit of x across the whole box: the two clamp margins are constant.
    const double tau_x = (kappa(-kRampCentre) + kappa(kRampCentre)) * (kRampHalf - kRampCentre) +
                         log_integral(-kRampCentre, kRampCentre, a0, v0, s) / unit;
    for (glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::dvec3(1, 0.1, -0.05), glm::dvec3(1, -0.1, 0.06)}) {
        d = glm::normalize(d);
        // Enters at x = -4 and leaves at x = +4 (the y, z excursions stay inside the 2 x 1.5 section).
        const glm::dvec3 origin = glm::dvec3(-4, 0.1, 0.05) - 3.0 * d / d.x;
        double t_end = 0;
        const glm::dvec4 c = integrate_ray({origin, d}, field, tf, {}, &t_end);
        const double tau = tau_x / d.x;
        EXPECT_NEAR(t_end, std::exp(-tau), 1e-13);
        EXPECT_NEAR(c.r, 2 * -std::expm1(-tau), 1e-13);
        EXPECT_NEAR(c.b, 0.5 * -std::expm1(-tau), 1e-13);
    }
}

// Integral over s in [a, b] of (p + q s) kappa exp(-kappa s).
double linear_emission(double p, double q, double kappa, double a, double b) {
    const double ea = std::exp(-kappa * a), eb = std::exp(-kappa * b);
    return (p + q * a) * ea - (p + q * b) * eb + (q / kappa) * (ea - eb);
}

TEST(Ramp, LinearColourUnderConstantAlphaWeighsEmissionByDepth) {
    const Field field(ramp());
    // Constant alpha (kappa fixed), red rising linearly with the value: emission must be weighted by
    // transmittance along the ray, so looking from -x and from +x give different, known answers.
    const double kappa = 0.4;
    TransferFunction tf;
    tf.points = {ControlPoint{-5, {0, 0, 0}, alpha_for(kappa, 1)}, ControlPoint{5, {1, 0, 0}, alpha_for(kappa, 1)}};
    auto red = [](double x) { return (std::clamp(x, -kRampCentre, kRampCentre) + 5) / 10; };
    for (double dir : {1.0, -1.0}) {
        // s from the entry face; x(s) = -dir*4 + dir*s. Three parts: margin, ramp, margin.
        const double m = kRampHalf - kRampCentre, L = 2 * kRampHalf;
        const double entry = red(-dir * kRampHalf), exit = red(dir * kRampHalf);
        double expected = linear_emission(entry, 0, kappa, 0, m);
        // On the ramp red = (x + 5)/10 with x = -dir*4 + dir*s: p + q s.
        expected += linear_emission((-dir * kRampHalf + 5) / 10, dir / 10, kappa, m, L - m);
        expected += linear_emission(exit, 0, kappa, L - m, L);
        const glm::dvec4 c = integrate_ray({{-dir * 10, 0.3, -0.2}, {dir, 0, 0}}, field, tf);
        EXPECT_NEAR(c.r, expected, 1e-13) << dir;
        EXPECT_NEAR(c.a, -std::expm1(-kappa * L), 1e-13);
        EXPECT_EQ(c.g, 0);
    }
    // The two directions differ (front-weighted), so a wrong weighting cannot pass both.
    EXPECT_GT(integrate_ray({{10, 0, 0}, {-1, 0, 0}}, field, tf).r - integrate_ray({{-10, 0, 0}, {1, 0, 0}}, field, tf).r,
              0.05);
}

TEST(Ramp, StepInsideACellIsFoundExactly) {
    const Field field(ramp());
    // Transparent below 1.1, alpha 0.6 from 1.1 on: the step lies inside a cell (centres at 0.75, 1.25).
    const double b = 1.1, unit = 0.5, kappa = -std::log(0.4) / unit;
    TransferFunction tf;
    tf.points = {ControlPoint{-5, {1, 1, 1}, 0}, ControlPoint{b, {1, 1, 1}, 0}, ControlPoint{b, {3, 2, 1}, 0.6},
                 ControlPoint{5, {3, 2, 1}, 0.6}};
    tf.opacity_unit = unit;
    for (glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(1, 0.07, 0.03))}) {
        const glm::dvec3 origin = glm::dvec3(-4, -0.2, 0.1) - 1.0 * d / d.x;
        const double L_above = (kRampHalf - b) / d.x;
        const glm::dvec4 c = integrate_ray({origin, d}, field, tf);
        EXPECT_NEAR(c.a, -std::expm1(-kappa * L_above), 1e-13);
        EXPECT_NEAR(c.r, 3 * -std::expm1(-kappa * L_above), 1e-12);
        // Looking back from +x: the same depth, the same answer.
        const glm::dvec4 back = integrate_ray({glm::dvec3(10, -0.2, 0.1), {-1, 0, 0}}, field, tf);
        EXPECT_NEAR(back.a, -std::expm1(-kappa * (kRampHalf - b)), 1e-13);
    }
}

TEST(Ramp, AlphaReachingOneIsClampedAndIntegratedAccurately) {
    const Field field(ramp());
    // Alpha rises to 1 at x = 2 and stays: kappa = -ln(1 - a) is near-singular there and clamped
    // to -ln(1e-6) beyond. A large opacity unit keeps the total depth moderate so the tail matters.
    const double unit = 40, v0 = -2, v1 = 2;
    TransferFunction tf;
    tf.points = {ControlPoint{v0, {1, 1, 1}, 0}, ControlPoint{v1, {1, 1, 1}, 1}};
    tf.opacity_unit = unit;
    const double s = 1 / (v1 - v0), x_cap = v0 + (1 - 1e-6) / s;   // where a reaches 1 - 1e-6
    const double tau = log_integral(v0, x_cap, 0, v0, s) / unit + (kRampHalf - x_cap) * -std::log(1e-6) / unit;
    double t_end = 0;
    integrate_ray({{-10, 0, 0}, {1, 0, 0}}, field, tf, {}, &t_end);
    EXPECT_NEAR(t_end, std::exp(-tau), 1e-12);
}

TEST(Ramp, SingleVoxelAxesAreConstantAlongThem) {
    // 8 x 1 x 1: the ramp in x; in y and z the single layer is held across the whole box.
    const auto vol = make_volume({8, 1, 1}, {1, 3, 2}, [](glm::dvec3 p) { return p.x; });
    const Field field(vol);
    const double a0 = 0.1, v0 = -5, s = 0.05, unit = 1;
    TransferFunction tf;
    tf.points = {ControlPoint{v0, {1, 1, 1}, a0}, ControlPoint{5, {1, 1, 1}, a0 + 10 * s}};
    auto kappa = [&](double x) { return -std::log(1 - (a0 + s * (x - v0))) / unit; };
    const double tau_x = (kappa(-3.5) + kappa(3.5)) * 0.5 + log_integral(-3.5, 3.5, a0, v0, s) / unit;
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, 0.3, -0.2));
    const glm::dvec3 origin = glm::dvec3(-4, -1.2, 0.8) - 2.0 * d / d.x;   // y, z stay within +-1.5, +-1
    double t_end = 0;
    integrate_ray({origin, d}, field, tf, {}, &t_end);
    EXPECT_NEAR(t_end, std::exp(-tau_x / d.x), 1e-13);
    // A 1 x 1 x 1 volume is a homogeneous box.
    const Field one(make_volume({1, 1, 1}, {2, 2, 2}, [](glm::dvec3) { return 1.0; }));
    const TransferFunction flat = flat_tf({1, 1, 1}, alpha_for(0.9, 1), 1);
    EXPECT_NEAR(integrate_ray({{0.5, -7, 0.2}, {0, 1, 0}}, one, flat).a, -std::expm1(-0.9 * 2), 1e-13);
}

// ------------------------------------------------------------------------------- general data: convergence

// Smooth random data with a TF holding a step, an alpha-1 point and rgb > 1.
struct RoughScene {
    volume::Volume vol;
    TransferFunction tf;
    RoughScene() {
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(0, 1);
        vol = make_volume({11, 9, 7}, {0.7, 1.0, 1.3}, [&](glm::dvec3) { return u(rng); });
        tf.points = {ControlPoint{0.1, {0, 0, 0}, 0}, ControlPoint{0.35, {1, 0.5, 0}, 0.4},
                     ControlPoint{0.5, {1, 0.5, 0}, 0.4}, ControlPoint{0.5, {0.2, 2.5, 1}, 0.95},
                     ControlPoint{0.8, {3, 1, 1}, 1.0}};
        tf.opacity_unit = 2.0;
    }
};

TEST(General, ConvergedAgainstForcedRefinement) {
    const RoughScene scene;
    const Field field(scene.vol);
    Options fine;
    fine.min_subdivisions = 16;
    fine.tolerance = 1e-15;
    fine.max_optical_depth = 0.25;
    Camera cam = looking({9, -14, 6}, {0.3, -0.2, 0.1}, {0, 0, 1}, Projection::perspective);
    double worst = 0;
    for (std::uint32_t py = 0; py < 12; ++py)
        for (std::uint32_t px = 0; px < 12; ++px) {
            const Ray r = pixel_ray(cam, 12, 12, px, py);
            const glm::dvec4 a = integrate_ray(r, field, scene.tf), b = integrate_ray(r, field, scene.tf, fine);
            for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
        }
    EXPECT_LT(worst, 1e-11);
    std::printf("default vs 16x refined, max |difference| in RGBA: %.3g\n", worst);
}

// A march with tiny steps, exact exponential per step (error O(h^2)): an independent route through
// Field::sample and classify, with no pieces, cubics or roots.
glm::dvec4 fine_march(const Ray& ray, const Field& field, const TransferFunction& tf, double h) {
    const Chord c = box_chord(ray, field.extent());
    double T = 1;
    glm::dvec3 I(0.0);
    const int n = int(std::ceil(c.length() / h));
    const double dt = c.length() / n;
    for (int k = 0; k < n; ++k) {
        const double t = c.t0 + (k + 0.5) * dt;
        const Classified cl = classify(tf, field.sample(ray.origin + t * ray.direction));
        const double kappa = -std::log1p(-cl.alpha) / tf.opacity_unit;
        const double step_alpha = -std::expm1(-kappa * dt);
        I += T * step_alpha * cl.rgb;
        T *= 1 - step_alpha;
    }
    return {I, 1 - T};
}

TEST(General, AgreesWithAFineMarch) {
    RoughScene scene;
    // No step for the march (its error at a jump is first order); keep the rest.
    scene.tf.points = {ControlPoint{0.1, {0, 0, 0}, 0}, ControlPoint{0.35, {1, 0.5, 0}, 0.4},
                       ControlPoint{0.8, {3, 1, 1}, 0.9}};
    const Field field(scene.vol);
    Camera cam = looking({-8, 12, -5}, {0, 0, 0}, {0, 0, 1}, Projection::perspective);
    double worst = 0;
    for (std::uint32_t p = 0; p < 6; ++p) {
        const Ray r = pixel_ray(cam, 6, 6, p, (p * 7) % 6);
        const glm::dvec4 a = integrate_ray(r, field, scene.tf), b = fine_march(r, field, scene.tf, 2e-4);
        for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
    }
    EXPECT_LT(worst, 1e-6);
    std::printf("reference vs march at h = 2e-4, max |difference|: %.3g\n", worst);
}

TEST(General, NoNaNOnGrazingAndInsideCameras) {
    const RoughScene scene;
    const Field field(scene.vol);
    const glm::dvec3 half = field.extent() / 2.0;
    // Cameras on a face, on an edge, at a corner, inside, and orthographic along an axis whose pixel
    // rows land exactly on voxel-centre planes and faces.
    std::vector<Camera> cams = {
        looking({half.x, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::perspective),
        looking({half.x, half.y, 0}, {0, 0, 0}, {0, 0, 1}, Projection::perspective),
        looking(half, -half, {0, 0, 1}, Projection::perspective),
        looking({0.1, 0.2, 0.3}, {1, 0, 0}, {0, 0, 1}, Projection::perspective),
        looking({-20, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic),
    };
    cams.back().ortho_height = 2 * half.z;
    RenderSettings settings;
    settings.width = 9;
    settings.height = 9;
    settings.background = {0.25, 0.5, 0.75, 1};
    for (const Camera& cam : cams) {
        const Frame f = render_dvr(cam, scene.tf, settings, field);
        for (const glm::vec4& c : f.rgba)
            for (int i = 0; i < 4; ++i) {
                ASSERT_TRUE(std::isfinite(c[i]));
                ASSERT_GE(c[i], 0.0f);
            }
    }
    // Rays exactly in every face plane and along every edge, axis-parallel.
    for (int sx : {-1, 1})
        for (int sy : {-1, 1}) {
            const glm::dvec4 c = integrate_ray({{-50, sx * half.y, sy * half.z}, {1, 0, 0}}, field, scene.tf);
            EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.a));
            EXPECT_GT(c.a, 0);   // the edge is inside: the data there is not all transparent
        }
}

// ------------------------------------------------------------------------------------------- projections

// Random data values in [-3, 5), float32 like every test volume here.
volume::Volume random_volume(std::array<std::int64_t, 3> dims, glm::dvec3 spacing, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-3, 5);
    return make_volume(dims, spacing, [&](glm::dvec3) { return u(rng); });
}

constexpr ProjectionMode kAllModes[] = {ProjectionMode::maximum, ProjectionMode::minimum, ProjectionMode::average};

TEST(Projection, AxisAlignedRaysThroughCentresSeeTheColumnExtremes) {
    // Orthographic along +y, W x H = dims x by dims z, ortho_height = extent z and spacing x = spacing z:
    // pixel (px, py) is the column i = px, k = H - 1 - py, through the voxel centres. Every number is
    // dyadic, so the reconstructed value at each centre is the voxel itself and in between it is linear:
    // the maximum and minimum are exactly the column's largest and smallest voxels.
    const std::array<std::int64_t, 3> dims{4, 6, 8};
    const auto vol = random_volume(dims, {0.5, 0.75, 0.5}, 11);
    const Field field(vol);
    Camera cam = looking({0, -10, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 8 * 0.5;
    RenderSettings settings;
    settings.width = 4;
    settings.height = 8;
    const TransferFunction tf = flat_tf({1, 1, 1}, 1, 1);
    std::vector<double> maxima, minima;
    render_projection(cam, tf, settings, field, ProjectionMode::maximum, {}, &maxima);
    render_projection(cam, tf, settings, field, ProjectionMode::minimum, {}, &minima);
    ASSERT_EQ(maxima.size(), 32u);
    double spread = 0;
    for (std::uint32_t py = 0; py < 8; ++py)
        for (std::uint32_t px = 0; px < 4; ++px) {
            const std::int64_t i = px, k = 7 - py;
            double hi = -INFINITY, lo = INFINITY;
            for (std::int64_t j = 0; j < dims[1]; ++j) {
                hi = std::max(hi, field.voxel(i, j, k));
                lo = std::min(lo, field.voxel(i, j, k));
            }
            EXPECT_EQ(maxima[py * 4 + px], hi) << px << "," << py;
            EXPECT_EQ(minima[py * 4 + px], lo) << px << "," << py;
            const Ray r = pixel_ray(cam, 4, 8, px, py);
            EXPECT_EQ(ray_value(r, field, ProjectionMode::maximum), hi);
            EXPECT_EQ(ray_value(r, field, ProjectionMode::minimum), lo);
            spread = std::max(spread, hi - maxima[0]);
        }
    EXPECT_GT(spread, 0.5);   // the columns differ: a wrong column cannot pass
}

// The single-cell volume v = fx fy fz (fx, fy, fz the cell coordinates, voxel (1, 1, 1) = 1, the others
// 0) and a ray on which fx = u, fy = 1 - u, fz = (1 + u) / 2 for u in [0, 1]: v(u) = (u - u^3) / 2, zero at
// both cell faces it crosses, largest at u = 1/sqrt(3) with v = 1 / (3 sqrt 3). Box [-1, 1]^3; world
// point x = u - 1/2, y = 1/2 - u, z = u / 2, so 1.5 world units per unit of u, and the chord is
// u in [-0.5, 1.5] (from edge to edge), where outside [0, 1] clamp-to-edge holds v = 0.
struct OneCellCubic {
    volume::Volume vol = make_volume({2, 2, 2}, {1, 1, 1}, [](glm::dvec3 p) {
        return p.x > 0 && p.y > 0 && p.z > 0 ? 1.0 : 0.0;
    });
    glm::dvec3 d = glm::normalize(glm::dvec3(1, -1, 0.5));
    Ray ray{glm::dvec3(-0.5, 0.5, 0) - 3.0 * d, d};   // u = 0 at t = 3
    static constexpr double kWorldPerU = 1.5;
    static constexpr double kChord = 3;
    glm::dvec3 at(double u) const { return ray.origin + (3 + u * kWorldPerU) * ray.direction; }
};

// Both roots in (0, 1) of (u - u^3) / 2 = b for 0 < b < 1/(3 sqrt 3), by the trigonometric solution of
// u^3 - u + 2b = 0: u_k = (2/sqrt 3) cos(acos(-3 sqrt(3) b) / 3 - 2 pi k / 3), k = 1 (smaller), 0 (larger).
std::pair<double, double> cubic_roots(double b) {
    const double phi = std::acos(-3 * std::sqrt(3.0) * b) / 3;
    const double r = 2 / std::sqrt(3.0);
    return {r * std::cos(phi - 2 * std::numbers::pi / 3), r * std::cos(phi)};
}

TEST(Projection, ObliqueRayFindsTheInteriorMaximumOfACubic) {
    const OneCellCubic c;
    const Field field(c.vol);
    const double peak = 1 / (3 * std::sqrt(3.0));
    // What a sampler that looks only at cuts and ends would see: the chord ends, the cell faces, z = 0.5.
    double at_cuts = 0;
    for (double u : {-0.5, 0.0, 1.0, 1.5}) at_cuts = std::max(at_cuts, field.sample(c.at(u)));
    EXPECT_NEAR(at_cuts, 0, 1e-15);
    EXPECT_NEAR(field.sample(c.at(1 / std::sqrt(3.0))), peak, 1e-15);   // the sampler agrees at the peak
    const std::optional<double> vmax = ray_value(c.ray, field, ProjectionMode::maximum);
    ASSERT_TRUE(vmax);
    EXPECT_NEAR(*vmax, peak, 1e-15);
    EXPECT_NEAR(*ray_value(c.ray, field, ProjectionMode::minimum), 0, 1e-15);
    // Mean: 1.5 * integral_0^1 (u - u^3)/2 du = 1.5 / 8 over the chord of 3.
    EXPECT_NEAR(*ray_value(c.ray, field, ProjectionMode::average), 1.5 / 8 / 3, 1e-15);
    // The complement 1 - v: its minimum is the interior one.
    const Field inverse(make_volume({2, 2, 2}, {1, 1, 1}, [](glm::dvec3 p) {
        return p.x > 0 && p.y > 0 && p.z > 0 ? 0.0 : 1.0;
    }));
    EXPECT_NEAR(*ray_value(c.ray, inverse, ProjectionMode::minimum), 1 - peak, 1e-15);
    EXPECT_NEAR(*ray_value(c.ray, inverse, ProjectionMode::maximum), 1, 1e-15);
    // Looking back along the same line: the same values.
    const Ray back{c.at(2.5), -c.ray.direction};
    EXPECT_NEAR(*ray_value(back, field, ProjectionMode::maximum), peak, 1e-15);
}

TEST(Projection, AverageOfAConstantIsTheConstant) {
    const Field field(make_volume({5, 7, 4}, {0.6, 0.3, 0.9}, [](glm::dvec3) { return 2.5; }));
    Camera cam = looking({2, -3, 4}, {0, 0, 0}, {0, 0, 1}, Projection::perspective);
    RenderSettings settings;
    settings.width = 16;
    settings.height = 12;
    std::vector<double> values;
    render_projection(cam, flat_tf({1, 1, 1}, 1, 1), settings, field, ProjectionMode::average, {}, &values);
    int hits = 0;
    for (std::uint32_t n = 0; n < values.size(); ++n) {
        const Ray r = pixel_ray(cam, 16, 12, n % 16, n / 16);
        const Chord chord = box_chord(r, field.extent());
        if (!(chord.length() > 0)) {
            EXPECT_TRUE(std::isnan(values[n]));
            continue;
        }
        EXPECT_NEAR(values[n], 2.5, 1e-14);
        ++hits;
    }
    EXPECT_GE(hits, 50);
    // The range is closed: [2.5, 2.5] keeps everything, one that starts above it keeps nothing.
    const Ray through{{0.1, -5, 0.2}, {0, 1, 0}};
    EXPECT_NEAR(*ray_value(through, field, ProjectionMode::average, ValueRange{2.5, 2.5}), 2.5, 1e-15);
    EXPECT_FALSE(ray_value(through, field, ProjectionMode::average, ValueRange{2.5000001, 3}));
}

TEST(Projection, AverageOfALinearRampIsItsMidpointValue) {
    // value = x with centres from -3.75 to 3.75 in x (spacing 0.5); y in [-10, 10]. A ray in the plane
    // z = 0.1 entering y = -10 at x = -3 with dx/dy = 0.2 leaves y = +10 at x = 1: the value is linear
    // along the whole chord, so its mean is the value at the chord's midpoint, x = -1.
    const Field field(make_volume({16, 40, 3}, {0.5, 0.5, 0.5}, [](glm::dvec3 p) { return p.x; }));
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.2, 1, 0));
    const Ray r{glm::dvec3(-3, -10, 0.1) - 5.0 * d, d};
    EXPECT_NEAR(*ray_value(r, field, ProjectionMode::average), -1, 1e-14);
    EXPECT_NEAR(*ray_value(r, field, ProjectionMode::maximum), 1, 1e-14);
    EXPECT_NEAR(*ray_value(r, field, ProjectionMode::minimum), -3, 1e-14);
    // From an eye inside at x = -2 along +x: the ramp to 3.75, then the clamp-to-edge margin to 4.
    const Field short_ramp(ramp());
    const double integral = (kRampCentre * kRampCentre - 4) / 2 + kRampCentre * (kRampHalf - kRampCentre);
    EXPECT_NEAR(*ray_value({{-2, 0.3, 0.2}, {1, 0, 0}}, short_ramp, ProjectionMode::average), integral / 6, 1e-14);
}

TEST(Projection, ValueRangeAveragesOnlyThePartInside) {
    const Field field(ramp());
    // Along x through the whole box, value = x clamped to +-3.75. In [-1, 2.5]: the mean of x over
    // [-1, 2.5], whatever the slope of the ray (the value depends on x alone).
    for (glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(1, 0.05, -0.03))}) {
        const Ray r{glm::dvec3(-4, -0.2, 0.1) - 2.0 * d / d.x, d};
        EXPECT_NEAR(*ray_value(r, field, ProjectionMode::average, ValueRange{-1, 2.5}), 0.75, 1e-14);
        // [3, 10] takes the ramp from 3 to 3.75 and the margin at 3.75 up to x = 4: length 1.
        const double inside = (kRampCentre * kRampCentre - 9) / 2 + kRampCentre * (kRampHalf - kRampCentre);
        EXPECT_NEAR(*ray_value(r, field, ProjectionMode::average, ValueRange{3, 10}), inside / 1, 1e-14);
        // No range: the symmetric ramp averages to 0.
        EXPECT_NEAR(*ray_value(r, field, ProjectionMode::average), 0, 1e-14);
    }
    // A cubic that rises and falls inside one cell, cut by one bound (two crossings) and by two (four).
    const OneCellCubic c;
    const Field cell(c.vol);
    auto F = [](double u) { return (u * u / 2 - u * u * u * u / 4) / 2; };   // antiderivative of (u - u^3)/2
    const auto [a1, a2] = cubic_roots(0.1);
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{0.1, 1}),
                (F(a2) - F(a1)) / (a2 - a1), 1e-14);
    const auto [b1, b2] = cubic_roots(0.15);   // in [0.1, 0.15]: [a1, b1] and [b2, a2]
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{0.1, 0.15}),
                (F(b1) - F(a1) + F(a2) - F(b2)) / (b1 - a1 + a2 - b2), 1e-14);
    // Below 0.1: the zero margins (length 1.5 + 1.5 - 1.5 (a2 - a1) of the 3) and the cubic's flanks.
    const double below = c.kWorldPerU * (F(1) - F(a2) + F(a1));
    const double below_length = c.kChord - c.kWorldPerU * (a2 - a1);
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{-1, 0.1}), below / below_length, 1e-14);
}

TEST(Projection, ARangeThatExcludesEverythingGivesBackgroundAndNaN) {
    const Field field(ramp());   // values within [-3.75, 3.75]
    EXPECT_FALSE(ray_value({{-10, 0, 0}, {1, 0, 0}}, field, ProjectionMode::average, ValueRange{3.8, 5}));
    EXPECT_FALSE(ray_value({{-10, 0, 0}, {1, 0, 0}}, field, ProjectionMode::average, ValueRange{-9, -3.76}));
    Camera cam = looking({0, -6, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 1.4;
    RenderSettings settings;
    settings.width = 6;
    settings.height = 3;
    settings.background = {0.1, 0.2, 0.3, 0.4};
    std::vector<double> values;
    const Frame f = render_projection(cam, flat_tf({1, 1, 1}, 1, 1), settings, field, ProjectionMode::average,
                                      ValueRange{3.8, 5}, &values);
    for (std::size_t n = 0; n < values.size(); ++n) {
        EXPECT_TRUE(std::isnan(values[n]));
        EXPECT_EQ(f.rgba[n], glm::vec4(0.1f, 0.2f, 0.3f, 0.4f));
    }
    // The same view with a range that holds part of the data sees it: each ray along y sees the constant
    // x of its column, x = -7/6, -0.7, ..., 7/6; only the last column lies in [1, 5].
    render_projection(cam, flat_tf({1, 1, 1}, 1, 1), settings, field, ProjectionMode::average,
                      ValueRange{1, 5}, &values);
    for (std::size_t n = 0; n < values.size(); ++n) {
        if (n % 6 == 5) EXPECT_NEAR(values[n], 7.0 / 6, 1e-7) << n;   // float32 voxels
        else EXPECT_TRUE(std::isnan(values[n])) << n;
    }
}

TEST(Projection, ValuesMapThroughTheTransferFunctionOverTheBackground) {
    TransferFunction tf;
    tf.points = {ControlPoint{0, {0, 0, 0}, 0}, ControlPoint{4, {1, 0.5, 2}, 0.8}, ControlPoint{8, {2, 2, 2}, 1}};
    const glm::dvec4 bg(0.1, 0.2, 0.3, 0.4);
    // v = 2: rgb (0.5, 0.25, 1), a = 0.4, premultiplied, then 0.6 of the background.
    glm::dvec4 c = shade_value(tf, 2.0, bg);
    EXPECT_NEAR(c.r, 0.5 * 0.4 + 0.6 * 0.1, 1e-15);
    EXPECT_NEAR(c.g, 0.25 * 0.4 + 0.6 * 0.2, 1e-15);
    EXPECT_NEAR(c.b, 1.0 * 0.4 + 0.6 * 0.3, 1e-15);
    EXPECT_NEAR(c.a, 0.4 + 0.6 * 0.4, 1e-15);
    // Alpha 1 is opaque: the TF's alpha, not the 1 - 1e-6 that keeps extinction finite.
    EXPECT_EQ(shade_value(tf, 9.0, bg), glm::dvec4(2, 2, 2, 1));
    EXPECT_EQ(shade_value(tf, -1.0, bg), bg);        // alpha 0
    EXPECT_EQ(shade_value(tf, std::nullopt, bg), bg);  // no value

    // The image: MIP of the ramp along x is 3.75 (rgb = 3.75/4 of the way to (1, 0.5, 2), a = 0.75),
    // and the rays that miss the box are the background exactly.
    Camera cam = looking({-9, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 2;
    RenderSettings settings;
    settings.width = 4;   // aspect 4: pixel centres at y = -3, -1, 1, 3 (right is -y), the box y in [-1, 1]
    settings.height = 1;
    settings.background = bg;
    std::vector<double> values;
    const Frame f = render_projection(cam, tf, settings, Field(ramp()), ProjectionMode::maximum, {}, &values);
    const double s = kRampCentre / 4, a = 0.8 * s;
    for (std::uint32_t px : {1u, 2u}) {
        EXPECT_EQ(values[px], kRampCentre);
        EXPECT_NEAR(f.at(px, 0).r, s * 1 * a + (1 - a) * 0.1, 1e-7);
        EXPECT_NEAR(f.at(px, 0).g, s * 0.5 * a + (1 - a) * 0.2, 1e-7);
        EXPECT_NEAR(f.at(px, 0).b, s * 2 * a + (1 - a) * 0.3, 1e-7);
        EXPECT_NEAR(f.at(px, 0).a, a + (1 - a) * 0.4, 1e-7);
    }
    for (std::uint32_t px : {0u, 3u}) {
        EXPECT_TRUE(std::isnan(values[px]));
        EXPECT_EQ(f.at(px, 0), glm::vec4(bg));
    }
}

TEST(Projection, MissesAndGrazingRays) {
    const Field field(ramp());   // box [-4, 4] x [-1, 1] x [-0.75, 0.75]
    for (ProjectionMode mode : kAllModes) {
        EXPECT_FALSE(ray_value({{-10, 1.5, 0}, {1, 0, 0}}, field, mode));   // parallel, outside in y
        EXPECT_FALSE(ray_value({{10, 0, 0}, {1, 0, 0}}, field, mode));      // the box is behind
        EXPECT_FALSE(ray_value({{-10, 0, 5}, glm::normalize(glm::dvec3(1, 0, 0.1))}, field, mode));   // over it
        EXPECT_TRUE(ray_value({{-10, 1, 0.75}, {1, 0, 0}}, field, mode));   // along an edge: inside
    }
    // Touching only the edge x = 4, y = 1 at z = 0.2: a zero-length chord. Maximum and minimum are the
    // value there (the clamped ramp, 3.75); an average has no length to average over.
    const Ray edge{{3, 2, 0.2}, glm::normalize(glm::dvec3(1, -1, 0))};
    ASSERT_FALSE(box_chord(edge, field.extent()).empty());
    EXPECT_NEAR(*ray_value(edge, field, ProjectionMode::maximum), kRampCentre, 1e-6);
    EXPECT_NEAR(*ray_value(edge, field, ProjectionMode::minimum), kRampCentre, 1e-6);
    EXPECT_FALSE(ray_value(edge, field, ProjectionMode::average));
    // Ranges belong to averages, and must be ordered.
    EXPECT_THROW(ray_value(edge, field, ProjectionMode::maximum, ValueRange{0, 1}), InputError);
    EXPECT_THROW(ray_value(edge, field, ProjectionMode::average, ValueRange{1, 0}), InputError);
    EXPECT_THROW(ray_value(edge, field, ProjectionMode::average, ValueRange{NAN, 1}), InputError);
}

TEST(Projection, AgreesWithDenseSamplingOnRandomData) {
    // An independent route through Field::sample only: the exact maximum bounds every sample and is
    // approached by the densest ones (the gap is O(h^2) at a smooth interior peak, O(h) at a kink where the
    // ray crosses a cell face); the exact mean matches the midpoint rule to O(h^2) away from kinks.
    const Field field(random_volume({11, 9, 7}, {0.7, 1.0, 1.3}, 5));
    Camera cam = looking({9, -14, 6}, {0.3, -0.2, 0.1}, {0, 0, 1}, Projection::perspective);
    const double h = 1e-4;
    double worst_max = 0, worst_mean = 0;
    int checked = 0;
    for (std::uint32_t p = 0; p < 8; ++p) {
        const Ray r = pixel_ray(cam, 8, 8, 2 + p % 4, 2 + (p * 3) % 4);
        const Chord c = box_chord(r, field.extent());
        if (!(c.length() > 1)) continue;
        ++checked;
        const int n = int(std::ceil(c.length() / h));
        double hi = -INFINITY, lo = INFINITY, sum = 0;
        for (int k = 0; k <= n; ++k) {
            const double v = field.sample(r.origin + (c.t0 + c.length() * k / n) * r.direction);
            hi = std::max(hi, v);
            lo = std::min(lo, v);
            if (k < n) sum += field.sample(r.origin + (c.t0 + c.length() * (k + 0.5) / n) * r.direction);
        }
        const double vmax = *ray_value(r, field, ProjectionMode::maximum);
        const double vmin = *ray_value(r, field, ProjectionMode::minimum);
        EXPECT_GE(vmax, hi - 1e-14);
        EXPECT_LE(vmin, lo + 1e-14);
        worst_max = std::max({worst_max, vmax - hi, lo - vmin});
        worst_mean = std::max(worst_mean, std::abs(*ray_value(r, field, ProjectionMode::average) - sum / n));
    }
    EXPECT_GE(checked, 6);
    EXPECT_LT(worst_max, 1e-3);
    EXPECT_LT(worst_mean, 1e-7);
    std::printf("exact vs sampled at h = 1e-4: extremes %.3g, mean %.3g\n", worst_max, worst_mean);
}

}  // namespace
}  // namespace volcast::reference
