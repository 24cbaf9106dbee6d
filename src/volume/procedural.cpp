// Analytic test volumes, float32, sampled at the voxel centres of the scene contract:
// x = -extent/2 + (i + 0.5) * spacing (world), and n = 2 x / extent in [-1, 1] per axis.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

const char* kind_name(ProceduralKind kind) {
    switch (kind) {
        case ProceduralKind::sphere:
            return "sphere";
        case ProceduralKind::blobs:
            return "blobs";
        case ProceduralKind::marschner_lobb:
            return "marschner_lobb";
    }
    return "?";
}

// The blobs field: f(n) = sum_i w_i exp(-|n - c_i|^2 / (2 s_i^2)), in n-space. The table is fixed so
// renders are reproducible; centres lie within [-0.6, 0.6]^3 so every blob is well inside the box,
// sigmas span 0.12..0.3 and weights 0.5..1.0 so the blobs overlap a little and differ in height.
struct Blob {
    std::array<double, 3> centre;
    double sigma;
    double weight;
};
constexpr std::array<Blob, 8> blob_table{{
    {{-0.45, -0.35, -0.30}, 0.20, 1.00},
    {{0.40, -0.40, -0.25}, 0.15, 0.80},
    {{-0.30, 0.45, -0.40}, 0.25, 0.60},
    {{0.35, 0.30, -0.35}, 0.12, 0.90},
    {{0.00, 0.00, 0.00}, 0.30, 0.50},
    {{-0.50, -0.10, 0.45}, 0.18, 0.70},
    {{0.55, 0.05, 0.40}, 0.22, 0.85},
    {{0.10, -0.60, 0.60}, 0.14, 0.65},
}};

// Marschner & Lobb, "An evaluation of reconstruction filters for volume rendering" (Vis 1994):
// rho(x, y, z) = (1 - sin(pi z / 2) + alpha (1 + cos(2 pi f_M cos(pi r / 2)))) / (2 (1 + alpha)),
// r = sqrt(x^2 + y^2), on [-1, 1]^3, with the paper's f_M = 6 and alpha = 0.25. Its range is [0, 1].
double marschner_lobb(double x, double y, double z) {
    constexpr double f_m = 6.0;
    constexpr double alpha = 0.25;
    constexpr double pi = std::numbers::pi;
    const double r = std::sqrt(x * x + y * y);
    const double rho_r = std::cos(2.0 * pi * f_m * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha));
}

}  // namespace

Volume make_procedural(ProceduralKind kind, std::array<std::int64_t, 3> dims, glm::dvec3 spacing) {
    const std::string origin = std::string("procedural:") + kind_name(kind) + " " + dims_string(dims);
    check_spacing(spacing, origin);
    const std::size_t count = checked_voxel_count(dims, sizeof(float), origin);

    Volume volume;
    volume.dims = dims;
    volume.spacing = spacing;
    volume.type = VoxelType::float32;
    volume.origin = origin;
    volume.voxels.resize(count * sizeof(float));

    // Voxel centres per axis, in world units and in n-space (the contract's box centred on the origin).
    const glm::dvec3 extent = volume.extent();
    std::array<std::vector<double>, 3> world;
    std::array<std::vector<double>, 3> unit;
    for (int axis = 0; axis < 3; ++axis) {
        for (std::int64_t i = 0; i < dims[axis]; ++i) {
            const double x = -extent[axis] / 2.0 + (static_cast<double>(i) + 0.5) * spacing[axis];
            world[axis].push_back(x);
            unit[axis].push_back(2.0 * x / extent[axis]);
        }
    }

    // A Gaussian is separable, so blobs need 8 exp() per axis sample rather than 8 per voxel.
    std::array<std::vector<std::array<double, blob_table.size()>>, 3> blob_factor;
    if (kind == ProceduralKind::blobs) {
        for (int axis = 0; axis < 3; ++axis) {
            for (const double n : unit[axis]) {
                auto& factors = blob_factor[axis].emplace_back();
                for (std::size_t b = 0; b < blob_table.size(); ++b) {
                    const double d = n - blob_table[b].centre[axis];
                    factors[b] = std::exp(-d * d / (2.0 * blob_table[b].sigma * blob_table[b].sigma));
                }
            }
        }
    }
    const double radius = 0.4 * std::min({extent.x, extent.y, extent.z});

    std::byte* out = volume.voxels.data();
    for (std::int64_t k = 0; k < dims[2]; ++k) {
        for (std::int64_t j = 0; j < dims[1]; ++j) {
            for (std::int64_t i = 0; i < dims[0]; ++i) {
                double f = 0.0;
                switch (kind) {
                    case ProceduralKind::sphere: {
                        // Signed distance to the sphere surface, world units, positive inside.
                        const glm::dvec3 x(world[0][i], world[1][j], world[2][k]);
                        f = radius - std::sqrt(x.x * x.x + x.y * x.y + x.z * x.z);
                        break;
                    }
                    case ProceduralKind::blobs:
                        for (std::size_t b = 0; b < blob_table.size(); ++b) {
                            f += blob_table[b].weight * blob_factor[0][i][b] * blob_factor[1][j][b] *
                                 blob_factor[2][k][b];
                        }
                        break;
                    case ProceduralKind::marschner_lobb:
                        f = marschner_lobb(unit[0][i], unit[1][j], unit[2][k]);
                        break;
                }
                const auto value = static_cast<float>(f);
                std::memcpy(out, &value, sizeof value);
                out += sizeof value;
            }
        }
    }
    finish_volume(volume);
    return volume;
}

}  // namespace volcast::volume

namespace volcast::volume {
namespace {

constexpr std::string_view kGridOnly = "it applies to raw files; procedural volumes take \"dims\" and \"spacing\" only";

template <ProceduralKind kind>
Volume make(const VolumeOptions& options, const ShapeCheck& check) {
    require_option(options.dims.has_value(), "dims", "a procedural volume needs its dims");
    // Its own size limits first (a generated volume is held on the host too), then the caller's.
    checked_voxel_count(*options.dims, sizeof(float),
                        std::string("procedural:") + kind_name(kind) + " " + dims_string(*options.dims));
    if (check) check({*options.dims, VoxelType::float32});
    return make_procedural(kind, *options.dims, options.spacing.value_or(glm::dvec3(1.0)));
}

}  // namespace

extern const Generator sphere_generator{"sphere", {"dims", "spacing"}, kGridOnly, make<ProceduralKind::sphere>};
extern const Generator blobs_generator{"blobs", {"dims", "spacing"}, kGridOnly, make<ProceduralKind::blobs>};
extern const Generator marschner_lobb_generator{
    "marschner_lobb", {"dims", "spacing"}, kGridOnly, make<ProceduralKind::marschner_lobb>};

}  // namespace volcast::volume
