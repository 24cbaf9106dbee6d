#pragma once
// The independent CPU reference renderer: the oracle that judges the GPU kernels.
//
// Written from the scene contract (docs/scene-format.md) alone, in double precision, sharing no math with
// glsl/. It integrates the emission-absorption integral along each ray's whole chord through the closed
// box, to far better than float32 precision, and ignores render.step and render.early_termination: it is
// the exact answer a march approximates. See reference.cpp for the method and its error budget.
// It also gives the maximum, minimum and mean of the reconstructed value along the same chords (MIP,
// MinIP, average projections), exactly up to rounding, and the isosurfaces of the reconstructed field
// (every crossing of every isovalue along the chord, found to the last bit, shaded and composited).
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "core/frame.h"
#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::reference {

struct Options {
    // A node interval is split until the extinction times its length is at most this: Gauss-Legendre with
    // 8 nodes integrates exp(-kappa s) over an optical depth d with relative error ~1.7e-23 d^17
    // (the 2n-th derivative remainder), i.e. < 1e-17 at d = 2.
    double max_optical_depth = 2.0;
    // Accepted local optical-depth error of one node interval, weighted by the transmittance in front of
    // it; estimated from the degree 6-7 Legendre coefficients of kappa on the interval. 1e-12 left 2e-10
    // errors next to alpha = 1; 1e-14 costs ~10% more time and leaves ~2e-12.
    double tolerance = 1e-14;
    // Every smooth interval is first cut into this many equal parts (1 = none): only to check convergence.
    int min_subdivisions = 1;
    // The ray stops once transmittance * max(1, brightest rgb) is below this: what is left cannot matter.
    double negligible = 1e-16;
    int threads = 2;
};

struct Ray {
    glm::dvec3 origin{0.0};
    glm::dvec3 direction{0.0, 0.0, 1.0};  // unit length: t is a world distance
};

// The part [t0, t1] of a ray inside the closed box, clipped to t >= 0. Empty when t1 < t0.
struct Chord {
    double t0 = 0.0;
    double t1 = -1.0;
    bool empty() const { return t1 < t0; }
    double length() const { return empty() ? 0.0 : t1 - t0; }
};

// The ray through the centre of pixel (px, py), py = 0 the top row, exactly as the contract writes it.
// Throws InputError when the camera has no view direction or `up` is parallel to it.
Ray pixel_ray(const scene::Camera& camera, std::uint32_t width, std::uint32_t height, std::uint32_t px,
              std::uint32_t py);

// The chord of `ray` through the closed box of size `extent` centred on the origin. A ray lying in a face
// plane is inside; a ray that only touches an edge or corner has a zero-length chord.
Chord box_chord(const Ray& ray, glm::dvec3 extent);

struct Classified {
    glm::dvec3 rgb{0.0};
    double alpha = 0.0;  // clamped to [0, 1 - 1e-6]
};

// Cropping and clip planes (render.crop, render.clip_planes): the closed crop box [min, max] and, per
// plane, the closed half-space dot(x - point, normal) >= 0 (the normal, of any non-zero length, points
// into what is kept).
struct Clipping {
    std::optional<std::pair<glm::dvec3, glm::dvec3>> crop;  // min, max (world)
    std::vector<std::pair<glm::dvec3, glm::dvec3>> planes;  // point, normal
    bool empty() const { return !crop && planes.empty(); }
};

// `chord` cut to what `clipping` keeps: an interval, cut analytically (empty when nothing is left).
Chord clip_chord(const Ray& ray, Chord chord, const Clipping& clipping);

// The transfer function at a data value: piecewise linear, clamped outside the first and last point.
// At a step (two equal values) the function is right-continuous: the value takes the later point.
Classified classify(const scene::TransferFunction& tf, double value);
// kappa(v) = -ln(1 - a(v)) / opacity_unit, per world length.
double extinction(const scene::TransferFunction& tf, double value);

