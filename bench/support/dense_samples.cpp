#include "support/dense_samples.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "render/march_params.h"

namespace volcast::bench {

std::uint64_t dense_sample_count(const scene::Camera& camera, const scene::RenderSettings& settings, glm::dvec3 extent,
                                 double step_world) {
    const render::CameraBasis b = render::camera_basis(camera, settings.width, settings.height);
    const glm::dvec3 lo = -extent * 0.5, hi = extent * 0.5;
    std::uint64_t total = 0;
    for (std::uint32_t py = 0; py < settings.height; ++py) {
        for (std::uint32_t px = 0; px < settings.width; ++px) {
            const double u = (2.0 * (px + 0.5) / settings.width - 1.0) * b.u_scale;
            const double v = (1.0 - 2.0 * (py + 0.5) / settings.height) * b.v_scale;
            glm::dvec3 origin = camera.eye, dir;
            if (camera.projection == scene::Projection::orthographic) {
                origin += u * b.right + v * b.true_up;
                dir = b.forward;
            } else {
                dir = glm::normalize(b.forward + u * b.right + v * b.true_up);
            }
            double t0 = 0.0, t1 = INFINITY;
            bool hit = true;
            for (int a = 0; a < 3 && hit; ++a) {
                if (dir[a] == 0.0) {
                    hit = origin[a] >= lo[a] && origin[a] <= hi[a];
                } else {
                    const double ta = (lo[a] - origin[a]) / dir[a], tb = (hi[a] - origin[a]) / dir[a];
                    t0 = std::max(t0, std::min(ta, tb));
                    t1 = std::min(t1, std::max(ta, tb));
                }
            }
            if (hit && t0 < t1) total += std::uint64_t(std::ceil((t1 - t0) / step_world));
        }
    }
    return total;
}

}  // namespace volcast::bench
