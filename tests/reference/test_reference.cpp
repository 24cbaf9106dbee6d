// The reference renderer against closed forms. Each expected value below is computed here from the
// contract, not from the reference's own pieces (except where a test says it builds on an earlier one).
#include "reference.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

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
    const Ray r00 = pixel_ray(cam, 4, 2, 0, 0);  // u = (0.25 - 1) * 2 = -1.5, v = 0.5
    expect_vec_near(r00.origin, {0, -5, 0}, 0);
    expect_vec_near(r00.direction, glm::normalize(glm::dvec3(-1.5, 1, 0.5)), 1e-15);
    const Ray r31 = pixel_ray(cam, 4, 2, 3, 1);  // u = 0.75 * 2 = 1.5, v = -0.5
    expect_vec_near(r31.direction, glm::normalize(glm::dvec3(1.5, 1, -0.5)), 1e-15);
    const Ray r21 = pixel_ray(cam, 4, 2, 2, 1);  // u = 0.25 * 2 = 0.5, v = -0.5
    expect_vec_near(r21.direction, glm::normalize(glm::dvec3(0.5, 1, -0.5)), 1e-15);
}

TEST(PixelRay, OrthographicOffsetsTheOrigin) {
    Camera cam = looking({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 2;                        // half height 1
    const Ray r00 = pixel_ray(cam, 4, 2, 0, 0);  // u' = -0.75 * 2 * 1 = -1.5, v' = 0.5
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
    expect_vec_near(pixel_ray(cam, 3, 3, 2, 0).direction, glm::normalize(forward + (2.0 / 3) * right + (2.0 / 3) * up),
                    1e-15);
}

TEST(PixelRay, DegenerateCamerasAreErrors) {
    EXPECT_THROW(pixel_ray(looking({0, 0, 5}, {0, 0, 0}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0), InputError);
    EXPECT_THROW(pixel_ray(looking({1, 1, 1}, {1, 1, 1}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0), InputError);
    EXPECT_NO_THROW(pixel_ray(looking({0, -5, 0}, {0, 0, 0}, {0, 0, 1}, Projection::perspective), 4, 4, 0, 0));
}

// ---------------------------------------------------------------------------------------------- the chord

TEST(BoxChord, ThroughParallelInsideAndBehind) {
    const glm::dvec3 extent(2, 4, 6);
    Chord c = box_chord({{-10, 0, 0}, {1, 0, 0}}, extent);
    EXPECT_DOUBLE_EQ(c.t0, 9);
    EXPECT_DOUBLE_EQ(c.t1, 11);
    EXPECT_TRUE(box_chord({{-10, 2.5, 0}, {1, 0, 0}}, extent).empty());  // parallel, outside in y
    c = box_chord({{0.25, 0, 0}, {1, 0, 0}}, extent);                    // starts inside: t0 = 0
    EXPECT_EQ(c.t0, 0);
    EXPECT_DOUBLE_EQ(c.t1, 0.75);
    EXPECT_TRUE(box_chord({{10, 0, 0}, {1, 0, 0}}, extent).empty());  // box behind the ray
    c = box_chord({{0, 0, -10}, glm::normalize(glm::dvec3(0.05, 0.1, 1))}, extent);
    EXPECT_NEAR(c.length(), 6 * std::sqrt(1.0125), 1e-13);  // enters z=-3, leaves z=+3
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
    tf.points = {ControlPoint{0, {1, 1, 1}, 0.1}, ControlPoint{5, {1, 1, 1}, 0.1}, ControlPoint{5, {0, 0, 3}, 0.9},
                 ControlPoint{10, {0, 0, 3}, 0.9}};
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
    EXPECT_NEAR(field.sample({0.1, -0.3, 1.7}), 0.1 - 0.6 + 5.1, 1e-6);  // float32 voxels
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
volume::Volume unit_box() {
    return make_volume({4, 8, 5}, {0.5, 0.25, 0.4}, [](glm::dvec3) { return 1.0; });
}

TEST(Homogeneous, OrthographicAcrossKappaDecades) {
    const Field field(unit_box());
    const glm::dvec3 rgb(0.9, 0.5, 2.0);
    for (double kappa : {1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0}) {
        const double unit = 0.01;  // reaches kappa = 100 with a = 1 - e^-1, far from the alpha clamp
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
                EXPECT_NEAR(frame.at(px, py).r, expected, 2e-7) << px << "," << py;  // float32 frame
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
    settings.width = settings.height = 1;  // the one pixel looks along forward: L = 1 - 0.3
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
    settings.width = settings.height = 1;  // the single pixel's origin is the eye: in the plane y = +1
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
    settings.height = 2;  // aspect 2: pixel centres at x = -3, -1, 1, 3 and z = +1, -1
    settings.background = {0.1, 0.2, 0.3, 0.4};
    const Frame f = render_dvr(cam, tf, settings, unit_box());
    const double T = std::exp(-0.5 * 2);  // x, z = +-1 are edges of the closed box: inside, L = 2
    for (std::uint32_t py : {0u, 1u}) {
        for (std::uint32_t px : {1u, 2u}) {
            const glm::vec4 c = f.at(px, py);
            EXPECT_NEAR(c.r, 0.6 * (1 - T) + T * 0.1, 1e-7);
            EXPECT_NEAR(c.g, 0.2 * (1 - T) + T * 0.2, 1e-7);
            EXPECT_NEAR(c.b, 0.1 * (1 - T) + T * 0.3, 1e-7);
            EXPECT_NEAR(c.a, 1 - T + T * 0.4, 1e-7);
        }
        for (std::uint32_t px : {0u, 3u}) {  // x = +-3 misses the box: exactly the background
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
    EXPECT_GT(max_alpha, 0.2f);  // rays that early termination would have cut did reach T < 0.9
}

// ---------------------------------------------------------------------------------- linear ramp closed forms

// value = x on a 16 x 4 x 3 grid, spacing 0.5: centres from -3.75 to 3.75, box x in [-4, 4].
volume::Volume ramp() {
    return make_volume({16, 4, 3}, {0.5, 0.5, 0.5}, [](glm::dvec3 p) { return p.x; });
}
constexpr double kRampCentre = 3.75;  // outermost centre; clamp-to-edge beyond it
constexpr double kRampHalf = 4.0;     // box half width in x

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
    EXPECT_GT(
        integrate_ray({{10, 0, 0}, {-1, 0, 0}}, field, tf).r - integrate_ray({{-10, 0, 0}, {1, 0, 0}}, field, tf).r,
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
    const double s = 1 / (v1 - v0), x_cap = v0 + (1 - 1e-6) / s;  // where a reaches 1 - 1e-6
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
    const glm::dvec3 origin = glm::dvec3(-4, -1.2, 0.8) - 2.0 * d / d.x;  // y, z stay within +-1.5, +-1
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
            EXPECT_GT(c.a, 0);  // the edge is inside: the data there is not all transparent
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
    EXPECT_GT(spread, 0.5);  // the columns differ: a wrong column cannot pass
}

// The single-cell volume v = fx fy fz (fx, fy, fz the cell coordinates, voxel (1, 1, 1) = 1, the others
// 0) and a ray on which fx = u, fy = 1 - u, fz = (1 + u) / 2 for u in [0, 1]: v(u) = (u - u^3) / 2, zero at
// both cell faces it crosses, largest at u = 1/sqrt(3) with v = 1 / (3 sqrt 3). Box [-1, 1]^3; world
// point x = u - 1/2, y = 1/2 - u, z = u / 2, so 1.5 world units per unit of u, and the chord is
// u in [-0.5, 1.5] (from edge to edge), where outside [0, 1] clamp-to-edge holds v = 0.
struct OneCellCubic {
    volume::Volume vol =
        make_volume({2, 2, 2}, {1, 1, 1}, [](glm::dvec3 p) { return p.x > 0 && p.y > 0 && p.z > 0 ? 1.0 : 0.0; });
    glm::dvec3 d = glm::normalize(glm::dvec3(1, -1, 0.5));
    Ray ray{glm::dvec3(-0.5, 0.5, 0) - 3.0 * d, d};  // u = 0 at t = 3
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
    EXPECT_NEAR(field.sample(c.at(1 / std::sqrt(3.0))), peak, 1e-15);  // the sampler agrees at the peak
    const std::optional<double> vmax = ray_value(c.ray, field, ProjectionMode::maximum);
    ASSERT_TRUE(vmax);
    EXPECT_NEAR(*vmax, peak, 1e-15);
    EXPECT_NEAR(*ray_value(c.ray, field, ProjectionMode::minimum), 0, 1e-15);
    // Mean: 1.5 * integral_0^1 (u - u^3)/2 du = 1.5 / 8 over the chord of 3.
    EXPECT_NEAR(*ray_value(c.ray, field, ProjectionMode::average), 1.5 / 8 / 3, 1e-15);
    // The complement 1 - v: its minimum is the interior one.
    const Field inverse(
        make_volume({2, 2, 2}, {1, 1, 1}, [](glm::dvec3 p) { return p.x > 0 && p.y > 0 && p.z > 0 ? 0.0 : 1.0; }));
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
    auto F = [](double u) { return (u * u / 2 - u * u * u * u / 4) / 2; };  // antiderivative of (u - u^3)/2
    const auto [a1, a2] = cubic_roots(0.1);
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{0.1, 1}), (F(a2) - F(a1)) / (a2 - a1),
                1e-14);
    const auto [b1, b2] = cubic_roots(0.15);  // in [0.1, 0.15]: [a1, b1] and [b2, a2]
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{0.1, 0.15}),
                (F(b1) - F(a1) + F(a2) - F(b2)) / (b1 - a1 + a2 - b2), 1e-14);
    // Below 0.1: the zero margins (length 1.5 + 1.5 - 1.5 (a2 - a1) of the 3) and the cubic's flanks.
    const double below = c.kWorldPerU * (F(1) - F(a2) + F(a1));
    const double below_length = c.kChord - c.kWorldPerU * (a2 - a1);
    EXPECT_NEAR(*ray_value(c.ray, cell, ProjectionMode::average, ValueRange{-1, 0.1}), below / below_length, 1e-14);
}

TEST(Projection, ARangeThatExcludesEverythingGivesBackgroundAndNaN) {
    const Field field(ramp());  // values within [-3.75, 3.75]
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
    render_projection(cam, flat_tf({1, 1, 1}, 1, 1), settings, field, ProjectionMode::average, ValueRange{1, 5},
                      &values);
    for (std::size_t n = 0; n < values.size(); ++n) {
        if (n % 6 == 5)
            EXPECT_NEAR(values[n], 7.0 / 6, 1e-7) << n;  // float32 voxels
        else
            EXPECT_TRUE(std::isnan(values[n])) << n;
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
    EXPECT_EQ(shade_value(tf, -1.0, bg), bg);          // alpha 0
    EXPECT_EQ(shade_value(tf, std::nullopt, bg), bg);  // no value

    // The image: MIP of the ramp along x is 3.75 (rgb = 3.75/4 of the way to (1, 0.5, 2), a = 0.75),
    // and the rays that miss the box are the background exactly.
    Camera cam = looking({-9, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 2;
    RenderSettings settings;
    settings.width = 4;  // aspect 4: pixel centres at y = -3, -1, 1, 3 (right is -y), the box y in [-1, 1]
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
    const Field field(ramp());  // box [-4, 4] x [-1, 1] x [-0.75, 0.75]
    for (ProjectionMode mode : kAllModes) {
        EXPECT_FALSE(ray_value({{-10, 1.5, 0}, {1, 0, 0}}, field, mode));  // parallel, outside in y
        EXPECT_FALSE(ray_value({{10, 0, 0}, {1, 0, 0}}, field, mode));     // the box is behind
        EXPECT_FALSE(ray_value({{-10, 0, 5}, glm::normalize(glm::dvec3(1, 0, 0.1))}, field, mode));  // over it
        EXPECT_TRUE(ray_value({{-10, 1, 0.75}, {1, 0, 0}}, field, mode));  // along an edge: inside
    }
    // Touching only the edge x = 4, y = 1 at z = 0.2, or an eye on the face x = 4 looking away: chords of
    // length 0, which contribute nothing in any mode.
    const Ray edge{{3, 2, 0.2}, glm::normalize(glm::dvec3(1, -1, 0))};
    const Ray away{{4, 0.1, 0.2}, {1, 0, 0}};
    for (const Ray& ray : {edge, away}) {
        ASSERT_FALSE(box_chord(ray, field.extent()).empty());
        ASSERT_EQ(box_chord(ray, field.extent()).length(), 0.0);
        for (ProjectionMode mode : kAllModes) EXPECT_FALSE(ray_value(ray, field, mode));
    }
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

// ------------------------------------------------------------------------------------------- isosurfaces

std::span<const IsoSurface> surfaces_of(const std::vector<IsoSurface>& v) { return {v.data(), v.size()}; }

std::vector<IsoHit> hits_of(const Ray& ray, const Field& field, double value) {
    const std::vector<IsoSurface> one = {IsoSurface{value, {1, 1, 1}, 1}};
    return iso_hits(ray, field, surfaces_of(one));
}

// The distance field R - |x| sampled at voxel centres. Odd dims: the planes x, y, z = 0 hold voxel centres.
constexpr double kSphereRadius = 7.3;
volume::Volume sphere_volume() {
    return make_volume({41, 35, 31}, {0.5, 0.6, 0.7}, [](glm::dvec3 p) { return kSphereRadius - glm::length(p); });
}

// Along a ray parallel to axis `a` the trilinear value is linear in that coordinate between voxel centres,
// with the bilinear weights of the other two axes fixed, and constant in the margins: its crossings of
// `value`, as world coordinates along `a`, in increasing order, computed from the voxels alone.
std::vector<double> axis_crossings(const Field& field, int a, glm::dvec3 at, double value) {
    const glm::dvec3 e = field.extent(), sp = field.spacing();
    const auto& dims = field.dims();
    std::int64_t i0[3] = {0, 0, 0}, i1[3] = {0, 0, 0};
    double f[3] = {0, 0, 0};  // axis a stays 0: it is the one the ray runs along
    for (int b = 0; b < 3; ++b) {
        if (b == a) continue;
        const double g = (at[b] + e[b] / 2) / sp[b] - 0.5;  // kept inside the centres by the callers
        i0[b] = std::int64_t(std::floor(g));
        i1[b] = i0[b] + 1;
        f[b] = g - double(i0[b]);
    }
    std::vector<double> column;
    for (std::int64_t m = 0; m < dims[a]; ++m) {
        double v = 0;
        for (int hi_b = 0; hi_b < 2; ++hi_b)
            for (int hi_c = 0; hi_c < 2; ++hi_c) {
                std::int64_t idx[3];
                double w = 1;
                int n = 0;
                for (int b = 0; b < 3; ++b) {
                    if (b == a) {
                        idx[b] = m;
                        continue;
                    }
                    const int hi = n++ == 0 ? hi_b : hi_c;
                    idx[b] = hi ? i1[b] : i0[b];
                    w *= hi ? f[b] : 1 - f[b];
                }
                v += w * field.voxel(idx[0], idx[1], idx[2]);
            }
        column.push_back(v - value);
    }
    std::vector<double> roots;
    for (std::size_t m = 0; m + 1 < column.size(); ++m)
        if ((column[m] >= 0) != (column[m + 1] >= 0)) {
            const double s = column[m] / (column[m] - column[m + 1]);
            roots.push_back(-e[a] / 2 + (double(m) + 0.5 + s) * sp[a]);
        }
    return roots;
}

TEST(Iso, SphereDepthOnAxisRaysIsTheTrilinearRoot) {
    const Field field(sphere_volume());
    struct Line {
        int axis;
        glm::dvec3 at;  // the other two coordinates; the axis' own is ignored
    };
    const Line lines[] = {{0, {0, 0, 0}},       {0, {0, 0.3, -0.45}}, {0, {0, 1.1, 2.0}}, {1, {0, 0, 0}},
                          {1, {-0.7, 0, 0.25}}, {2, {0.2, 0.1, 0}},   {2, {-3.1, 2.2, 0}}};
    double worst = 0;
    for (const Line& line : lines)
        for (double sign : {1.0, -1.0}) {
            const std::vector<double> roots = axis_crossings(field, line.axis, line.at, 0);
            ASSERT_EQ(roots.size(), 2u);
            glm::dvec3 dir(0.0), origin = line.at;
            dir[line.axis] = sign;
            origin[line.axis] = -20 * sign;
            const std::vector<IsoHit> hits = hits_of({origin, dir}, field, 0);
            ASSERT_EQ(hits.size(), 2u) << line.axis << " " << sign;
            for (int k = 0; k < 2; ++k) {
                const double x = roots[sign > 0 ? k : 1 - k];  // in ray order
                EXPECT_NEAR(hits[k].t, std::abs(x - origin[line.axis]), 1e-12);
                worst = std::max(worst, std::abs(hits[k].t - std::abs(x - origin[line.axis])));
                // The trilinear gradient of a sampled distance field is close to the radial direction.
                const glm::dvec3 p = origin + hits[k].t * dir;
                glm::dvec3 radial = glm::normalize(p);
                if (glm::dot(radial, dir) > 0) radial = -radial;
                EXPECT_GT(glm::dot(hits[k].normal, radial), 0.98);
                EXPECT_NEAR(glm::length(hits[k].normal), 1, 1e-14);
                EXPECT_LE(glm::dot(hits[k].normal, dir), 0);
            }
            EXPECT_GT(hits[0].t, 20 - kSphereRadius - 0.1);
        }
    std::printf("iso depth vs hand-computed trilinear root on axis rays: %.3g\n", worst);
}

// Every crossing of `value` along the chord from Field::sample alone: dense sampling for sign changes of
// the inside test (f >= value), each bracket refined by bisection on the sampled field.
std::vector<double> sampled_crossings(const Ray& ray, const Field& field, double value, double h) {
    const Chord c = box_chord(ray, field.extent());
    std::vector<double> roots;
    auto inside = [&](double t) { return field.sample(ray.origin + t * ray.direction) >= value; };
    const int n = int(std::ceil(c.length() / h));
    bool prev = inside(c.t0);
    for (int k = 1; k <= n; ++k) {
        const double t = c.t0 + c.length() * k / n;
        const bool now = inside(t);
        if (now != prev) {
            double lo = c.t0 + c.length() * (k - 1) / n, hi = t;
            for (int iter = 0; iter < 100 && hi - lo > 0; ++iter) {
                const double mid = 0.5 * (lo + hi);
                if (mid <= lo || mid >= hi) break;
                (inside(mid) == prev ? lo : hi) = mid;
            }
            roots.push_back(0.5 * (lo + hi));
        }
        prev = now;
    }
    return roots;
}

TEST(Iso, ObliqueRaysAgreeWithDenseSamplingForTwoSurfaces) {
    const Field field(sphere_volume());
    const std::vector<IsoSurface> surfaces = {IsoSurface{2.5, {1, 0, 0}, 0.5}, IsoSurface{0, {0, 1, 0}, 0.5}};
    Camera cam = looking({17, -21, 9}, {0.4, -0.3, 0.2}, {0, 0, 1}, Projection::perspective);
    cam.fov_y_degrees = 30;
    double worst = 0;
    int rays = 0, hits_seen = 0;
    for (std::uint32_t p = 0; p < 36; ++p) {
        const Ray r = pixel_ray(cam, 6, 6, p % 6, p / 6);
        std::vector<std::pair<double, std::size_t>> expected;
        for (std::size_t s = 0; s < surfaces.size(); ++s)
            for (double t : sampled_crossings(r, field, surfaces[s].value, 1e-3)) expected.push_back({t, s});
        std::sort(expected.begin(), expected.end());
        const std::vector<IsoHit> hits = iso_hits(r, field, surfaces_of(surfaces));
        ASSERT_EQ(hits.size(), expected.size()) << "pixel " << p;
        for (std::size_t k = 0; k < hits.size(); ++k) {
            EXPECT_EQ(hits[k].surface, expected[k].second);
            EXPECT_NEAR(hits[k].t, expected[k].first, 1e-9);
            worst = std::max(worst, std::abs(hits[k].t - expected[k].first));
            EXPECT_NEAR(glm::length(hits[k].normal), 1, 1e-14);
            EXPECT_LE(glm::dot(hits[k].normal, r.direction), 0);
            if (k > 0) {
                EXPECT_GE(hits[k].t, hits[k - 1].t);
            }
        }
        rays += !hits.empty();
        hits_seen += int(hits.size());
    }
    EXPECT_GE(rays, 12);
    EXPECT_GE(hits_seen, 40);  // most rays cross both shells twice
    std::printf("iso depth vs dense sampling + bisection, oblique rays: %.3g\n", worst);
}

TEST(Iso, ThinShellInsideOnePieceGivesTwoHits) {
    // The cubic (u - u^3)/2 of OneCellCubic rises to 1/(3 sqrt 3) ~ 0.19245 and falls back to 0 within one
    // piece (u in [0, 1]): a value below the peak is crossed twice there, and neither crossing is seen by
    // the values at the piece's ends.
    const OneCellCubic c;
    const Field field(c.vol);
    for (double b : {0.1, 0.19}) {
        const auto [u1, u2] = cubic_roots(b);
        const std::vector<IsoHit> hits = hits_of(c.ray, field, b);
        ASSERT_EQ(hits.size(), 2u) << b;
        EXPECT_NEAR(hits[0].t, 3 + c.kWorldPerU * u1, 1e-13);
        EXPECT_NEAR(hits[1].t, 3 + c.kWorldPerU * u2, 1e-13);
        for (int k = 0; k < 2; ++k) {
            // v = fx fy fz with fx = u, fy = 1 - u, fz = (1 + u)/2: gradient (fy fz, fx fz, fx fy), spacing 1.
            const double u = k ? u2 : u1, fx = u, fy = 1 - u, fz = (1 + u) / 2;
            glm::dvec3 g = glm::normalize(glm::dvec3(fy * fz, fx * fz, fx * fy));
            if (glm::dot(g, c.ray.direction) > 0) g = -g;
            expect_vec_near(hits[k].normal, g, 1e-12);
        }
        // Rising into the shell, the gradient points along the ray and is flipped; falling out, it is not.
        EXPECT_LT(glm::dot(hits[0].normal, glm::normalize(glm::dvec3(1 - u1, u1, u1 * (1 - u1)))), 0);
    }
    EXPECT_TRUE(hits_of(c.ray, field, 0.2).empty());  // above the peak: no shell at all
    // Two shells in the one piece, listed outer value last: in ray order the hits interleave.
    const std::vector<IsoSurface> two = {IsoSurface{0.15, {1, 1, 1}, 0.5}, IsoSurface{0.1, {1, 1, 1}, 0.5}};
    const std::vector<IsoHit> nested = iso_hits(c.ray, field, surfaces_of(two));
    ASSERT_EQ(nested.size(), 4u);
    const auto [a1, a2] = cubic_roots(0.1);
    const auto [b1, b2] = cubic_roots(0.15);
    const double u_expected[4] = {a1, b1, b2, a2};
    const std::size_t s_expected[4] = {1, 0, 0, 1};
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(nested[k].surface, s_expected[k]);
        EXPECT_NEAR(nested[k].t, 3 + c.kWorldPerU * u_expected[k], 1e-13);
    }
    // On top of a large offset (2^20, exact in float32, as is the isovalue 2^20 + 1/8) the roots keep
    // their precision: the cubic is built from the corners less the isovalue, so the power basis does not
    // carry the offset's 1e-10 rounding.
    const double offset = 1048576;
    const Field lifted(make_volume({2, 2, 2}, {1, 1, 1},
                                   [&](glm::dvec3 p) { return offset + (p.x > 0 && p.y > 0 && p.z > 0 ? 1.0 : 0.0); }));
    const auto [l1, l2] = cubic_roots(0.125);
    std::vector<IsoHit> high = hits_of(c.ray, lifted, offset + 0.125);
    ASSERT_EQ(high.size(), 2u);
    EXPECT_NEAR(high[0].t, 3 + c.kWorldPerU * l1, 1e-13);
    EXPECT_NEAR(high[1].t, 3 + c.kWorldPerU * l2, 1e-13);
    // And on a ray whose cell coordinates are not dyadic, where the offset would be rounded: the same hits
    // as without it.
    const glm::dvec3 d = glm::normalize(glm::dvec3(1, -1.05, 0.47));
    const Ray oblique{glm::dvec3(-0.55, 0.58, -0.03) - 3.0 * d, d};
    const std::vector<IsoHit> low = hits_of(oblique, field, 0.125);
    high = hits_of(oblique, lifted, offset + 0.125);
    ASSERT_EQ(low.size(), 2u);
    ASSERT_EQ(high.size(), 2u);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(high[k].t, low[k].t, 1e-13);
}

// A row of voxels along x (spacing 1, one layer in y and z) and the ray along +x from x = -10.
std::vector<IsoHit> row_hits(const std::vector<double>& row, double value) {
    const double n = double(row.size());
    const Field field(make_volume({std::int64_t(row.size()), 1, 1}, {1, 1, 1},
                                  [&](glm::dvec3 p) { return row[std::size_t(std::lround(p.x + n / 2 - 0.5))]; }));
    return hits_of({{-10, 0.1, -0.2}, {1, 0, 0}}, field, value);
}

TEST(Iso, TouchesAreNoHitAndPlateausAreInside) {
    // Centres at x = -(n-1)/2 .. (n-1)/2; t = x + 10. Every value is exact, so touches are exact.
    EXPECT_TRUE(row_hits({0, 1, 0}, 1).empty());  // touches 1 from below at one point: no length
    EXPECT_TRUE(row_hits({2, 1, 2}, 1).empty());  // touches from above: inside throughout
    // Equal over [-0.5, 0.5], back below: the plateau is inside, entered and left (as marching cubes
    // shows a 0/1 mask at isovalue 1).
    const std::vector<IsoHit> plateau = row_hits({0, 1, 1, 0}, 1);
    ASSERT_EQ(plateau.size(), 2u);
    EXPECT_NEAR(plateau[0].t, 9.5, 1e-14);
    EXPECT_NEAR(plateau[1].t, 10.5, 1e-14);
    expect_vec_near(plateau[0].normal, {-1, 0, 0}, 0);
    expect_vec_near(plateau[1].normal, {-1, 0, 0}, 0);
    // Reaches it at the last centre: inside over the clamp margin behind it, so that centre is a hit (the
    // exit face is not).
    const std::vector<IsoHit> last = row_hits({0, 0.5, 1}, 1);
    ASSERT_EQ(last.size(), 1u);
    EXPECT_NEAR(last[0].t, 11, 1e-14);
    const std::vector<IsoHit> across = row_hits({0, 1, 0}, 0.5);
    ASSERT_EQ(across.size(), 2u);
    EXPECT_NEAR(across[0].t, 9.5, 1e-14);
    EXPECT_NEAR(across[1].t, 10.5, 1e-14);
    // Equal over [-0.5, 0.5], then on to the other side: from below the hit is where it reached the value
    // (with the gradient of the rise), from above where it leaves it (with the gradient of the fall).
    const std::vector<IsoHit> up = row_hits({0, 1, 1, 2}, 1);
    ASSERT_EQ(up.size(), 1u);
    EXPECT_NEAR(up[0].t, 9.5, 1e-14);
    expect_vec_near(up[0].normal, {-1, 0, 0}, 0);
    const std::vector<IsoHit> down = row_hits({2, 1, 1, 0}, 1);
    ASSERT_EQ(down.size(), 1u);
    EXPECT_NEAR(down[0].t, 10.5, 1e-14);
    expect_vec_near(down[0].normal, {-1, 0, 0}, 0);
    // Exactly at a centre, between two rising pieces: one hit, not two.
    const std::vector<IsoHit> at_centre = row_hits({0, 1, 2}, 1);
    ASSERT_EQ(at_centre.size(), 1u);
    EXPECT_NEAR(at_centre[0].t, 10, 1e-14);
}

TEST(Iso, EnteringOrStartingInsideIsNoHit) {
    const Field field(ramp());  // value = x, centres to +-3.75, box x in [-4, 4]
    // Both ways through x = 0: one hit each, the gradient +x turned to face the ray.
    std::vector<IsoHit> h = hits_of({{10, 0.1, 0.2}, {-1, 0, 0}}, field, 0);
    ASSERT_EQ(h.size(), 1u);  // enters at 3.75 >= 0: inside, so the face at x = 4 is no hit
    EXPECT_NEAR(h[0].t, 10, 1e-14);
    expect_vec_near(h[0].normal, {1, 0, 0}, 0);
    h = hits_of({{-10, 0.1, 0.2}, {1, 0, 0}}, field, 0);
    ASSERT_EQ(h.size(), 1u);  // leaves at 3.75 >= 0: inside, so the exit face is no hit either
    expect_vec_near(h[0].normal, {-1, 0, 0}, 0);
    // Everything inside: no hit either way.
    EXPECT_TRUE(hits_of({{10, 0.1, 0.2}, {-1, 0, 0}}, field, -5).empty());
    EXPECT_TRUE(hits_of({{-10, 0.1, 0.2}, {1, 0, 0}}, field, -5).empty());
    // Entering just inside: one hit where it leaves, 0.05 past the clamp margin.
    h = hits_of({{10, 0.1, 0.2}, {-1, 0, 0}}, field, 3.7);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, 6.3, 1e-14);
    // Entering exactly at the value, then falling below it: inside over the clamp margin, so where it
    // falls below (the last centre) is a hit; the face is not.
    h = hits_of({{10, 0.1, 0.2}, {-1, 0, 0}}, field, kRampCentre);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, 10 - kRampCentre, 1e-14);
    // An eye inside the box sees only what lies in front of it, from the side it stands on.
    EXPECT_TRUE(hits_of({{2, 0.1, 0.2}, {1, 0, 0}}, field, 0).empty());
    h = hits_of({{2, 0.1, 0.2}, {1, 0, 0}}, field, 3);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, 1, 1e-14);
    // A zero-length chord (the edge x = 4, y = 1 only) and a miss: nothing.
    EXPECT_TRUE(hits_of({{3, 2, 0.2}, glm::normalize(glm::dvec3(1, -1, 0))}, field, 0).empty());
    EXPECT_TRUE(hits_of({{-10, 1.5, 0}, {1, 0, 0}}, field, 0).empty());
}

TEST(Iso, ConstantVolumeAtTheIsovalueHasNoHitAndNoNaN) {
    const Field field(make_volume({5, 7, 4}, {0.6, 0.3, 0.9}, [](glm::dvec3) { return 2.5; }));
    Camera cam = looking({2, -3, 4}, {0, 0, 0}, {0, 0, 1}, Projection::perspective);
    RenderSettings settings;
    settings.width = 16;
    settings.height = 12;
    settings.background = {0.1, 0.2, 0.3, 0.4};
    for (double value : {2.5, 2.4, 2.6}) {
        const std::vector<IsoSurface> surfaces = {IsoSurface{value, {1, 1, 1}, 1}};
        for (ShadingModel model : {ShadingModel::none, ShadingModel::phong}) {
            Shading shading;
            shading.model = model;
            const IsoImage image = render_iso(cam, settings, field, surfaces_of(surfaces), shading);
            ASSERT_EQ(image.depth.size(), 16u * 12u);
            for (std::size_t n = 0; n < image.depth.size(); ++n) {
                EXPECT_EQ(image.frame.rgba[n], glm::vec4(0.1f, 0.2f, 0.3f, 0.4f));
                EXPECT_EQ(image.depth[n], INFINITY);
                EXPECT_EQ(image.normal[n], glm::dvec3(0.0));
                EXPECT_TRUE(std::isnan(image.value[n]));
            }
        }
    }
}

TEST(Iso, NormalsAreTheTrilinearGradientFacingTheRay) {
    // value = 2x + 3y - z: reproduced exactly by trilinear interpolation (dyadic centres and values), so
    // its gradient is (2, 3, -1) in world units wherever the point lies between the outer centres, and the
    // clamped axis drops out in the margin.
    const glm::dvec3 spacing(0.5, 0.75, 0.25);
    const Field field(make_volume({6, 5, 7}, spacing, [](glm::dvec3 p) { return 2 * p.x + 3 * p.y - p.z; }));
    const glm::dvec3 centres = field.extent() / 2.0 - spacing / 2.0;  // the outer centres, each axis
    Camera cam = looking({4, -5, 3}, {0.1, 0, -0.1}, {0, 0, 1}, Projection::perspective);
    cam.fov_y_degrees = 24;
    int checked = 0, in_margin = 0;
    for (std::uint32_t p = 0; p < 64; ++p) {
        const Ray r = pixel_ray(cam, 8, 8, p % 8, p / 8);
        for (const IsoHit& hit : hits_of(r, field, 0.4)) {
            const glm::dvec3 x = r.origin + hit.t * r.direction;
            EXPECT_NEAR(field.sample(x), 0.4, 1e-13);
            glm::dvec3 g(2, 3, -1);
            for (int a = 0; a < 3; ++a)
                if (std::abs(x[a]) > centres[a]) g[a] = 0;
            in_margin += g != glm::dvec3(2, 3, -1);
            g = glm::normalize(g);
            if (glm::dot(g, r.direction) > 0) g = -g;
            expect_vec_near(hit.normal, g, 1e-12);
            EXPECT_LE(glm::dot(hit.normal, r.direction), 0);
            ++checked;
        }
    }
    EXPECT_GE(checked, 20);
    EXPECT_GE(in_margin, 1);
    // Along +y in the x margin (x = 1.4 beyond the centre at 1.25): value = 2.5 + 3y - z, gradient
    // (0, 3, -1); in the corner margin of x and z (z = 0.8 beyond 0.75) it is (0, 3, 0).
    std::vector<IsoHit> h = hits_of({{1.4, -5, 0.1}, {0, 1, 0}}, field, 0.4);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, 5 - 2.0 / 3, 1e-14);
    expect_vec_near(h[0].normal, glm::normalize(glm::dvec3(0, -3, 1)), 1e-15);
    h = hits_of({{1.4, -5, 0.8}, {0, 1, 0}}, field, 0.4);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, 5 - (0.4 - 2.5 + 0.75) / -3, 1e-14);
    expect_vec_near(h[0].normal, {0, -1, 0}, 0);
}

TEST(Iso, ZeroGradientFacesTheRay) {
    // value = C + (2fx - 1)(2fy - 1)(2fz - 1) in the one cell of a 2x2x2 volume, C = 1e6: at the cell's
    // centre all three factors vanish, so the value crosses C there with zero gradient (a triple root).
    // Bisection on a triple root lands ~eps^(1/3) away, where |g| ~ 1e-9: rounding noise next to the
    // data's magnitude, and no direction. The normal is -direction.
    const double C = 1e6;
    const Field field(make_volume({2, 2, 2}, {1, 1, 1}, [&](glm::dvec3 p) {
        return C + (p.x > 0 ? 1 : -1) * (p.y > 0 ? 1 : -1) * (p.z > 0 ? 1 : -1);
    }));
    const glm::dvec3 origin(-0.3, -0.4, -0.5);
    const Ray ray{origin, glm::normalize(-origin)};
    const std::vector<IsoHit> h = hits_of(ray, field, C);
    ASSERT_EQ(h.size(), 1u);
    EXPECT_NEAR(h[0].t, glm::length(origin), 1e-4);
    EXPECT_EQ(h[0].normal, -ray.direction);
}

TEST(Iso, NestedTransparentSpheresCompositeInRayOrder) {
    const Field field(sphere_volume());
    // Listed inner first: the order of the list is not the order along the ray.
    const glm::dvec3 c_inner(0.9, 0.2, 0.1), c_outer(0.1, 0.3, 0.8);
    const double a_inner = 0.6, a_outer = 0.25;
    std::vector<IsoSurface> surfaces = {IsoSurface{3, c_inner, a_inner}, IsoSurface{0, c_outer, a_outer}};
    Shading flat;
    flat.model = ShadingModel::none;
    const glm::dvec4 bg(0.05, 0.1, 0.15, 0.5);
    // Along +x through the centre: outer, inner, inner, outer.
    const Ray ray{{-20, 0, 0}, {1, 0, 0}};
    const std::vector<IsoHit> hits = iso_hits(ray, field, surfaces_of(surfaces));
    ASSERT_EQ(hits.size(), 4u);
    EXPECT_EQ(hits[0].surface, 1u);
    EXPECT_EQ(hits[1].surface, 0u);
    EXPECT_EQ(hits[2].surface, 0u);
    EXPECT_EQ(hits[3].surface, 1u);
    const double to = 1 - a_outer, ti = 1 - a_inner;
    const glm::dvec3 rgb =
        a_outer * c_outer + to * a_inner * c_inner + to * ti * a_inner * c_inner + to * ti * ti * a_outer * c_outer;
    const double T = to * to * ti * ti;
    std::optional<IsoHit> first;
    const glm::dvec4 c = shade_iso_ray(ray, field, surfaces_of(surfaces), flat, bg, &first);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[i], rgb[i] + T * bg[i], 1e-15);
    EXPECT_NEAR(c.a, 1 - T + T * bg.a, 1e-15);
    ASSERT_TRUE(first);
    EXPECT_EQ(first->surface, 1u);
    EXPECT_NEAR(first->t, 20 - kSphereRadius, 0.05);
    // The same through render_iso (one orthographic pixel on the axis), with its depth and value planes.
    Camera cam = looking({-20, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    RenderSettings settings;
    settings.width = 1;
    settings.height = 1;
    settings.background = bg;
    IsoImage image = render_iso(cam, settings, field, surfaces_of(surfaces), flat);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(image.frame.rgba[0][i], float(c[i]), 1e-7);
    EXPECT_EQ(image.depth[0], hits[0].t);
    EXPECT_EQ(image.normal[0], hits[0].normal);
    EXPECT_EQ(image.value[0], 0);
    // An opaque outer shell hides everything behind it, the background included.
    surfaces[1].opacity = 1;
    image = render_iso(cam, settings, field, surfaces_of(surfaces), flat);
    EXPECT_EQ(image.frame.rgba[0], glm::vec4(glm::vec3(c_outer), 1.0f));
    // An opaque inner one: the outer shell in front of it, then the inner colour, nothing after.
    surfaces[1].opacity = a_outer;
    surfaces[0].opacity = 1;
    image = render_iso(cam, settings, field, surfaces_of(surfaces), flat);
    const glm::dvec3 front = a_outer * c_outer + to * c_inner;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(image.frame.rgba[0][i], float(front[i]), 1e-7);
    EXPECT_EQ(image.frame.rgba[0].a, 1.0f);
}

TEST(Iso, PhongHeadlightOnAKnownNormal) {
    const IsoSurface surface{0, {0.8, 0.4, 0.2}, 1};
    const glm::dvec3 n = glm::normalize(glm::dvec3(1, 2, 2)), d = glm::normalize(glm::dvec3(-0.5, -1, -3));
    const double nl = std::abs(glm::dot(n, d));
    const glm::dvec3 expected = surface.color * (0.2 + 0.7 * nl) + glm::dvec3(0.3 * std::pow(nl, 32));
    expect_vec_near(shade_hit(surface, n, d, Shading{}), expected, 1e-15);
    // Two-sided: the back of the same normal shades the same. Parameters are parameters.
    expect_vec_near(shade_hit(surface, -n, d, Shading{}), expected, 1e-15);
    const Shading custom{ShadingModel::phong, 0.1, 0.5, 0.9, 4};
    expect_vec_near(shade_hit(surface, n, d, custom),
                    surface.color * (0.1 + 0.5 * nl) + glm::dvec3(0.9 * std::pow(nl, 4)), 1e-15);
    expect_vec_near(shade_hit(surface, n, d, Shading{ShadingModel::none}), surface.color, 0);
    // Rendered: the plane value = z (normal +z) seen by an orthographic camera looking down at a slant,
    // over a background: opaque, so the background does not show.
    const Field field(make_volume({8, 8, 8}, {0.5, 0.5, 0.5}, [](glm::dvec3 p) { return p.z; }));
    Camera cam = looking({1, -2, 6}, {0, 0, 0}, {0, 0, 1}, Projection::orthographic);
    cam.ortho_height = 0.5;
    RenderSettings settings;
    settings.width = 3;
    settings.height = 3;
    settings.background = {1, 1, 1, 1};
    const std::vector<IsoSurface> surfaces = {IsoSurface{0.25, surface.color, 1}};
    const IsoImage image = render_iso(cam, settings, field, surfaces_of(surfaces), Shading{});
    const glm::dvec3 forward = glm::normalize(glm::dvec3(-1, 2, -6));
    const double cz = std::abs(forward.z);
    const glm::dvec3 lit = surface.color * (0.2 + 0.7 * cz) + glm::dvec3(0.3 * std::pow(cz, 32));
    for (std::size_t k = 0; k < 9; ++k) {
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(image.frame.rgba[k][i], float(lit[i]), 1e-6);
        EXPECT_EQ(image.frame.rgba[k].a, 1.0f);
        expect_vec_near(image.normal[k], {0, 0, 1}, 1e-15);
        EXPECT_EQ(image.value[k], 0.25);
    }
    // The centre pixel's ray starts at the eye and meets z = 0.25 after (6 - 0.25) / |forward.z|.
    EXPECT_NEAR(image.depth[4], 5.75 / cz, 1e-13);
}

TEST(Iso, BadSurfacesAndShadingAreErrors) {
    const Field field(ramp());
    const Ray ray{{-10, 0, 0}, {1, 0, 0}};
    auto hits_with = [&](IsoSurface s) {
        const std::vector<IsoSurface> v = {s};
        return iso_hits(ray, field, surfaces_of(v));
    };
    EXPECT_THROW(hits_with(IsoSurface{NAN, {1, 1, 1}, 1}), InputError);
    EXPECT_THROW(hits_with(IsoSurface{INFINITY, {1, 1, 1}, 1}), InputError);
    EXPECT_THROW(hits_with(IsoSurface{0, {1, 1, 1}, 1.5}), InputError);
    EXPECT_THROW(hits_with(IsoSurface{0, {1, 1, 1}, -0.1}), InputError);
    EXPECT_THROW(hits_with(IsoSurface{0, {1, -1, 1}, 1}), InputError);
    EXPECT_NO_THROW(hits_with(IsoSurface{0, {3, 1, 1}, 0}));
    const std::vector<IsoSurface> ok = {IsoSurface{0, {1, 1, 1}, 1}};
    Shading bad;
    bad.ks = -1;
    EXPECT_THROW(shade_iso_ray(ray, field, surfaces_of(ok), bad, glm::dvec4(0.0)), InputError);
    bad = Shading{};
    bad.shininess = NAN;
    EXPECT_THROW(shade_iso_ray(ray, field, surfaces_of(ok), bad, glm::dvec4(0.0)), InputError);
    // No surfaces: the background.
    EXPECT_EQ(shade_iso_ray(ray, field, {}, Shading{}, glm::dvec4(0.5)), glm::dvec4(0.5));
}

}  // namespace
}  // namespace volcast::reference