// The volume in data units (scale * stored + offset) as doubles, reconstructed trilinearly between voxel
// centres with clamp-to-edge inside the box.
// "nan": "transparent": NaN voxels (kept in the volume as NaN, or already marked: Volume::nan_cells) make
// every cell they are a corner of hold no field: nothing is emitted, absorbed, projected or hit there, and
// an isosurface's sides are new after it. Elsewhere (central differences reaching them) they read as the
// volume's lowest value.
class Field {
public:
    explicit Field(const volume::Volume& volume);  // throws InputError on bad dims or a short voxel buffer

    double voxel(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return values_[std::size_t((k * dims_[1] + j) * dims_[0] + i)];
    }
    // Trilinear reconstruction at a world point (meaningful inside the box; clamps outside it).
    double sample(glm::dvec3 world) const;
    // Whether the cell with corner voxels i0 .. i1 per axis (i1 = i0 or i0 + 1, clamped) holds no field.
    bool absent(const std::int64_t i0[3], const std::int64_t i1[3], const std::int64_t cell[3]) const;
    bool has_absent_cells() const { return !nan_voxel_.empty() || nan_cells_.has_value(); }

    // What every mode integrates or searches along a ray: its chord through the box, cut by the clipping
    // (none by default).
    void set_clipping(Clipping clipping) { clipping_ = std::move(clipping); }
    Chord chord(const Ray& ray) const { return clip_chord(ray, box_chord(ray, extent()), clipping_); }

    const std::array<std::int64_t, 3>& dims() const { return dims_; }
    glm::dvec3 spacing() const { return spacing_; }
    glm::dvec3 extent() const { return glm::dvec3(dims_[0], dims_[1], dims_[2]) * spacing_; }

private:
    std::array<std::int64_t, 3> dims_{};
    glm::dvec3 spacing_{1.0};
    std::vector<double> values_;
    std::vector<bool> nan_voxel_;  // per voxel, where the volume holds NaN (empty: none)
    std::optional<volume::NanCells> nan_cells_;
    Clipping clipping_;
};

// ------------------------------------------------------------------------------------------- lighting
enum class ShadingModel : std::uint8_t {
    none,   // c = color
    phong,  // two-sided Blinn-Phong under a headlight at the ray origin (below)
};

// A directional light: the direction toward it, in world space or in the camera's frame (x right, y up,
// z toward the viewer, i.e. against the view direction). Need not be unit length; not zero.
struct Light {
    glm::dvec3 direction{0.0, 0.0, 1.0};
    bool camera_space = false;
};

// Two-sided Blinn-Phong: c = color * (ka + kd |n.l|) + ks |n.h|^shininess (0^0 = 1), v = -direction,
// h = normalize(l + v) (no highlight where l = -v). Without a light, the headlight: l = v = h = -direction.
// ka, kd, ks, shininess finite and >= 0.
struct Shading {
    ShadingModel model = ShadingModel::phong;
    double ka = 0.2;  // ambient
    double kd = 0.7;  // diffuse
    double ks = 0.3;  // specular (white)
    double shininess = 32;
    std::optional<Light> light;  // absent: the headlight
};

// Lit DVR: the colour emitted at a point is the TF's rgb lit by `shading` with the normal n = g / |g| of
// the gradient g of the reconstructed field f taken as central differences one voxel apart,
// g_a(x) = (f(x + s_a e_a) - f(x - s_a e_a)) / (2 s_a) (s the spacing, f clamp-to-edge everywhere), faded
// in by w = smoothstep(0, gradient_threshold, |g|) = q^2 (3 - 2q), q = min(1, |g| / threshold):
// c = (1 - w) rgb + w (rgb (ka + kd |n.l|) + ks |n.h|^shininess). Threshold 0: w = 1 wherever g != 0.
// The extinction is the unlit one.
struct DvrLighting {
    Shading shading;                // model phong; light in world space (render_dvr converts camera space)
    double gradient_threshold = 0;  // data units per world length, >= 0
};

