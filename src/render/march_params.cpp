#include "render/march_params.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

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

gpu_layout::MarchParams make_params(const scene::Camera& camera, const scene::RenderSettings& settings,
                                    glm::dvec3 extent, double step_world, double early_termination,
                                    const GpuVolume& volume, const TransferTable& table, const PixelGrid& grid,
                                    const TransferPoints* points) {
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
    p.march = glm::vec4(float(step_world), float(early_termination), float(double(table.entries.size()) - 0.5),
                        float(1.0 / step_world));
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
        p.crop_min = glm::vec4(glm::vec3(settings.crop->min), 0.0f);
        p.crop_max = glm::vec4(glm::vec3(settings.crop->max), 0.0f);
    }
    for (std::size_t k = 0; k < settings.clip_planes.size() && k < VC_MAX_CLIP_PLANES; ++k) {
        const scene::ClipPlane& plane = settings.clip_planes[k];
        p.clip[k] = glm::vec4(glm::vec3(plane.normal), float(-glm::dot(plane.point, plane.normal)));
    }
    if (settings.light) {
        // Camera space: x right, y up, z toward the viewer (against forward).
        const glm::dvec3 d = settings.light->direction;
        const glm::dvec3 toward =
            settings.light->space == scene::LightSpace::world ? d : d.x * b.right + d.y * b.true_up - d.z * b.forward;
        p.light = glm::vec4(glm::vec3(glm::normalize(toward)), 0.0f);
    }
    return p;
}

}  // namespace volcast::render
