// The transfer-function evaluator and the tables the kernels read: points as the scene parser accepts
// them (non-decreasing finite values within 1e30, rgb >= 0, alpha in [0, 1]) taken from the input's
// doubles, with a step and a texel scale from it too. Every entry, index map and point must come out
// finite and in its range, at any spacing of the points (steps, 1e-300 apart, 1e30 apart).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "fuzz_target.h"
#include "render/classification.h"

namespace {

double take(const std::uint8_t*& data, std::size_t& size) {
    double v = 0;
    if (size >= sizeof v) {
        std::memcpy(&v, data, sizeof v);
        data += sizeof v;
        size -= sizeof v;
    }
    return std::isfinite(v) ? v : 0.0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using volcast::fuzz::require;
    volcast::scene::TransferFunction tf;
    const double step = std::clamp(std::abs(take(data, size)), 1e-6, 1e6);
    double texel_scale = take(data, size);
    texel_scale = std::abs(texel_scale) < 1e-30 || std::abs(texel_scale) > 1e30 ? 1.0 : texel_scale;
    tf.opacity_unit = std::clamp(std::abs(take(data, size)), 1e-9, 1e9);
    while (size >= 5 * sizeof(double) && tf.points.size() < 64) {
        volcast::scene::ControlPoint p;
        p.value = std::clamp(take(data, size), -1e30, 1e30);
        for (int c = 0; c < 3; ++c) p.rgb[c] = std::min(std::abs(take(data, size)), 1e6);
        p.alpha = std::clamp(std::abs(take(data, size)), 0.0, 1.0);
        tf.points.push_back(p);
    }
    if (tf.points.empty()) return 0;
    std::sort(tf.points.begin(), tf.points.end(), [](const auto& a, const auto& b) { return a.value < b.value; });

    const auto steps = volcast::render::make_step_table(tf, 1024, step, texel_scale);
    for (const glm::vec4& e : steps.entries) {
        require(std::isfinite(e.r) && std::isfinite(e.g) && std::isfinite(e.b) && e.r >= 0 && e.g >= 0 && e.b >= 0,
                "a step-table emission is negative or not finite");
        require(e.w >= -0.5f && e.w <= 0.5f, "a step-table opacity code lies outside [-1/2, 1/2]");
    }
    const auto lookup = volcast::render::texel_lookup(steps, texel_scale, 0.0);
    require(std::isfinite(lookup.origin) && std::isfinite(float(lookup.scale)) && std::isfinite(float(lookup.offset)),
            "the texel lookup does not fit in float");
    const auto points = volcast::render::make_point_table(tf, texel_scale, 0.0);
    require(points.count == tf.points.size() && points.entries.size() == 2 * tf.points.size(), "points lost");
    for (std::size_t k = 0; k < points.count; ++k) {
        const glm::vec4 at = points.entries[2 * k];
        require(std::isfinite(at.x) && std::isfinite(at.y) && std::isfinite(at.z) && at.z >= 0,
                "a point's position or inverse width is not finite");
        if (k > 0) {
            const glm::vec4 before = points.entries[2 * k - 2];
            require(double(before.x) + double(before.y) <= double(at.x) + double(at.y) + 1e-300,
                    "points out of order in texel units");
        }
    }
    for (double v :
         {tf.points.front().value, tf.points.back().value, 0.5 * (tf.points.front().value + tf.points.back().value)}) {
        const glm::dvec4 c = volcast::render::evaluate_transfer_function(tf, v);
        require(std::isfinite(c.r + c.g + c.b + c.a) && c.a >= 0 && c.a <= 1, "the TF evaluated outside its range");
    }
    return 0;
}
