// The CPU reference renderer. Written from the scene contract only; it must not share math with glsl/.
//
// Method (per ray):
//  1. The chord [t0, t1] through the closed box (slab test; a ray lying in a face plane is inside).
//  2. The chord is cut at every plane through voxel centres, x = -extent/2 + (m + 0.5) * spacing for
//     m = 0 .. n-1, and at the box faces. Between two cuts every axis stays in one cell (or in the
//     clamp-to-edge margin), so the trilinear interpolant along the ray is one cubic polynomial v(u) of
//     the local parameter u in [0, 1]. It is built exactly from the 8 corner values.
//  3. The transfer function is smooth (linear) between its control-point values, and kappa has one more
//     kink where a(v) reaches the clamp 1 - 1e-6. Each cubic piece is cut again where v(u) crosses any of
//     these break values: the cubic is split at its critical points into monotone segments and each
//     crossing is found by bisection to the last bit. Splitting at the roots (rather than hoping enough
//     sub-intervals smear a kink or a step) keeps the integrand analytic on every interval, which is what
//     makes Gauss quadrature converge spectrally; steps (equal values) become exact jumps.
//  4. On each smooth interval the pair (tau, I) obeys tau' = kappa, I' = rgb kappa exp(-tau). It is
//     advanced by the 8-stage Gauss-Legendre collocation method: tau at the nodes from the integrated
//     Lagrange interpolant of kappa (the matrix `collocation` below), I from the Gauss weights. Because
//     kappa does not depend on tau, this is explicit, and it is the Gauss Runge-Kutta method of order 16
//     at interval ends. An interval is halved while kappa * length > Options::max_optical_depth (keeps
//     exp(-tau) resolved: relative error ~1.7e-23 d^17) or while the Legendre coefficients of kappa on it
//     are too large (near-singular log where a(v) approaches 1): the degree 6-7 tail, extrapolated by
//     its geometric decay where that is fast and taken as is where it is not, times the interval length
//     and the transmittance in front, is held below Options::tolerance. Measured: default vs. 8-64x
//     forced refinement agree to <= 4e-12 in RGBA on random data, opacity units 0.002 .. 100.
//  5. The ray stops when the transmittance times the brightest colour is below Options::negligible
//     (1e-16): whatever lies behind cannot change the result. render.early_termination is not used.
//
// Projections (ray_value, render_projection) share steps 1 and 2 and then use the closed forms of the
// cubic on each piece: its extremes at the ends or at the roots of its derivative, its integral from the
// antiderivative, cut where it crosses the bounds of a value range. See ProjectionTracer.
//
// Isosurfaces (iso_hits, render_iso) share steps 1 and 2 too: each cubic piece is split at the real roots
// of its derivative into monotone segments, on each of which the value crosses an isovalue at most once,
// found by bisection to the last bit; the side of each surface is carried along the whole chord so that a
// hit is a change of side, never a box face or a mere touch. The normal is the trilinear interpolant's
// analytic gradient in the hit's cell. See IsoTracer.
#include "reference.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <thread>

#include <glm/geometric.hpp>

#include "core/error.h"

namespace volcast::reference {
namespace {

// The contract's clamp on interpolated alpha, so that kappa stays finite.
constexpr double kAlphaMax = 1.0 - 1e-6;
constexpr int kNodes = 8;
// Halving an interval 40 times leaves ~1e-12 of a voxel: far below any feature a cubic piece can carry.
constexpr int kMaxDepth = 40;
// Node evaluations allowed per cubic piece before splitting stops: a guard against pathological inputs
// (or tolerances below rounding) turning the bisection tree exponential. Normal pieces use 1-20.
constexpr int kPieceBudget = 4096;

// Gauss-Legendre rule on [0, 1], the collocation matrix of the Gauss Runge-Kutta method and the rows that
// turn node values into Legendre coefficients 4..7.
struct GaussRule {
    double x[kNodes];
    double w[kNodes];
    double collocation[kNodes][kNodes];  // integral from 0 to x[i] of the Lagrange basis polynomial j
    double legendre[4][kNodes];          // coefficient k = 4 + r of sum_k c_k P_k(2x - 1)

    GaussRule() {
        // Nodes on [-1, 1] by Newton's method on P_8 (standard starting guesses, converged to 1 ulp).
        for (int i = 0; i < kNodes; ++i) {
            double z = std::cos(std::numbers::pi * (i + 0.75) / (kNodes + 0.5));
            double dp = 0;
            for (int iter = 0; iter < 100; ++iter) {
                double p0 = 1, p1 = 0;
                for (int n = 1; n <= kNodes; ++n) {
                    const double p2 = p1;
                    p1 = p0;
                    p0 = ((2.0 * n - 1) * z * p1 - (n - 1.0) * p2) / n;
                }
                dp = kNodes * (z * p0 - p1) / (z * z - 1);
                const double dz = p0 / dp;
                z -= dz;
                if (std::abs(dz) < 1e-17) break;
            }
            x[kNodes - 1 - i] = 0.5 * (1 + z);
            w[kNodes - 1 - i] = 1.0 / ((1 - z * z) * dp * dp);  // 2/((1-z^2)P'^2) halved for [0, 1]
        }
        auto lagrange = [&](int j, double y) {
            double l = 1;
            for (int m = 0; m < kNodes; ++m)
                if (m != j) l *= (y - x[m]) / (x[j] - x[m]);
            return l;
        };
        for (int i = 0; i < kNodes; ++i)
            for (int j = 0; j < kNodes; ++j) {
                double s = 0;  // exact: the integrand has degree 7
                for (int q = 0; q < kNodes; ++q) s += w[q] * lagrange(j, x[i] * x[q]);
                collocation[i][j] = x[i] * s;
            }
        for (int i = 0; i < kNodes; ++i) {
            const double z = 2 * x[i] - 1;
            double p[kNodes];
            p[0] = 1;
            p[1] = z;
            for (int n = 2; n < kNodes; ++n) p[n] = ((2.0 * n - 1) * z * p[n - 1] - (n - 1.0) * p[n - 2]) / n;
            for (int r = 0; r < 4; ++r) legendre[r][i] = (2.0 * (4 + r) + 1) * w[i] * p[4 + r];
        }
    }
};

const GaussRule& gauss() {
    static const GaussRule rule;
    return rule;
}

// The transfer function, flattened for evaluation, with the data values where it is not smooth.
struct PreparedTf {
    std::vector<double> values;
    std::vector<glm::dvec3> rgb;
    std::vector<double> alpha;
    std::vector<double> breaks;  // sorted: control-point values and where a(v) crosses kAlphaMax
    double inv_unit = 1;
    double max_rgb = 0;
    // A 2-D TF over (value, gradient magnitude), instead of the points: its shapes, and per shape the
    // closed value interval where it can be non-zero.
    std::vector<scene::TransferShape> shapes;
    std::vector<std::pair<double, double>> support;
    std::optional<scene::TransferImage> image;  // or a picture of one