// The lit colour of one sample: `rgb` under `lighting` with gradient `gradient` seen along unit `direction`.
glm::dvec3 lit_sample(glm::dvec3 rgb, glm::dvec3 gradient, glm::dvec3 direction, const DvrLighting& lighting);

// The central-difference gradient above, at a world point.
glm::dvec3 central_gradient(const Field& field, glm::dvec3 world);

// One ray's premultiplied RGBA over its chord, without background: rgb = I, alpha = 1 - T_end.
// `transmittance`, if given, receives T_end (more precise than 1 - alpha when T_end is near 1).
// With `lighting` (its light in world space), lit DVR.
glm::dvec4 integrate_ray(const Ray& ray, const Field& field, const scene::TransferFunction& tf,
                         const Options& options = {}, double* transmittance = nullptr,
                         const DvrLighting* lighting = nullptr);

// integrate_ray with the background composited under it: out = I + T_end * bg, all four channels.
glm::dvec4 shade_ray(const Ray& ray, const Field& field, const scene::TransferFunction& tf, glm::dvec4 background,
                     const Options& options = {});

// The whole image: width, height and background from `settings`; step and early termination are ignored.
// With `lighting`, lit DVR (its light may be in camera space).
Frame render_dvr(const scene::Camera& camera, const scene::TransferFunction& tf, const scene::RenderSettings& settings,
                 const volume::Volume& volume, const Options& options = {},
                 const std::optional<DvrLighting>& lighting = std::nullopt);
Frame render_dvr(const scene::Camera& camera, const scene::TransferFunction& tf, const scene::RenderSettings& settings,
                 const Field& field, const Options& options = {},
                 const std::optional<DvrLighting>& lighting = std::nullopt);

// What a scene's render settings ask of the reference, read from the contract (docs/scene-format.md):
// the shading terms and light; the lit-DVR lighting with the contract's default gradient threshold (1/100
// of the TF's value span, that of its points, its shapes' supports (Gaussians to 6 sigma) or its picture's
// value range, per smallest spacing) unless the scene gives one; the crop box and clip planes.
Shading shading_of(const scene::RenderSettings& settings);
DvrLighting lighting_of(const scene::RenderSettings& settings, const scene::TransferFunction& tf, glm::dvec3 spacing);
Clipping clipping_of(const scene::RenderSettings& settings);

// ------------------------------------------------------------------------------------------- projections
// What a ray reports of the reconstructed value along its chord, instead of integrating emission: the
// maximum (MIP), the minimum (MinIP) or the mean. Exact to rounding: on every piece of the chord between
// voxel-centre planes the value is one cubic, whose extremes and integral have closed forms.
enum class ProjectionMode : std::uint8_t { maximum, minimum, average };

// The closed range lo <= v <= hi of data values an average counts (lo may equal hi; either may be
// infinite). Only the parts of the chord where the value lies in it count, in the integral and the length.
struct ValueRange {
    double lo = 0;
    double hi = 0;
};

// The data value `ray` sees: the max, min or mean of the trilinear value over its chord through the closed
// box. std::nullopt when the chord is empty or has zero length (a ray touching only an edge or corner, an
// eye on a face looking away: a chord of length 0 contributes nothing), for an average also when no part
// of positive length lies in `range`. `range` is for averages only: with maximum or minimum it is an
// InputError, as is lo > hi or a NaN bound.
std::optional<double> ray_value(const Ray& ray, const Field& field, ProjectionMode mode,
                                std::optional<ValueRange> range = {});

// A projected value's pixel, with the background composited under it: the TF at `value` gives rgb and
// alpha a (clamped to [0, 1] only: not the 1 - 1e-6 that keeps extinction finite), c = (rgb * a, a), and
// out = c + (1 - a) * background in all four channels. No value (std::nullopt) is the background alone.
glm::dvec4 shade_value(const scene::TransferFunction& tf, std::optional<double> value, glm::dvec4 background);

