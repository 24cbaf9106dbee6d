#include "render/march_params.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "core/error.h"

namespace volcast::render {

CameraBasis camera_basis(const scene::Camera& c, std::uint32_t width, std::uint32_t height) {
    CameraBasis b;
    b.forward = glm::normalize(c.target - c.eye);
    b.right = glm::normalize(glm::cross(b.forward, c.up));
    b.true_up = glm::cross(b.right, b.forward);
    const double aspect = double(width) / double(height);
    const double half = c.projection == scene::Projection::perspective ? std::tan(glm::radians(c.fov_y_degrees) * 0.5)
                                                                       : c.ortho_height * 0.5;
    b.u_scale = aspect * half;
    b.v_scale = half;
    return b;
}

double anchor_distance(const scene::Camera& camera, const CameraBasis& basis, glm::dvec3 extent) {
    // The volume is centred on the origin. An eye within a box diagonal or so of it keeps its rays as they
    // are (anchor 0: they start at the eye); a farther one starts them on the plane one diagonal in front
    // of the centre, where float holds the box entry to the box's own resolution.
    const double centre_distance = glm::dot(-camera.eye, basis.forward);
    return std::max(0.0, centre_distance - glm::length(extent));
}

PixelRect box_footprint(const scene::Camera& camera, std::uint32_t width, std::uint32_t height, glm::dvec3 lo,
                        glm::dvec3 hi) {
    const PixelRect whole{0, 0, width, height};
    const CameraBasis b = camera_basis(camera, width, height);
    const bool perspective = camera.projection == scene::Projection::perspective;
    double u_min = HUGE_VAL, u_max = -HUGE_VAL, v_min = HUGE_VAL, v_max = -HUGE_VAL;
    int in_front = 0;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 x((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y, (corner & 4) ? hi.z : lo.z);
        const glm::dvec3 d = x - camera.eye;
        const double z = glm::dot(d, b.forward);
        if (z > 0.0) ++in_front;
        // A perspective ray through (u, v) runs along forward + u right + v up: the corner is on the ray
        // of u = right.d / z. An orthographic one starts at eye + u right + v up.
        const double scale = perspective ? 1.0 / z : 1.0;
        const double u = glm::dot(d, b.right) * scale / b.u_scale, v = glm::dot(d, b.true_up) * scale / b.v_scale;
        u_min = std::min(u_min, u);
        u_max = std::max(u_max, u);
        v_min = std::min(v_min, v);
        v_max = std::max(v_max, v);
    }
    // Every ray moves forward from the eye's plane (camera_ray), so a box wholly behind it is never met;
    // one that straddles it has corners projecting anywhere.
    if (in_front == 0) return {};
    if (perspective && in_front < 8) return whole;
    // Pixel px has u = (2 (px + 0.5) / width - 1), v = (1 - 2 (py + 0.5) / height), as fractions of the
    // half extents; the rays of [u_min, u_max] are those of pixels [x_lo, x_hi].
    auto pixels = [](double a, double b, std::uint32_t n) -> std::pair<std::uint32_t, std::uint32_t> {
        const double first = std::floor((a + 1.0) * 0.5 * n - 0.5) - 2.0;
        const double last = std::ceil((b + 1.0) * 0.5 * n - 0.5) + 2.0;
        if (!(last >= 0.0) || !(first < double(n))) return {0, 0};  // also NaN: nothing
        return {std::uint32_t(std::max(first, 0.0)), std::uint32_t(std::min(last + 1.0, double(n)))};
    };
    const auto [x0, x1] = pixels(u_min, u_max, width);
    const auto [y0, y1] = pixels(-v_max, -v_min, height);  // rows count down from the top
    if (x0 >= x1 || y0 >= y1) return {};
    return {x0, y0, x1, y1};
}

GroupRect groups_covering(const PixelRect& rect, const PixelGrid& grid, std::uint32_t local_size) {
    if (rect.empty()) return {};
    // Grid pixel g is image pixel g * stride + offset: the grid pixels in [a, b) are those from
    // ceil((a - offset) / stride) to before ceil((b - offset) / stride).
    auto grid_pixels = [&](std::uint32_t a, std::uint32_t n) {
        if (a <= grid.offset) return std::uint32_t(0);
        return std::min((a - grid.offset + grid.stride - 1) / grid.stride, n);
    };
    const std::uint32_t gx0 = grid_pixels(rect.x0, grid.width), gx1 = grid_pixels(rect.x1, grid.width);
    const std::uint32_t gy0 = grid_pixels(rect.y0, grid.height), gy1 = grid_pixels(rect.y1, grid.height);
    if (gx0 >= gx1 || gy0 >= gy1) return {};
    return {gx0 / local_size, gy0 / local_size, (gx1 + local_size - 1) / local_size,
            (gy1 + local_size - 1) / local_size};
}

scene::Camera BoxPlacement::camera(const scene::Camera& world) const {
    scene::Camera c = world;
    c.eye = point(world.eye);
    c.target = point(world.target);
    c.up = direction(world.up);
    return c;
}

gpu_layout::MarchParams make_params(const scene::Camera& world_camera, const scene::RenderSettings& settings,
                                    glm::dvec3 extent, const BoxPlacement& placement, double step_world,
                                    double early_termination, const GpuVolume& volume, const TransferTable& table,
                                    const PixelGrid& grid, const TransferPoints* points) {
    const scene::Camera camera = placement.camera(world_camera);
    const CameraBasis b = camera_basis(camera, settings.width, settings.height);
    gpu_layout::MarchParams p{};
    const double anchor = anchor_distance(camera, b, extent);
    p.eye = glm::vec4(glm::vec3(camera.eye + anchor * b.forward), float(anchor));
    p.right = glm::vec4(glm::vec3(b.right), float(b.u_scale));
    p.true_up = glm::vec4(glm::vec3(b.true_up), float(b.v_scale));
    p.forward = glm::vec4(glm::vec3(b.forward), 0.0f);
    p.box_min = glm::vec4(glm::vec3(-extent * 0.5), 0.0f);
    p.box_max = glm::vec4(glm::vec3(extent * 0.5), 0.0f);
    p.inv_extent = glm::vec4(glm::vec3(1.0 / extent), 0.0f);
    const TexelLookup lookup = texel_lookup(table, volume.value_scale, volume.value_offset);
    p.classify =
        glm::vec4(float(lookup.scale), float(lookup.offset), float(volume.value_scale), float(volume.value_offset));
    p.lookup = glm::vec4(lookup.origin, points ? points->sign : 1.0f, points ? float(points->count) : 0.0f, 0.0f);
    p.background = glm::vec4(settings.background);
    const std::size_t per_level = table.entries.size() / table.levels;
    p.march =
        glm::vec4(float(step_world), float(early_termination), float(double(per_level) - 0.5), float(1.0 / step_world));
    if (table.levels > 1) p.lookup.z = float(per_level);
    if (table.preintegrated_resolution > 0) {
        // Bilinear: the fractional index itself (no + 0.5 for rounding), clamped to the last entry.
        const double n = double(table.preintegrated_resolution);
        p.classify.y = float(lookup.offset - 0.5);
        p.march.z = float(n - 1.0);
        p.lookup.w = float(n);
    }
    p.image = glm::uvec4(settings.width, settings.height, grid.stride, grid.offset);
    if (settings.value_range)
        p.value_range = glm::vec4(float(settings.value_range->x), float(settings.value_range->y), 0, 0);
    p.aov = glm::vec4(float(settings.depth_opacity), 0.0f, 0.0f, 0.0f);
    p.bricks = glm::uvec4(volume.bricks.grid[0], volume.bricks.grid[1], volume.bricks.grid[2], 0u);
    p.texels = glm::vec4(float(volume.dims[0]), float(volume.dims[1]), float(volume.dims[2]), 0.0f);
    if (settings.jitter) p.jitter = glm::uvec4(settings.jitter->seed, 0u, 0u, 0u);
    if (settings.crop) {
        if (placement.turned()) throw RuntimeError("internal: a crop box on a turned volume box");
        p.crop_min = glm::vec4(glm::vec3(placement.point(settings.crop->min)), 0.0f);
        p.crop_max = glm::vec4(glm::vec3(placement.point(settings.crop->max)), 0.0f);
    }
    for (std::size_t k = 0; k < settings.clip_planes.size() && k < VC_MAX_CLIP_PLANES; ++k) {
        const scene::ClipPlane& plane = settings.clip_planes[k];
        const glm::dvec3 normal = placement.direction(plane.normal);
        p.clip[k] = glm::vec4(glm::vec3(normal), float(-glm::dot(placement.point(plane.point), normal)));
    }
    if (settings.light) {
        // Camera space: x right, y up, z toward the viewer (against forward).
        const glm::dvec3 d = settings.light->direction;
        const glm::dvec3 toward = settings.light->space == scene::LightSpace::world
                                      ? placement.direction(d)
                                      : d.x * b.right + d.y * b.true_up - d.z * b.forward;
        p.light = glm::vec4(glm::vec3(glm::normalize(toward)), 0.0f);
    }
    return p;
}

}  // namespace volcast::render