    explicit PreparedTf(const scene::TransferFunction& tf) {
        if (!(tf.opacity_unit > 0) || !std::isfinite(tf.opacity_unit))
            throw InputError("reference: transfer_function.opacity_unit must be a positive length, got " +
                             std::to_string(tf.opacity_unit));
        inv_unit = 1.0 / tf.opacity_unit;
        shapes = tf.shapes;
        image = tf.image;
        if (image) {
            if (image->pixels.size() != std::size_t(image->width) * image->height || image->pixels.empty())
                throw InputError("reference: a transfer function image needs width * height pixels");
            // The bilinear blend kinks at every column centre.
            const double lo = image->value_range[0], step = (image->value_range[1] - lo) / image->width;
            for (std::uint32_t i = 0; i < image->width; ++i) breaks.push_back(lo + (i + 0.5) * step);
            for (const auto& px : image->pixels)
                max_rgb = std::max({max_rgb, double(px.r), double(px.g), double(px.b)});
        }
        for (const auto& s : shapes) {
            // A Gaussian is cut to zero beyond 6 sigma (the contract), so its support is finite.
            const double lo = s.kind == scene::ShapeKind::box ? s.value[0] : s.value[0] - 6 * s.value[1];
            const double hi = s.kind == scene::ShapeKind::box ? s.value[1] : s.value[0] + 6 * s.value[1];
            support.emplace_back(lo, hi);
            breaks.push_back(lo);  // where the TF jumps along the value axis
            breaks.push_back(hi);
            max_rgb = std::max({max_rgb, s.rgb.r, s.rgb.g, s.rgb.b});
        }
        for (std::size_t k = 0; k < tf.points.size(); ++k) {
            const scene::ControlPoint& p = tf.points[k];
            if (k > 0 && p.value < tf.points[k - 1].value)
                throw InputError("reference: transfer_function points must be non-decreasing in value");
            values.push_back(p.value);
            rgb.push_back(p.rgb);
            alpha.push_back(p.alpha);
            breaks.push_back(p.value);
            max_rgb = std::max({max_rgb, p.rgb.r, p.rgb.g, p.rgb.b});
            if (k > 0) {
                const double a0 = tf.points[k - 1].alpha, a1 = p.alpha;
                if ((a0 - kAlphaMax) * (a1 - kAlphaMax) < 0 && p.value > tf.points[k - 1].value) {
                    const double s = (kAlphaMax - a0) / (a1 - a0);
                    breaks.push_back(tf.points[k - 1].value + s * (p.value - tf.points[k - 1].value));
                }
            }
        }
        std::sort(breaks.begin(), breaks.end());
        breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    }

    // The transfer function's own colour and alpha (alpha clamped to [0, 1] only): what a projection maps
    // its value to.
    Classified interpolate(double v) const {
        const std::size_t n = values.size();
        if (n == 0) return {};
        std::size_t k0, k1;
        double s = 0;
        if (v < values.front()) {
            k0 = k1 = 0;
        } else if (v >= values.back()) {
            k0 = k1 = n - 1;
        } else {
            // values[k0] <= v < values[k1]: the last point at v wins, so steps are right-continuous.
            k1 = std::size_t(std::upper_bound(values.begin(), values.end(), v) - values.begin());
            k0 = k1 - 1;
            s = (v - values[k0]) / (values[k1] - values[k0]);
        }
        Classified c;
        c.rgb = rgb[k0] + s * (rgb[k1] - rgb[k0]);
        c.alpha = std::clamp(alpha[k0] + s * (alpha[k1] - alpha[k0]), 0.0, 1.0);
        return c;
    }

    // With alpha clamped to kAlphaMax, for the extinction.
    Classified at(double v) const {
        Classified c = interpolate(v);
        c.alpha = std::min(c.alpha, kAlphaMax);
        return c;
    }

    double kappa(double clamped_alpha) const { return -std::log1p(-clamped_alpha) * inv_unit; }

    // The 2-D TF at value v and gradient magnitude g: alpha 1 - prod(1 - a_i) (clamped like the 1-D TF's)
    // and the alpha-weighted colour.
    Classified at_2d(double v, double g) const {
        if (image) return at_image(v, g);
        double keep = 1, total = 0;
        glm::dvec3 weighted(0.0);
        for (const auto& s : shapes) {
            double a = 0;
            if (s.kind == scene::ShapeKind::box) {
                if (v >= s.value[0] && v <= s.value[1] && g >= s.gradient[0] && g <= s.gradient[1]) a = s.alpha;
            } else {
                const double dv = (v - s.value[0]) / s.value[1], dg = (g - s.gradient[0]) / s.gradient[1];
                if (std::abs(dv) <= 6 && std::abs(dg) <= 6) a = s.alpha * std::exp(-0.5 * (dv * dv + dg * dg));
            }
            keep *= 1 - a;
            total += a;
            weighted += a * s.rgb;
        }
        Classified c;
        c.alpha = std::min(1 - keep, kAlphaMax);
        c.rgb = total > 0 ? weighted / total : glm::dvec3(0.0);
        return c;
    }

    // The picture at (v, g): pixel centres at (i + 0.5) / width of the value range (and up the rows for the
    // gradient range), bilinear between them, the edge pixels beyond; colour and alpha blended apart.
    Classified at_image(double v, double g) const {
        const auto& im = *image;
        auto coordinate = [](double x, double lo, double hi, std::uint32_t n) {
            return std::clamp((x - lo) / (hi - lo) * n - 0.5, 0.0, double(n - 1));
        };
        const double x = coordinate(v, im.value_range[0], im.value_range[1], im.width);
        const double y = coordinate(g, im.gradient_range[0], im.gradient_range[1], im.height);
        const auto x0 = std::uint32_t(x), y0 = std::uint32_t(y);
        const std::uint32_t x1 = std::min(x0 + 1, im.width - 1), y1 = std::min(y0 + 1, im.height - 1);
        const double fx = x - x0, fy = y - y0;
        auto px = [&](std::uint32_t i, std::uint32_t j) {
            return glm::dvec4(im.pixels[std::size_t(j) * im.width + i]);
        };
        const glm::dvec4 c =
            (1 - fy) * ((1 - fx) * px(x0, y0) + fx * px(x1, y0)) + fy * ((1 - fx) * px(x0, y1) + fx * px(x1, y1));
        Classified out;
        out.rgb = glm::dvec3(c);
        out.alpha = std::min(std::clamp(c.a, 0.0, 1.0), kAlphaMax);
        return out;
    }

    // True when a(v) == 0 for every v in [lo, hi]: a is linear between points, so checking both ends and
    // every point inside (both sides of a step are points) is exact. A 2-D TF: no shape's support meets it.
    bool transparent_on(double lo, double hi) const {
        if (image) return false;  // every piece is integrated: simple, and the reference need not be fast
        if (!shapes.empty()) {
            for (const auto& [a, b] : support)
                if (a <= hi && b >= lo) return false;
            return true;
        }
        if (at(lo).alpha != 0 || at(hi).alpha != 0) return false;
        auto first = std::lower_bound(values.begin(), values.end(), lo);
        for (auto it = first; it != values.end() && *it <= hi; ++it)
            if (alpha[std::size_t(it - values.begin())] != 0) return false;
        return true;
    }
};

struct CameraBasis {
    glm::dvec3 eye, forward, right, true_up;
    scene::Projection projection;
    double tan_half_fov, half_ortho;
};

CameraBasis make_basis(const scene::Camera& camera) {
    const glm::dvec3 view = camera.target - camera.eye;
    if (!(glm::length(view) > 0))
        throw InputError("reference: camera eye and target coincide; there is no view direction");
    CameraBasis b;
    b.eye = camera.eye;
    b.forward = glm::normalize(view);
    const glm::dvec3 side = glm::cross(b.forward, camera.up);
    // Relative to |up|: below this the cross product is rounding noise and `right` would be arbitrary.
    if (!(glm::length(side) > 1e-12 * glm::length(camera.up)))
        throw InputError("reference: camera up is parallel to the view direction");
    b.right = glm::normalize(side);
    b.true_up = glm::cross(b.right, b.forward);
    b.projection = camera.projection;
    b.tan_half_fov = std::tan(camera.fov_y_degrees * std::numbers::pi / 360.0);
    b.half_ortho = camera.ortho_height / 2;
    return b;
}

Ray basis_ray(const CameraBasis& b, std::uint32_t width, std::uint32_t height, std::uint32_t px, std::uint32_t py) {
    // The contract's pixel formula, literally.
    const double aspect = double(width) / double(height);
    const double sx = 2.0 * (px + 0.5) / width - 1.0;
    const double sy = 1.0 - 2.0 * (py + 0.5) / height;
    Ray ray;
    if (b.projection == scene::Projection::perspective) {
        const double u = sx * aspect * b.tan_half_fov;
        const double v = sy * b.tan_half_fov;
        ray.origin = b.eye;
        ray.direction = glm::normalize(b.forward + u * b.right + v * b.true_up);
    } else {
        ray.origin = b.eye + (sx * aspect * b.half_ortho) * b.right + (sy * b.half_ortho) * b.true_up;
        ray.direction = b.forward;
    }
    return ray;
}

using Cubic = std::array<double, 4>;  // c0 + c1 u + c2 u^2 + c3 u^3

double eval(const Cubic& p, double u) { return p[0] + u * (p[1] + u * (p[2] + u * p[3])); }

// a + f (b - a) with f(u) = f0 + df u, for polynomials a, b of degree < `degree` (the result has `degree`).
Cubic lerp(const Cubic& a, const Cubic& b, double f0, double df, int degree) {
    Cubic r{};
    for (int k = 0; k < degree; ++k) {
        const double d = b[k] - a[k];
        r[k] += a[k] + f0 * d;
        r[k + 1] += df * d;
    }
    return r;
}

// Step 2 of the method: the chord's ends and every plane through voxel centres that it crosses strictly
// between them, ascending. Between two neighbouring cuts every axis stays in one cell or margin.
void cut_chord(const Field& field, const Ray& ray, const Chord& chord, std::vector<double>& cuts) {
    cuts.clear();
    cuts.push_back(chord.t0);
    const glm::dvec3 extent = field.extent();
    const auto& dims = field.dims();
    const glm::dvec3 spacing = field.spacing();
    for (int a = 0; a < 3; ++a) {
        const double d = ray.direction[a];
        if (d == 0) continue;
        // Continuous voxel coordinate g(t): voxel centre m sits at g = m.
        auto g = [&](double t) { return (ray.origin[a] + t * d + extent[a] / 2) / spacing[a] - 0.5; };
        const double g0 = g(chord.t0), g1 = g(chord.t1);
        const double lo = std::min(g0, g1), hi = std::max(g0, g1);
        const double m_first = std::max(0.0, std::floor(lo) + 1);
        const double m_last = std::min(double(dims[a] - 1), std::ceil(hi) - 1);
        for (double m = m_first; m <= m_last; ++m) {
            const double t = ((m + 0.5) * spacing[a] - extent[a] / 2 - ray.origin[a]) / d;
            if (t > chord.t0 && t < chord.t1) cuts.push_back(t);
        }
    }
    cuts.push_back(chord.t1);
    std::sort(cuts.begin(), cuts.end());
}

// The trilinear value along a ray on one piece [ta, tb] between two cuts: the 8 corner values of the cell
// (or margin) it lies in and, per axis, the cell coordinate f0 + df u of the local parameter
// u = (t - ta) / (tb - ta) in [0, 1].
struct Piece {
    double corner[2][2][2];  // [z][y][x]
    double f0[3], df[3];
    // The range of the corners. The value is a convex combination of them, so it bounds the cubic.
    double lo = INFINITY, hi = -INFINITY;
    bool absent = false;  // a cell with a NaN corner: no field here (Field::absent)