// The whole image of a projection: width, height and background from `settings` (its step and early
// termination do not apply; only `options.threads` is used). `values`, if given, receives the ray_value
// of every pixel, row-major like Frame::rgba, NaN where there is none.
Frame render_projection(const scene::Camera& camera, const scene::TransferFunction& tf,
                        const scene::RenderSettings& settings, const Field& field, ProjectionMode mode,
                        std::optional<ValueRange> range = {}, std::vector<double>* values = nullptr,
                        const Options& options = {});

// ------------------------------------------------------------------------------------------- isosurfaces
// Surfaces of the reconstructed field itself: where the trilinear value along a ray's chord crosses an
// isovalue, exactly (to rounding) rather than where a march first sees a sample past it.

struct IsoSurface {
    double value = 0;       // the isovalue, data units; finite
    glm::dvec3 color{1.0};  // finite, >= 0 (radiance; may exceed 1)
    double opacity = 1;     // in [0, 1]; 1 is opaque: nothing behind it is seen
};

struct IsoHit {
    double t = 0;             // distance from the ray origin
    std::size_t surface = 0;  // index into the surface list
    glm::dvec3 normal{0.0};   // unit, facing the ray origin: dot(normal, direction) <= 0
};

// Every hit of every surface along the chord of `ray` through the closed box, in ray order (ties by
// surface index). The inside of surface s is where the field f >= value; a hit is a point where the ray
// enters or leaves the inside; an inside of zero length (a touch: f reaches the value at one point and
// falls back) is no hit; the box faces are not surfaces: the side the ray enters on is where it starts,
// so entering (or starting) inside gives no hit there, nor does leaving. A plateau at exactly the value is
// inside: reached from below and left below it gives two hits, at its ends. A constant volume has no hit,
// whatever its value. The normal
// is the normalized gradient of the trilinear interpolant (world units; an axis in the clamp-to-edge
// margin has derivative 0) in the cell the hit lies in, flipped to face the ray origin. Where the gradient
// vanishes (|g| <= 1e-12 * (largest |corner value| / smallest spacing)) at a hit where the ray enters the
// cell (the face of a plateau at the value), the cell the ray came from gives it; -direction where both
// vanish.
// Throws InputError on a surface with a NaN or infinite value, an opacity outside [0, 1] or a negative
// or non-finite color.
std::vector<IsoHit> iso_hits(const Ray& ray, const Field& field, std::span<const IsoSurface> surfaces);

// The colour a hit reflects: `surface.color` (ShadingModel::none) or the Blinn-Phong of `shading` (its
// light in world space) with unit `normal` and unit ray `direction`.
glm::dvec3 shade_hit(const IsoSurface& surface, glm::dvec3 normal, glm::dvec3 direction, const Shading& shading);

// One iso ray's pixel: the hits composited front to back, out += T * opacity * c, T *= 1 - opacity,
// stopping after the first hit of opacity 1; then (out, 1 - T) + T * background in all four channels.
// `first`, if given, receives the first hit (std::nullopt when there is none).
glm::dvec4 shade_iso_ray(const Ray& ray, const Field& field, std::span<const IsoSurface> surfaces,
                         const Shading& shading, glm::dvec4 background, std::optional<IsoHit>* first = nullptr);

// An iso image and what lies behind each pixel, row-major like Frame::rgba: the first hit's depth (t,
// +inf where there is none), normal ((0, 0, 0) where none) and isovalue (NaN where none). frame.aovs is
// left empty: these planes are doubles, to compare a GPU's float AOVs against.
struct IsoImage {
    Frame frame;
    std::vector<double> depth;
    std::vector<glm::dvec3> normal;
    std::vector<double> value;
};

// The whole image: width, height and background from `settings` (its mode, step and early termination
// do not apply; only `options.threads` is used).
IsoImage render_iso(const scene::Camera& camera, const scene::RenderSettings& settings, const Field& field,
                    std::span<const IsoSurface> surfaces, const Shading& shading, const Options& options = {});

}  // namespace volcast::reference
