#include "render/preintegration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <thread>
#include <vector>

#include "core/error.h"

namespace volcast::render {
namespace {

// The contract's clamp on alpha, so that kappa stays finite.
constexpr double kAlphaMax = 1.0 - 1e-6;

// 8-point Gauss-Legendre on [0, 1]: exact for polynomials of degree 15.
constexpr std::array<double, 8> kNodes = {0.019855071751231856, 0.10166676129318664, 0.2372337950418355,
                                          0.4082826787521751,   0.5917173212478249,  0.7627662049581645,
                                          0.8983332387068134,   0.9801449282487681};
constexpr std::array<double, 8> kWeights = {0.05061426814518813, 0.11119051722668724, 0.15685332293894363,
                                            0.18134189168918100, 0.18134189168918100, 0.15685332293894363,
                                            0.11119051722668724, 0.05061426814518813};

// The TF between two neighbouring break values: rgb and y = 1 - alpha, each linear in the value,
// c(v) = c0 + slope (v - v0).
struct Piece {
    double v0 = 0;
    glm::dvec4 c0{0.0};     // rgb, y
    glm::dvec4 slope{0.0};  // per data unit
    glm::dvec4 at(double v) const { return c0 + slope * (v - v0); }
};

// The linear piece of the TF (alpha clamped) around `inside`, a value strictly between two breaks.
Piece piece_around(const scene::TransferFunction& tf, double inside) {
    const auto& pts = tf.points;
    Piece piece;
    auto as_vec = [](const scene::ControlPoint& p) { return glm::dvec4(p.rgb, 1.0 - p.alpha); };
    if (inside < pts.front().value || inside >= pts.back().value || pts.size() == 1) {
        const auto& p = inside < pts.front().value ? pts.front() : pts.back();
        piece.v0 = inside;
        piece.c0 = as_vec(p);
    } else {
        const auto upper = std::upper_bound(pts.begin(), pts.end(), inside,
                                            [](double v, const scene::ControlPoint& p) { return v < p.value; });
        const auto& hi = *upper;
        const auto& lo = *(upper - 1);
        piece.v0 = lo.value;
        piece.c0 = as_vec(lo);
        piece.slope = (as_vec(hi) - as_vec(lo)) / (hi.value - lo.value);
    }
    // Past the clamp (a break where alpha crosses it), alpha is the clamp itself.
    if (piece.at(inside).w < 1.0 - kAlphaMax) {
        piece.c0.w = 1.0 - kAlphaMax;
        piece.slope.w = 0.0;
    }
    return piece;
}

// The mean of ln y over y running linearly from a to b (both > 0): (F(b) - F(a)) / (b - a) with
// F(y) = y ln y - y, by its series about the midpoint where the difference would cancel.
double mean_log(double a, double b) {
    const double m = 0.5 * (a + b), d = b - a;
    if (std::abs(d) < 1e-3 * m) return std::log(m) - d * d / (24.0 * m * m);
    return ((b * std::log(b) - b) - (a * std::log(a) - a)) / d;
}

// The TF's break values: its points and where alpha crosses the clamp, ascending, unique.
std::vector<double> break_values(const scene::TransferFunction& tf) {
    std::vector<double> breaks;
    for (std::size_t k = 0; k < tf.points.size(); ++k) {
        breaks.push_back(tf.points[k].value);
        if (k == 0) continue;
        const auto &p = tf.points[k - 1], &q = tf.points[k];
        if ((p.alpha - kAlphaMax) * (q.alpha - kAlphaMax) < 0 && q.value > p.value)
            breaks.push_back(p.value + (kAlphaMax - p.alpha) / (q.alpha - p.alpha) * (q.value - p.value));
    }
    std::sort(breaks.begin(), breaks.end());
    breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    return breaks;
}

// One step's integral over the value line front -> back (step > 0): the line is cut at every break it
// crosses; on each part the TF is linear in the value, the optical depth has a closed form (the mean of
// ln y) and the emission integral rgb kappa e^-tau is smooth, taken by Gauss-Legendre on sub-parts of
// optical depth at most 1/2 (relative error far below float's).
glm::dvec4 integrate(const scene::TransferFunction& tf, const std::vector<double>& breaks, double front, double back,
                     double step) {
    const double inv_unit = 1.0 / tf.opacity_unit;
    if (front == back) {
        // A homogeneous step: the TF at the value, right-continuous at a step like the TF itself.
        const glm::dvec4 c = evaluate_transfer_function(tf, front);
        const double tau = -std::log1p(-std::min(c.a, kAlphaMax)) * inv_unit * step;
        return glm::dvec4(glm::dvec3(c) * -std::expm1(-tau), tau);
    }
    // Cut points along the step, as fractions s of it, ascending (descending values meet the breaks in
    // reverse order). One buffer per thread: the table builds call this a quarter million times.
    thread_local std::vector<double> cuts;
    cuts.assign(1, 0.0);
    const double lo = std::min(front, back), hi = std::max(front, back);
    for (auto it = std::upper_bound(breaks.begin(), breaks.end(), lo); it != breaks.end() && *it < hi; ++it)
        cuts.push_back((*it - front) / (back - front));
    cuts.push_back(1.0);
    if (back < front) std::sort(cuts.begin(), cuts.end());
    const std::size_t count = cuts.size();

    glm::dvec3 radiance(0.0);
    double tau = 0.0;
    for (std::size_t k = 0; k + 1 < count; ++k) {
        const double s0 = cuts[k], s1 = cuts[k + 1];
        if (!(s1 > s0)) continue;
        const double va = front + s0 * (back - front), vb = front + s1 * (back - front);
        const Piece piece = piece_around(tf, 0.5 * (va + vb));
        const double length = (s1 - s0) * step;
        const double ya = piece.at(va).w, yb = piece.at(vb).w;
        const double part_tau = -mean_log(ya, yb) * inv_unit * length;
        const int parts = int(std::clamp(std::ceil(part_tau / 0.5), 1.0, 256.0));
        for (int j = 0; j < parts; ++j) {
            const double x0 = double(j) / parts, x1 = double(j + 1) / parts;
            const double v0 = va + x0 * (vb - va), v1 = va + x1 * (vb - va);
            const double y0 = piece.at(v0).w;
            const double sub = (x1 - x0) * length;
            for (std::size_t n = 0; n < kNodes.size(); ++n) {
                const double v = v0 + kNodes[n] * (v1 - v0);
                const glm::dvec4 c = piece.at(v);
                const double kappa = -std::log(c.w) * inv_unit;
                const double tau_node = tau - mean_log(y0, c.w) * inv_unit * kNodes[n] * sub;
                radiance += (kWeights[n] * sub * kappa * std::exp(-tau_node)) * glm::dvec3(c);
            }
            tau -= mean_log(y0, piece.at(v1).w) * inv_unit * sub;
        }
    }
    return glm::dvec4(radiance, tau);
}

}  // namespace

glm::dvec4 integrate_linear_step(const scene::TransferFunction& tf, double front, double back, double step) {
    if (tf.points.empty()) throw RuntimeError("internal: a transfer function without points reached the renderer");
    return integrate(tf, break_values(tf), front, back, step);
}

std::uint32_t preintegration_resolution(const scene::TransferFunction& tf, std::optional<std::uint32_t> given,
                                        double lo, double hi) {
    if (given) return *given;
    double narrowest = INFINITY;
    for (std::size_t k = 0; k + 1 < tf.points.size(); ++k) {
        const double a = tf.points[k].value, b = tf.points[k + 1].value;
        if (b > a && b >= lo && a <= hi) narrowest = std::min(narrowest, b - a);
    }
    std::uint32_t n = 256;
    while (n < 1024 && double(n - 1) * narrowest < 8.0 * (hi - lo)) n *= 2;
    return n;
}

TransferTable make_preintegrated_table(const scene::TransferFunction& tf, std::size_t resolution, double step,
                                       double lo, double hi) {
    if (tf.points.empty()) throw RuntimeError("internal: a transfer function without points reached the renderer");
    const std::vector<double> breaks = break_values(tf);
    TransferTable table;
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    const bool single = !(hi - lo > 1e-12 * magnitude);
    const std::size_t n = single ? 2 : std::max<std::size_t>(resolution, 2);
    table.first_value = lo;
    table.last_value = single ? lo : hi;
    table.preintegrated_resolution = n;
    table.coordinate_scale = single ? 0.0 : double(n - 1) / (hi - lo);
    table.coordinate_offset = -lo * table.coordinate_scale;
    std::vector<double> values(n);
    for (std::size_t k = 0; k < n; ++k) values[k] = single ? lo : lo + (hi - lo) * double(k) / double(n - 1);
    values[n - 1] = table.last_value;
    table.entries.resize(n * n);
    // Rows (back values) split between two threads: a 512^2 table is ~0.3 s of transcendental functions.
    auto rows = [&](std::size_t first, std::size_t stride) {
        for (std::size_t j = first; j < n; j += stride)
            for (std::size_t i = 0; i < n; ++i)
                table.entries[j * n + i] = glm::vec4(integrate(tf, breaks, values[i], values[j], step));
    };
    std::thread helper(rows, 1, 2);
    rows(0, 2);
    helper.join();
    return table;
}

}  // namespace volcast::render