    // The value along the piece as one cubic in u, built exactly from the corners: linear in x, then
    // bilinear with y, then trilinear with z. With an offset, the cubic of value - offset, from the corners
    // less the offset: near a root the power basis then carries the difference, not the data's magnitude.
    Cubic cubic(double offset = 0) const {
        Cubic line[2][2], plane[2];
        for (int z = 0; z < 2; ++z) {
            for (int y = 0; y < 2; ++y)
                line[z][y] = lerp(Cubic{corner[z][y][0] - offset}, Cubic{corner[z][y][1] - offset}, f0[0], df[0], 1);
            plane[z] = lerp(line[z][0], line[z][1], f0[1], df[1], 2);
        }
        return lerp(plane[0], plane[1], f0[2], df[2], 3);
    }
};

Piece make_piece(const Field& field, const Ray& ray, double ta, double tb) {
    const auto& dims = field.dims();
    const glm::dvec3 spacing = field.spacing();
    const glm::dvec3 extent = field.extent();
    const double tm = 0.5 * (ta + tb);
    Piece piece;
    std::int64_t i0[3], i1[3], cell[3];
    for (int a = 0; a < 3; ++a) {
        auto g = [&](double t) { return (ray.origin[a] + t * ray.direction[a] + extent[a] / 2) / spacing[a] - 0.5; };
        const double gm = g(tm);
        const std::int64_t n = dims[a];
        // The cell, numbered as the contract numbers them: -1 the margin before the first voxel centre.
        cell[a] = std::clamp<std::int64_t>(std::int64_t(std::floor(gm)), -1, n - 1);
        if (n == 1 || gm <= 0) {  // clamp-to-edge margin (or a single layer): constant along this axis
            i0[a] = i1[a] = 0;
            piece.f0[a] = piece.df[a] = 0;
        } else if (gm >= double(n - 1)) {
            i0[a] = i1[a] = n - 1;
            piece.f0[a] = piece.df[a] = 0;
        } else {
            i0[a] = std::clamp<std::int64_t>(std::int64_t(std::floor(gm)), 0, n - 2);
            i1[a] = i0[a] + 1;
            const double ga = g(ta) - double(i0[a]);
            piece.f0[a] = ga;
            piece.df[a] = (g(tb) - double(i0[a])) - ga;
        }
    }
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                const double c = field.voxel(x ? i1[0] : i0[0], y ? i1[1] : i0[1], z ? i1[2] : i0[2]);
                piece.corner[z][y][x] = c;
                piece.lo = std::min(piece.lo, c);
                piece.hi = std::max(piece.hi, c);
            }
    piece.absent = field.has_absent_cells() && field.absent(i0, i1, cell);
    return piece;
}

// The roots of p' strictly inside (0, 1), ascending: where the cubic may turn. Returns how many (0 to 2).
int critical_points(const Cubic& p, double out[2]) {
    const double A = 3 * p[3], B = 2 * p[2], C = p[1];
    double r[2];
    int nr = 0;
    if (A == 0) {
        if (B != 0) r[nr++] = -C / B;
    } else {
        const double disc = B * B - 4 * A * C;
        if (disc > 0) {  // the stable form of the quadratic formula: no cancellation in either root
            const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
            r[nr++] = q / A;
            if (q != 0) r[nr++] = C / q;
        }
    }
    if (nr == 2 && r[0] > r[1]) std::swap(r[0], r[1]);
    int n = 0;
    for (int k = 0; k < nr; ++k)
        if (r[k] > 0 && r[k] < 1) out[n++] = r[k];
    return n;
}

// Where the cubic crosses `b` on [ua, ub], on which it is monotone, rising or not, with b strictly between
// its end values: bisection to the last representable bit.
double crossing(const Cubic& p, double ua, double ub, double b, bool rising) {
    double l = ua, h = ub;
    for (int iter = 0; iter < 200; ++iter) {
        const double mid = 0.5 * (l + h);
        if (mid <= l || mid >= h) break;
        if ((eval(p, mid) < b) == rising)
            l = mid;
        else
            h = mid;
    }
    return 0.5 * (l + h);
}

// Integrates one ray. Holds the running optical depth and radiance between intervals.
class RayIntegrator {
public:
    RayIntegrator(const Field& field, const PreparedTf& tf, const Options& options,
                  const DvrLighting* lighting = nullptr)
        : field_(field), tf_(tf), options_(options), rule_(gauss()), lighting_(lighting) {
        // A lit sample emits at most max(1, ka + kd) of its colour plus ks of white.
        double brightest = tf.max_rgb;
        if (lighting) {
            const Shading& s = lighting->shading;
            brightest = brightest * std::max(1.0, s.ka + s.kd) + s.ks;
        }
        stop_below_ = options.negligible / std::max(1.0, brightest);
    }

    glm::dvec4 run(const Ray& ray, double* transmittance);

private:
    void piece(const Ray& ray, double ta, double tb);
    void smooth_interval(const Cubic& p, double u0, double u1, double length, int depth);

    const Field& field_;
    const PreparedTf& tf_;
    const Options& options_;
    const GaussRule& rule_;
    const DvrLighting* lighting_;
    double stop_below_ = 0;

    // The current ray and piece [piece_t0_, piece_t0_ + length]: where a node lies, for lighting.
    Ray ray_;
    double piece_t0_ = 0;
    double tau_ = 0;
    glm::dvec3 radiance_{0.0};
    bool done_ = false;
    int evaluations_ = 0;  // in the current piece
    std::vector<double> cuts_;
    std::vector<double> u_cuts_;
};

glm::dvec4 RayIntegrator::run(const Ray& ray, double* transmittance) {
    ray_ = ray;
    tau_ = 0;
    radiance_ = glm::dvec3(0.0);
    done_ = false;
    const Chord chord = field_.chord(ray);
    if (chord.length() > 0 && (!tf_.values.empty() || !tf_.shapes.empty() || tf_.image)) {
        cut_chord(field_, ray, chord, cuts_);
        for (std::size_t c = 0; c + 1 < cuts_.size() && !done_; ++c)
            if (cuts_[c + 1] > cuts_[c]) piece(ray, cuts_[c], cuts_[c + 1]);
    }
    const double t_end = std::exp(-tau_);
    if (transmittance) *transmittance = t_end;
    return glm::dvec4(radiance_, -std::expm1(-tau_));
}

// Cuts [0, 1] where the cubic crosses any of `values` (sorted): the monotone parts' ends plus every
// crossing strictly inside one, in order from 0 to 1. Between two cuts the cubic is monotone and on
// one side of every value.
void cut_at_values(const Cubic& p, std::span<const double> values, std::vector<double>& cuts) {
    double seg[4] = {0, 0, 0, 0};
    const int nseg = 1 + critical_points(p, seg + 1);
    seg[nseg] = 1;
    cuts.clear();
    cuts.push_back(0);
    for (int s = 0; s < nseg; ++s) {
        const double ua = seg[s], ub = seg[s + 1];
        const double pa = eval(p, ua), pb = eval(p, ub);
        const double vlo = std::min(pa, pb), vhi = std::max(pa, pb);
        for (auto it = std::upper_bound(values.begin(), values.end(), vlo); it != values.end() && *it < vhi; ++it)
            cuts.push_back(crossing(p, ua, ub, *it, pb > pa));
        if (s + 1 < nseg) cuts.push_back(ub);
    }
    cuts.push_back(1);
    std::sort(cuts.begin(), cuts.end());
}

void RayIntegrator::piece(const Ray& ray, double ta, double tb) {
    const Piece corners = make_piece(field_, ray, ta, tb);
    // If the TF is transparent over the corners' range, nothing is emitted or absorbed here; nor where
    // there is no field.
    if (corners.absent || tf_.transparent_on(corners.lo, corners.hi)) return;
    const Cubic p = corners.cubic();

    // Monotone parts of the cubic, cut again at every TF break it crosses.
    cut_at_values(p, tf_.breaks, u_cuts_);

    const double length = tb - ta;
    piece_t0_ = ta;
    evaluations_ = 0;
    const int parts = std::max(1, options_.min_subdivisions);
    for (std::size_t c = 0; c + 1 < u_cuts_.size() && !done_; ++c) {
        const double u0 = u_cuts_[c], u1 = u_cuts_[c + 1];
        if (!(u1 > u0)) continue;
        for (int k = 0; k < parts && !done_; ++k)
            smooth_interval(p, u0 + (u1 - u0) * k / parts, u0 + (u1 - u0) * (k + 1) / parts, length, 0);
    }
}

void RayIntegrator::smooth_interval(const Cubic& p, double u0, double u1, double length, int depth) {
    const double h = (u1 - u0) * length;
    double kappa[kNodes];
    glm::dvec3 rgb[kNodes];
    double kappa_max = 0;
    for (int i = 0; i < kNodes; ++i) {
        const double u = u0 + (u1 - u0) * rule_.x[i];
        const glm::dvec3 x = ray_.origin + (piece_t0_ + u * length) * ray_.direction;
        // The gradient, where the 2-D TF or the lighting needs it.
        std::optional<glm::dvec3> gradient;
        const bool two_d = !tf_.shapes.empty() || tf_.image;
        if (two_d) gradient = central_gradient(field_, x);
        const Classified c = two_d ? tf_.at_2d(eval(p, u), glm::length(*gradient)) : tf_.at(eval(p, u));
        kappa[i] = c.alpha > 0 ? tf_.kappa(c.alpha) : 0.0;
        rgb[i] = c.rgb;
        if (lighting_ && kappa[i] > 0) {
            if (!gradient) gradient = central_gradient(field_, x);
            rgb[i] = lit_sample(c.rgb, *gradient, ray_.direction, *lighting_);
        }
        kappa_max = std::max(kappa_max, kappa[i]);
    }
    // On a smooth interval a(v(u)) is a cubic in u; zero at 8 nodes means zero throughout.
    if (kappa_max == 0) return;

    bool split = false;
    if (depth < kMaxDepth && ++evaluations_ < kPieceBudget) {
        if (kappa_max * h > options_.max_optical_depth) {
            split = true;
        } else {
            double coef[4];
            for (int r = 0; r < 4; ++r) {
                coef[r] = 0;
                for (int i = 0; i < kNodes; ++i) coef[r] += rule_.legendre[r][i] * kappa[i];
            }
            const double head = std::abs(coef[0]) + std::abs(coef[1]);  // degrees 4, 5
            const double tail = std::abs(coef[2]) + std::abs(coef[3]);  // degrees 6, 7
            // The tail, extrapolated along its geometric decay to the degrees the rule neglects (it is
            // exact to degree 15, ~8 degrees past the tail). When the decay is too slow to extrapolate
            // (near-singular log) the tail itself is the estimate, and halving shrinks it. Judged in
            // absolute optical depth behind the current transmittance, so rounding noise in kappa (from
            // cancellation in v - v_k) never forces endless splitting.
            const double ratio = head > 0 ? std::min(1.0, std::sqrt(tail / head)) : 1.0;
            const double decay = ratio <= 0.5 ? std::pow(ratio, 8) : 1.0;
            split = h * tail * decay * std::exp(-tau_) > options_.tolerance;
        }
    }
    if (split) {
        const double um = 0.5 * (u0 + u1);
        smooth_interval(p, u0, um, length, depth + 1);
        if (!done_) smooth_interval(p, um, u1, length, depth + 1);
        return;
    }

    // One step of the 8-stage Gauss-Legendre Runge-Kutta method for tau' = kappa, I' = rgb kappa e^-tau.
    double dtau = 0;
    glm::dvec3 emitted(0.0);
    for (int i = 0; i < kNodes; ++i) {
        double tau_i = 0;
        for (int j = 0; j < kNodes; ++j) tau_i += rule_.collocation[i][j] * kappa[j];
        emitted += (rule_.w[i] * kappa[i] * std::exp(-h * tau_i)) * rgb[i];
        dtau += rule_.w[i] * kappa[i];
    }
    radiance_ += (h * std::exp(-tau_)) * emitted;
    tau_ += h * dtau;
    if (std::exp(-tau_) < stop_below_) done_ = true;
}

// The integral from 0 to u of the cubic.
double antiderivative(const Cubic& p, double u) {
    return u * (p[0] + u * (p[1] / 2 + u * (p[2] / 3 + u * (p[3] / 4))));
}

void check_projection(ProjectionMode mode, const std::optional<ValueRange>& range) {
    if (!range) return;
    if (mode != ProjectionMode::average)
        throw InputError("reference: a value range applies to average projections only");
    if (!(range->lo <= range->hi))  // also a NaN bound
        throw InputError("reference: value range [" + std::to_string(range->lo) + ", " + std::to_string(range->hi) +
                         "] must have lo <= hi");
}

// Traces one projection ray at a time. The same pieces as the integrator (steps 1 and 2 of the method),
// on each of which the value is one cubic v(u), u in [0, 1]:
//  - maximum, minimum: a cubic's extremes on [0, 1] are at the ends or at the roots of v' inside, so the
//    candidates are v(0), v(1) and v at critical_points(); nothing else can be larger or smaller.
//  - average: the integral of v over [u0, u1] is the antiderivative's difference, times the piece's world
//    length. With a range, the piece is cut where v crosses lo or hi (on its monotone segments, as the
//    integrator cuts at TF breaks); on each part v stays on one side of both bounds, so its midpoint
//    says whether the part counts, and then its integral and its length both do.
// The corners bound v on a piece, which lets the extremes skip pieces that cannot win (most of them) and
// the average skip root finding where a piece lies wholly inside or outside the range.
class ProjectionTracer {
public:
    ProjectionTracer(const Field& field, ProjectionMode mode, std::optional<ValueRange> range)
        : field_(field), mode_(mode), range_(range) {
        check_projection(mode, range);
    }

    std::optional<double> run(const Ray& ray);

private:
    void extreme(const Ray& ray, double ta, double tb);
    void mean(const Ray& ray, double ta, double tb);

    const Field& field_;
    ProjectionMode mode_;
    std::optional<ValueRange> range_;

    bool found_ = false;
    double best_ = 0;      // maximum, minimum: the extreme so far
    double integral_ = 0;  // average: integral of v dt over the counted parts
    double measure_ = 0;   // average: their length
    std::vector<double> cuts_;
    std::vector<double> u_cuts_;
};

std::optional<double> ProjectionTracer::run(const Ray& ray) {
    found_ = false;
    best_ = integral_ = measure_ = 0;
    const Chord chord = field_.chord(ray);
    // Only an edge or corner touched (or an eye on a face, looking away): a chord of length 0
    // contributes nothing, in every mode.
    if (!(chord.length() > 0)) return std::nullopt;
    cut_chord(field_, ray, chord, cuts_);
    for (std::size_t c = 0; c + 1 < cuts_.size(); ++c) {
        if (!(cuts_[c + 1] > cuts_[c])) continue;
        if (mode_ == ProjectionMode::average)
            mean(ray, cuts_[c], cuts_[c + 1]);
        else
            extreme(ray, cuts_[c], cuts_[c + 1]);
    }
    if (mode_ == ProjectionMode::average) {
        if (!(measure_ > 0)) return std::nullopt;
        return integral_ / measure_;
    }
    if (!found_) return std::nullopt;
    return best_;
}

void ProjectionTracer::extreme(const Ray& ray, double ta, double tb) {
    const Piece corners = make_piece(field_, ray, ta, tb);
    if (corners.absent) return;
    const bool maximum = mode_ == ProjectionMode::maximum;
    if (found_ && (maximum ? corners.hi <= best_ : corners.lo >= best_)) return;  // cannot win here
    const Cubic p = corners.cubic();
    double u[4] = {0, 1, 0, 0};
    const int n = 2 + critical_points(p, u + 2);
    for (int k = 0; k < n; ++k) {
        // Mathematically inside the corners' range; the clamp only removes rounding of the power basis.
        const double v = std::clamp(eval(p, u[k]), corners.lo, corners.hi);
        if (!found_ || (maximum ? v > best_ : v < best_)) {
            best_ = v;
            found_ = true;
        }
    }
}

void ProjectionTracer::mean(const Ray& ray, double ta, double tb) {
    const Piece corners = make_piece(field_, ray, ta, tb);
    if (corners.absent) return;  // neither its integral nor its length counts
    const double length = tb - ta;
    auto count = [&](const Cubic& p, double u0, double u1) {
        integral_ += length * (antiderivative(p, u1) - antiderivative(p, u0));
        measure_ += length * (u1 - u0);
    };
    if (!range_ || (corners.lo >= range_->lo && corners.hi <= range_->hi)) {
        count(corners.cubic(), 0, 1);  // all of the piece is in range
        return;
    }
    if (corners.hi < range_->lo || corners.lo > range_->hi) return;  // none of it is
    const Cubic p = corners.cubic();
    const double bounds[2] = {range_->lo, range_->hi};
    cut_at_values(p, bounds, u_cuts_);
    for (std::size_t c = 0; c + 1 < u_cuts_.size(); ++c) {
        const double u0 = u_cuts_[c], u1 = u_cuts_[c + 1];
        if (!(u1 > u0)) continue;
        const double v = eval(p, 0.5 * (u0 + u1));
        if (v >= range_->lo && v <= range_->hi) count(p, u0, u1);
    }
}

// Isosurfaces. Steps 1 and 2 of the method give pieces on which the field along the ray is one cubic
// v(u); each piece is split at the roots of v' into monotone segments (critical_points), on which v
// crosses an isovalue at most once, found by bisection to the last bit (crossing). The rule
// (docs/scene-format.md, "Isosurfaces"): the inside of surface s is where f >= value; a hit is where the
// ray enters or leaves the inside; an inside of zero length (a touch) is no hit; the box faces are not
// surfaces. For each surface the ray's side is carried across segments and pieces:
//  - the side at the entry is the entry value's, so the box face is never a hit;
//  - only a segment's end decides its side, so a crossing at a piece boundary, which rounding may put at
//    the end of one piece or the start of the next, is found once;
//  - reaching the value exactly at a segment's end, from outside, enters the inside at a point (pending):
//    the next segment of positive length decides. If it ends inside, the inside has length and the entry
//    is a hit; if it ends outside, the field fell straight back (a touch) and nothing happened. A
//    plateau at exactly the value is inside, so its ends are hits; the end of the chord drops a pending
//    entry.
// A piece whose corners all lie on the side the ray is already on cannot hold a hit (the value is a convex
// combination of the corners), which skips all but a few pieces per surface.
class IsoTracer {
public:
    IsoTracer(const Field& field, std::span<const IsoSurface> surfaces)
        : field_(field), surfaces_(surfaces), states_(surfaces.size()) {}

    // Every hit along `ray`, in ray order, into `hits` (cleared first).
    void run(const Ray& ray, std::vector<IsoHit>& hits);

private:
    struct State {
        bool inside = false;
        bool pending = false;  // inside since `pending_hit`, which has no length yet
        IsoHit pending_hit;
    };

    void piece(const Ray& ray, double ta, double tb, std::vector<IsoHit>& hits);

    const Field& field_;
    std::span<const IsoSurface> surfaces_;
    std::vector<State> states_;
    bool entered_ = false;
    Piece previous_;  // the piece before the current one (has_previous_), for normals on its boundary
    bool has_previous_ = false;
    std::vector<double> cuts_;
};

// The gradient of the trilinear value on `piece` at local parameter u, per world length: the derivative of
// the interpolant along each cell axis divided by that axis' spacing. An axis in the clamp-to-edge margin
// (or a single layer) has equal corners on both sides and so derivative 0, as the contract's clamp makes
// it. Normalized; std::nullopt where it vanishes: below 1e-12 of the data's magnitude per voxel (largest
// |corner| / smallest spacing) it is rounding noise with no direction.
std::optional<glm::dvec3> gradient_direction(const Piece& piece, double u, glm::dvec3 spacing) {
    double f[3];
    for (int a = 0; a < 3; ++a) f[a] = std::clamp(piece.f0[a] + piece.df[a] * u, 0.0, 1.0);
    auto w = [&](int a, int side) { return side ? f[a] : 1 - f[a]; };
    glm::dvec3 g(0.0);
    double scale = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y) {
            g.x += w(1, y) * w(2, z) * (piece.corner[z][y][1] - piece.corner[z][y][0]);
            for (int x = 0; x < 2; ++x) scale = std::max(scale, std::abs(piece.corner[z][y][x]));
        }
    for (int z = 0; z < 2; ++z)
        for (int x = 0; x < 2; ++x) g.y += w(0, x) * w(2, z) * (piece.corner[z][1][x] - piece.corner[z][0][x]);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) g.z += w(0, x) * w(1, y) * (piece.corner[1][y][x] - piece.corner[0][y][x]);
    g /= spacing;
    scale /= std::min({spacing.x, spacing.y, spacing.z});
    const double length = glm::length(g);
    if (!(length > 1e-12 * scale) || !std::isfinite(length)) return std::nullopt;
    return g / length;
}

void IsoTracer::run(const Ray& ray, std::vector<IsoHit>& hits) {
    hits.clear();
    for (State& s : states_) s = State{};
    entered_ = false;
    has_previous_ = false;
    const Chord chord = field_.chord(ray);
    // A zero-length chord (an edge or corner touched) is one point: no side can change.
    if (!(chord.length() > 0) || surfaces_.empty()) return;
    cut_chord(field_, ray, chord, cuts_);
    for (std::size_t c = 0; c + 1 < cuts_.size(); ++c)
        if (cuts_[c + 1] > cuts_[c]) piece(ray, cuts_[c], cuts_[c + 1], hits);
    // Pending hits resolve in later pieces than other surfaces' hits behind them: order the whole list.
    std::sort(hits.begin(), hits.end(),
              [](const IsoHit& a, const IsoHit& b) { return a.t < b.t || (a.t == b.t && a.surface < b.surface); });
}

void IsoTracer::piece(const Ray& ray, double ta, double tb, std::vector<IsoHit>& hits) {
    const Piece corners = make_piece(field_, ray, ta, tb);
    if (corners.absent) {
        // No field: no hit, a pending entry never gets its length, and the ray's sides are new after it,
        // as where it enters the box.
        for (State& s : states_) s.pending = false;
        entered_ = false;
        has_previous_ = false;
        return;
    }
    const double length = tb - ta;
    // The normal: the gradient in the piece the hit lies in, or, for a hit where the piece begins and the
    // gradient vanishes in it (the face of a plateau at the value, reached from a rising cell), in the
    // piece the ray came from; -direction where both vanish. Turned to face the ray origin.
    auto hit_at = [&](double u, std::size_t s) {
        std::optional<glm::dvec3> g = gradient_direction(corners, u, field_.spacing());
        if (!g && u == 0 && has_previous_) g = gradient_direction(previous_, 1, field_.spacing());
        const glm::dvec3 n = g ? *g : -ray.direction;
        return IsoHit{ta + u * length, s, glm::dot(n, ray.direction) > 0 ? -n : n};
    };
    for (std::size_t s = 0; s < surfaces_.size(); ++s) {
        const double iso = surfaces_[s].value;
        State& st = states_[s];
        const bool all_outside = corners.hi < iso, all_inside = corners.lo >= iso;
        if (!entered_ && (all_outside || all_inside)) st.inside = all_inside;
        if (all_outside && !st.inside) continue;  // and so is the ray already: nothing changes
        if (all_inside && st.inside) {            // a pending entry has its length now
            if (st.pending) hits.push_back(st.pending_hit);
            st.pending = false;
            continue;
        }
        // The cubic of value - iso, its monotone segments and its values at their ends. Mathematically
        // inside the corners' range; the clamp removes the power basis' rounding, so that a piece whose
        // lowest corner equals the value is never judged below it.
        const Cubic q = corners.cubic(iso);
        double seg[4] = {0, 0, 0, 0}, v[4] = {0, 0, 0, 0};
        const int nseg = 1 + critical_points(q, seg + 1);
        seg[nseg] = 1;
        for (int k = 0; k <= nseg; ++k) v[k] = std::clamp(eval(q, seg[k]), corners.lo - iso, corners.hi - iso);
        if (!entered_) st.inside = v[0] >= 0;  // the side the ray enters the box on (or starts inside it on)
        for (int k = 0; k < nseg; ++k) {
            const double ua = seg[k], ub = seg[k + 1], va = v[k], vb = v[k + 1];
            if (!(ub > ua)) continue;  // no length: nothing can be decided on it
            if (st.pending) {
                // Inside at a point since the segment before: this one shows whether that point has length.
                if (vb >= 0) hits.push_back(st.pending_hit);
                st.inside = vb >= 0;
                st.pending = false;
                continue;
            }
            if (!st.inside && vb >= 0) {
                // The first u with q >= 0; where q(ua) is already there, ua itself: the change happened at
                // the boundary, and rounding put the previous piece's end on the other side.
                const IsoHit entry = hit_at(va >= 0 ? ua : crossing(q, ua, ub, 0, true), s);
                st.inside = true;
                // Reaching the value only at the segment's end, from below: a point so far.
                if (vb == 0 && va < 0) {
                    st.pending = true;
                    st.pending_hit = entry;
                } else {
                    hits.push_back(entry);
                }
            } else if (st.inside && vb < 0) {
                hits.push_back(hit_at(va < 0 ? ua : crossing(q, ua, ub, 0, false), s));
                st.inside = false;
            }
        }
    }
    entered_ = true;
    previous_ = corners;
    has_previous_ = true;
}

void check_surfaces(std::span<const IsoSurface> surfaces) {
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
        const IsoSurface& iso = surfaces[s];
        const std::string which = "reference: isosurface " + std::to_string(s);
        if (!std::isfinite(iso.value)) throw InputError(which + " has a non-finite value");
        if (!(iso.opacity >= 0 && iso.opacity <= 1))
            throw InputError(which + ": opacity must be in [0, 1], got " + std::to_string(iso.opacity));
        for (int i = 0; i < 3; ++i)
            if (!(iso.color[i] >= 0) || !std::isfinite(iso.color[i]))
                throw InputError(which + ": color components must be finite and >= 0");
    }
}

void check_shading(const Shading& shading) {
    for (double k : {shading.ka, shading.kd, shading.ks, shading.shininess})
        if (!(k >= 0) || !std::isfinite(k))
            throw InputError("reference: shading ka, kd, ks and shininess must be finite and >= 0");
    if (shading.light) {
        const glm::dvec3 d = shading.light->direction;
        if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z) || !(glm::length(d) > 0))
            throw InputError("reference: a light direction must be finite and not zero");
    }
}

void check_lighting(const DvrLighting& lighting) {
    check_shading(lighting.shading);
    if (!(lighting.gradient_threshold >= 0) || !std::isfinite(lighting.gradient_threshold))
        throw InputError("reference: gradient_threshold must be finite and >= 0");
}

glm::dvec4 composite_hits(const std::vector<IsoHit>& hits, std::span<const IsoSurface> surfaces, const Shading& shading,
                          glm::dvec3 direction, glm::dvec4 background) {
    glm::dvec3 out(0.0);
    double transmittance = 1;
    for (const IsoHit& hit : hits) {
        const IsoSurface& iso = surfaces[hit.surface];
        out += transmittance * iso.opacity * shade_hit(iso, hit.normal, direction, shading);
        transmittance *= 1 - iso.opacity;
        if (iso.opacity >= 1) break;  // opaque: nothing behind it is seen
    }
    return glm::dvec4(out, 1 - transmittance) + transmittance * background;
}

glm::dvec4 shade_prepared(const PreparedTf& tf, std::optional<double> value, glm::dvec4 background) {
    if (!value) return background;
    const Classified c = tf.interpolate(*value);  // no points: black and transparent
    return glm::dvec4(c.rgb * c.alpha, c.alpha) + (1 - c.alpha) * background;
}

template <class T>
double read_as_double(const std::byte* at) {
    T v;
    std::memcpy(&v, at, sizeof v);
    return double(v);
}

double decode(VoxelType type, const std::byte* at) {
    switch (type) {
        case VoxelType::uint8:
            return read_as_double<std::uint8_t>(at);
        case VoxelType::int8:
            return read_as_double<std::int8_t>(at);
        case VoxelType::uint16:
            return read_as_double<std::uint16_t>(at);
        case VoxelType::int16:
            return read_as_double<std::int16_t>(at);
        case VoxelType::uint32:
            return read_as_double<std::uint32_t>(at);
        case VoxelType::int32:
            return read_as_double<std::int32_t>(at);
        case VoxelType::float32:
            return read_as_double<float>(at);
        case VoxelType::float64:
            return read_as_double<double>(at);
    }
    return 0;
}

// Two-sided Blinn-Phong of `color` (reference.h, Shading); the light, if any, in world space.
glm::dvec3 blinn_phong(glm::dvec3 color, glm::dvec3 normal, glm::dvec3 direction, const Shading& shading) {
    const glm::dvec3 v = -direction;
    double nl = 0, nh = 0;
    if (shading.light) {
        const glm::dvec3 l = glm::normalize(shading.light->direction);
        nl = std::abs(glm::dot(normal, l));
        const glm::dvec3 half_way = l + v;
        const double len = glm::length(half_way);
        nh = len > 1e-12 ? std::abs(glm::dot(normal, half_way)) / len : 0.0;
    } else {
        nl = nh = std::abs(glm::dot(normal, v));  // the light at the eye: l = v = h
    }
    return color * (shading.ka + shading.kd * nl) + glm::dvec3(shading.ks * std::pow(nh, shading.shininess));
}

// A camera-space light turned into world space by the camera's basis (x right, y up, z = -forward).
Shading in_world(Shading shading, const CameraBasis& basis) {
    if (shading.light && shading.light->camera_space) {
        const glm::dvec3 d = shading.light->direction;
        shading.light->direction = d.x * basis.right + d.y * basis.true_up - d.z * basis.forward;
        shading.light->camera_space = false;
    }
    return shading;
}

}  // namespace

Shading shading_of(const scene::RenderSettings& s) {
    Shading shading;
    shading.model = s.shading == scene::Shading::phong ? ShadingModel::phong : ShadingModel::none;
    shading.ka = s.phong.ka;
    shading.kd = s.phong.kd;
    shading.ks = s.phong.ks;
    shading.shininess = s.phong.shininess;
    if (s.light) shading.light = Light{s.light->direction, s.light->space == scene::LightSpace::camera};
    return shading;
}

DvrLighting lighting_of(const scene::RenderSettings& s, const scene::TransferFunction& tf, glm::dvec3 spacing) {
    DvrLighting lighting{shading_of(s), 0.0};
    if (s.phong.gradient_threshold) {
        lighting.gradient_threshold = *s.phong.gradient_threshold;
        return lighting;
    }
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& p : tf.points) lo = std::min(lo, p.value), hi = std::max(hi, p.value);
    for (const auto& shape : tf.shapes) {
        const bool box = shape.kind == scene::ShapeKind::box;
        lo = std::min(lo, box ? shape.value[0] : shape.value[0] - 6 * shape.value[1]);
        hi = std::max(hi, box ? shape.value[1] : shape.value[0] + 6 * shape.value[1]);
    }
    if (tf.image) lo = tf.image->value_range[0], hi = tf.image->value_range[1];
    if (hi > lo) lighting.gradient_threshold = (hi - lo) / (100 * std::min({spacing.x, spacing.y, spacing.z}));
    return lighting;
}

Clipping clipping_of(const scene::RenderSettings& s) {
    Clipping clipping;
    if (s.crop) clipping.crop = std::pair{s.crop->min, s.crop->max};
    for (const auto& plane : s.clip_planes) clipping.planes.emplace_back(plane.point, plane.normal);
    return clipping;
}

glm::dvec3 central_gradient(const Field& field, glm::dvec3 world) {
    const glm::dvec3 s = field.spacing();
    glm::dvec3 g;
    for (int a = 0; a < 3; ++a) {
        glm::dvec3 step(0.0);
        step[a] = s[a];
        g[a] = (field.sample(world + step) - field.sample(world - step)) / (2 * s[a]);
    }
    return g;
}

glm::dvec3 lit_sample(glm::dvec3 rgb, glm::dvec3 gradient, glm::dvec3 direction, const DvrLighting& lighting) {
    const double magnitude = glm::length(gradient);
    if (!(magnitude > 0) || lighting.shading.model == ShadingModel::none) return rgb;
    const double q = lighting.gradient_threshold > 0 ? std::min(1.0, magnitude / lighting.gradient_threshold) : 1.0;
    const double w = q * q * (3 - 2 * q);
    return (1 - w) * rgb + w * blinn_phong(rgb, gradient / magnitude, direction, lighting.shading);
}

Ray pixel_ray(const scene::Camera& camera, std::uint32_t width, std::uint32_t height, std::uint32_t px,
              std::uint32_t py) {
    if (width == 0 || height == 0) throw InputError("reference: image width and height must be >= 1");
    return basis_ray(make_basis(camera), width, height, px, py);
}

Chord box_chord(const Ray& ray, glm::dvec3 extent) {
    Chord chord{0.0, INFINITY};
    for (int a = 0; a < 3; ++a) {
        const double lo = -extent[a] / 2, hi = extent[a] / 2;
        const double o = ray.origin[a], d = ray.direction[a];
        if (d == 0) {
            if (o < lo || o > hi) return Chord{};  // parallel and outside the slab (closed: == is inside)
            continue;
        }
        double ta = (lo - o) / d, tb = (hi - o) / d;
        if (ta > tb) std::swap(ta, tb);
        chord.t0 = std::max(chord.t0, ta);
        chord.t1 = std::min(chord.t1, tb);
    }
    if (!(chord.t1 >= chord.t0) || !std::isfinite(chord.t1)) return Chord{};
    return chord;
}

Chord clip_chord(const Ray& ray, Chord chord, const Clipping& clipping) {
    if (chord.empty()) return chord;
    if (clipping.crop) {
        const auto& [lo, hi] = *clipping.crop;
        for (int a = 0; a < 3; ++a) {
            const double o = ray.origin[a], d = ray.direction[a];
            if (d == 0) {
                if (o < lo[a] || o > hi[a]) return Chord{0, -1};
                continue;
            }
            const double ta = (lo[a] - o) / d, tb = (hi[a] - o) / d;
            chord.t0 = std::max(chord.t0, std::min(ta, tb));
            chord.t1 = std::min(chord.t1, std::max(ta, tb));
        }
    }
    for (const auto& [point, normal] : clipping.planes) {
        // Kept where s(t) = dot(origin + t dir - point, normal) >= 0.
        const double s = glm::dot(ray.origin - point, normal), d = glm::dot(ray.direction, normal);
        if (d > 0)
            chord.t0 = std::max(chord.t0, -s / d);
        else if (d < 0)
            chord.t1 = std::min(chord.t1, -s / d);
        else if (s < 0)
            return Chord{0, -1};
    }
    return chord;
}

Classified classify(const scene::TransferFunction& tf, double value) { return PreparedTf(tf).at(value); }

double extinction(const scene::TransferFunction& tf, double value) {
    const PreparedTf prepared(tf);
    return prepared.kappa(prepared.at(value).alpha);
}

Field::Field(const volume::Volume& volume) : dims_(volume.dims), spacing_(volume.spacing) {
    std::size_t count = 1;
    for (std::int64_t n : dims_) {
        if (n < 1) throw InputError("reference: volume '" + volume.origin + "' has a dimension below 1");
        count *= std::size_t(n);
    }
    for (int a = 0; a < 3; ++a)
        if (!(spacing_[a] > 0) || !std::isfinite(spacing_[a]))
            throw InputError("reference: volume '" + volume.origin + "' has a non-positive spacing");
    const std::size_t size = voxel_size(volume.type);
    if (volume.voxels.size() != count * size)
        throw InputError("reference: volume '" + volume.origin + "' holds " + std::to_string(volume.voxels.size()) +
                         " bytes, dims and type need " + std::to_string(count * size));
    values_.resize(count);
    double lowest = INFINITY;
    for (std::size_t n = 0; n < count; ++n) {
        values_[n] = volume.scale * decode(volume.type, volume.voxels.data() + n * size) + volume.offset;
        if (std::isnan(values_[n])) {
            if (nan_voxel_.empty()) nan_voxel_.assign(count, false);
            nan_voxel_[n] = true;
        } else {
            lowest = std::min(lowest, values_[n]);
        }
    }
    if (!nan_voxel_.empty())
        for (std::size_t n = 0; n < count; ++n)
            if (nan_voxel_[n]) values_[n] = lowest;
    nan_cells_ = volume.nan_cells;
}

bool Field::absent(const std::int64_t i0[3], const std::int64_t i1[3], const std::int64_t cell[3]) const {
    if (nan_cells_ && nan_cells_->at(cell[0], cell[1], cell[2])) return true;
    if (nan_voxel_.empty()) return false;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                const std::int64_t i = x ? i1[0] : i0[0], j = y ? i1[1] : i0[1], k = z ? i1[2] : i0[2];
                if (nan_voxel_[std::size_t((k * dims_[1] + j) * dims_[0] + i)]) return true;
            }
    return false;
}

double Field::sample(glm::dvec3 world) const {
    const glm::dvec3 e = extent();
    std::int64_t i0[3], i1[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const std::int64_t n = dims_[a];
        const double g = std::clamp((world[a] + e[a] / 2) / spacing_[a] - 0.5, 0.0, double(n - 1));
        if (n == 1) {
            i0[a] = i1[a] = 0;
            f[a] = 0;
            continue;
        }
        i0[a] = std::min<std::int64_t>(std::int64_t(std::floor(g)), n - 2);
        i1[a] = i0[a] + 1;
        f[a] = g - double(i0[a]);
    }
    double v = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                const double w = (x ? f[0] : 1 - f[0]) * (y ? f[1] : 1 - f[1]) * (z ? f[2] : 1 - f[2]);
                v += w * voxel(x ? i1[0] : i0[0], y ? i1[1] : i0[1], z ? i1[2] : i0[2]);
            }
    return v;
}

glm::dvec4 integrate_ray(const Ray& ray, const Field& field, const scene::TransferFunction& tf, const Options& options,
                         double* transmittance, const DvrLighting* lighting) {
    const PreparedTf prepared(tf);
    if (lighting) check_lighting(*lighting);
    if (lighting && lighting->shading.light && lighting->shading.light->camera_space)
        throw InputError("reference: integrate_ray needs its light in world space");
    RayIntegrator integrator(field, prepared, options, lighting);
    return integrator.run(ray, transmittance);
}

glm::dvec4 shade_ray(const Ray& ray, const Field& field, const scene::TransferFunction& tf, glm::dvec4 background,
                     const Options& options) {
    double t_end = 1;
    const glm::dvec4 c = integrate_ray(ray, field, tf, options, &t_end);
    return c + t_end * background;
}

Frame render_dvr(const scene::Camera& camera, const scene::TransferFunction& tf, const scene::RenderSettings& settings,
                 const Field& field, const Options& options, const std::optional<DvrLighting>& lighting) {
    if (settings.width == 0 || settings.height == 0) throw InputError("reference: image width and height must be >= 1");
    const CameraBasis basis = make_basis(camera);
    const PreparedTf prepared(tf);
    std::optional<DvrLighting> lit = lighting;
    if (lit) {
        check_lighting(*lit);
        lit->shading = in_world(lit->shading, basis);
    }
    Frame frame;
    frame.width = settings.width;
    frame.height = settings.height;
    frame.rgba.assign(std::size_t(settings.width) * settings.height, glm::vec4(0.0f));

    auto rows = [&](std::uint32_t first, std::uint32_t stride) {
        RayIntegrator integrator(field, prepared, options, lit ? &*lit : nullptr);
        for (std::uint32_t py = first; py < settings.height; py += stride)
            for (std::uint32_t px = 0; px < settings.width; ++px) {
                double t_end = 1;
                const glm::dvec4 c = integrator.run(basis_ray(basis, settings.width, settings.height, px, py), &t_end);
                frame.rgba[std::size_t(py) * settings.width + px] = glm::vec4(c + t_end * settings.background);
            }
    };
    const std::uint32_t threads = std::uint32_t(std::clamp(options.threads, 1, 64));
    std::vector<std::thread> pool;
    for (std::uint32_t k = 1; k < threads; ++k) pool.emplace_back(rows, k, threads);
    rows(0, threads);  // interleaved rows balance the load between threads
    for (std::thread& t : pool) t.join();
    return frame;
}

Frame render_dvr(const scene::Camera& camera, const scene::TransferFunction& tf, const scene::RenderSettings& settings,
                 const volume::Volume& volume, const Options& options, const std::optional<DvrLighting>& lighting) {
    return render_dvr(camera, tf, settings, Field(volume), options, lighting);
}

std::optional<double> ray_value(const Ray& ray, const Field& field, ProjectionMode mode,
                                std::optional<ValueRange> range) {
    ProjectionTracer tracer(field, mode, range);
    return tracer.run(ray);
}

glm::dvec4 shade_value(const scene::TransferFunction& tf, std::optional<double> value, glm::dvec4 background) {
    return shade_prepared(PreparedTf(tf), value, background);
}

Frame render_projection(const scene::Camera& camera, const scene::TransferFunction& tf,
                        const scene::RenderSettings& settings, const Field& field, ProjectionMode mode,
                        std::optional<ValueRange> range, std::vector<double>* values, const Options& options) {
    if (settings.width == 0 || settings.height == 0) throw InputError("reference: image width and height must be >= 1");
    check_projection(mode, range);
    const CameraBasis basis = make_basis(camera);
    const PreparedTf prepared(tf);
    const std::size_t count = std::size_t(settings.width) * settings.height;
    Frame frame;
    frame.width = settings.width;
    frame.height = settings.height;
    frame.rgba.assign(count, glm::vec4(0.0f));
    if (values) values->assign(count, std::numeric_limits<double>::quiet_NaN());

    auto rows = [&](std::uint32_t first, std::uint32_t stride) {
        ProjectionTracer tracer(field, mode, range);
        for (std::uint32_t py = first; py < settings.height; py += stride)
            for (std::uint32_t px = 0; px < settings.width; ++px) {
                const std::size_t n = std::size_t(py) * settings.width + px;
                const std::optional<double> v = tracer.run(basis_ray(basis, settings.width, settings.height, px, py));
                frame.rgba[n] = glm::vec4(shade_prepared(prepared, v, settings.background));
                if (values && v) (*values)[n] = *v;
            }
    };
    const std::uint32_t threads = std::uint32_t(std::clamp(options.threads, 1, 64));
    std::vector<std::thread> pool;
    for (std::uint32_t k = 1; k < threads; ++k) pool.emplace_back(rows, k, threads);
    rows(0, threads);
    for (std::thread& t : pool) t.join();
    return frame;
}

std::vector<IsoHit> iso_hits(const Ray& ray, const Field& field, std::span<const IsoSurface> surfaces) {
    check_surfaces(surfaces);
    IsoTracer tracer(field, surfaces);
    std::vector<IsoHit> hits;
    tracer.run(ray, hits);
    return hits;
}

glm::dvec3 shade_hit(const IsoSurface& surface, glm::dvec3 normal, glm::dvec3 direction, const Shading& shading) {
    if (shading.model == ShadingModel::none) return surface.color;
    return blinn_phong(surface.color, normal, direction, shading);
}

glm::dvec4 shade_iso_ray(const Ray& ray, const Field& field, std::span<const IsoSurface> surfaces,
                         const Shading& shading, glm::dvec4 background, std::optional<IsoHit>* first) {
    check_shading(shading);
    if (shading.light && shading.light->camera_space)
        throw InputError("reference: shade_iso_ray needs its light in world space");
    const std::vector<IsoHit> hits = iso_hits(ray, field, surfaces);
    if (first) *first = hits.empty() ? std::nullopt : std::optional<IsoHit>(hits.front());
    return composite_hits(hits, surfaces, shading, ray.direction, background);
}

IsoImage render_iso(const scene::Camera& camera, const scene::RenderSettings& settings, const Field& field,
                    std::span<const IsoSurface> surfaces, const Shading& shading, const Options& options) {
    if (settings.width == 0 || settings.height == 0) throw InputError("reference: image width and height must be >= 1");
    check_surfaces(surfaces);
    check_shading(shading);
    const CameraBasis basis = make_basis(camera);
    const Shading world_shading = in_world(shading, basis);
    const std::size_t count = std::size_t(settings.width) * settings.height;
    IsoImage image;
    image.frame.width = settings.width;
    image.frame.height = settings.height;
    image.frame.rgba.assign(count, glm::vec4(0.0f));
    image.depth.assign(count, INFINITY);
    image.normal.assign(count, glm::dvec3(0.0));
    image.value.assign(count, std::numeric_limits<double>::quiet_NaN());

    auto rows = [&](std::uint32_t first, std::uint32_t stride) {
        IsoTracer tracer(field, surfaces);
        std::vector<IsoHit> hits;
        for (std::uint32_t py = first; py < settings.height; py += stride)
            for (std::uint32_t px = 0; px < settings.width; ++px) {
                const std::size_t n = std::size_t(py) * settings.width + px;
                const Ray ray = basis_ray(basis, settings.width, settings.height, px, py);
                tracer.run(ray, hits);
                image.frame.rgba[n] =
                    glm::vec4(composite_hits(hits, surfaces, world_shading, ray.direction, settings.background));
                if (!hits.empty()) {
                    image.depth[n] = hits.front().t;
                    image.normal[n] = hits.front().normal;
                    image.value[n] = surfaces[hits.front().surface].value;
                }
            }
    };
    const std::uint32_t threads = std::uint32_t(std::clamp(options.threads, 1, 64));
    std::vector<std::thread> pool;
    for (std::uint32_t k = 1; k < threads; ++k) pool.emplace_back(rows, k, threads);
    rows(0, threads);
    for (std::thread& t : pool) t.join();
    return image;
}

}  // namespace volcast::reference
