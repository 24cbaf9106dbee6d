#pragma once
// What the host hands one march: the camera's basis and the parameter block of glsl/shared/layout.h.
// The renderer fills it for every dispatch; the benchmarks' plain march (bench/) fills it the same way.
#include <cstdint>
#include <utility>

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec3.hpp>

#include "render/classification.h"
#include "render/gpu_volume.h"
#include "scene/scene.h"
#include "shared/layout.h"

namespace volcast::render {

// The contract's camera: forward, right and true up, and the image plane's half extents.
struct CameraBasis {
    glm::dvec3 forward, right, true_up;
    double u_scale, v_scale;
};
CameraBasis camera_basis(const scene::Camera& camera, std::uint32_t width, std::uint32_t height);

// Which pixels a dispatch renders: (gid * stride + offset), so a probe can take a sparse subset.
struct PixelGrid {
    std::uint32_t stride = 1;
    std::uint32_t offset = 0;
    std::uint32_t width = 0;  // pixels of the grid in x and y
    std::uint32_t height = 0;
};

// How far in front of the eye the kernels start the rays (glsl/lib/camera.glsl): 0 for an eye near the
// volume, else the distance to the plane one box diagonal in front of the volume's centre.
double anchor_distance(const scene::Camera& camera, const CameraBasis& basis, glm::dvec3 extent);

// Where the box lies in the world (volume::Volume::centre and rotation): the kernels march it centred on
// the origin along its own axes, so what the scene states in the world (the camera, a light, clip planes)
// is brought into that frame: points by R^T (x - centre), directions by R^T.
struct BoxPlacement {
    glm::dvec3 centre{0.0};
    glm::dmat3 rotation{1.0};  // columns: the world directions of the box's axes
    bool turned() const { return rotation != glm::dmat3(1.0); }
    glm::dvec3 point(glm::dvec3 world) const { return glm::transpose(rotation) * (world - centre); }
    glm::dvec3 direction(glm::dvec3 world) const { return glm::transpose(rotation) * world; }
    scene::Camera camera(const scene::Camera& world) const;
};

// The parameter block for one dispatch: camera basis in double precision, then rounded once to float.
// `points`: the TF's points a projection kernel evaluates (their sign and count; the entries are its
// table buffer). A crop box is axis-aligned in the world, so a turned box takes none (the scene checks
// refuse it).
gpu_layout::MarchParams make_params(const scene::Camera& camera, const scene::RenderSettings& settings,
                                    glm::dvec3 extent, const BoxPlacement& placement, double step_world,
                                    double early_termination, const GpuVolume& volume, const TransferTable& table,
                                    const PixelGrid& grid, const TransferPoints* points = nullptr);

// Image pixels [x0, x1) x [y0, y1).
struct PixelRect {
    std::uint32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool empty() const { return x0 >= x1 || y0 >= y1; }
};

// The pixels whose rays can meet the box [lo, hi] (volume frame, as the camera): the rectangle around
// its corners' projections, two pixels wider on every side so that the kernels' float rays at the
// silhouette stay inside. Empty when the box lies wholly behind the eye's plane, the whole image when it
// straddles that plane (the projection has no bound). Pixels outside see only the background.
PixelRect box_footprint(const scene::Camera& camera, std::uint32_t width, std::uint32_t height, glm::dvec3 lo,
                        glm::dvec3 hi);

// The workgroups of a dispatch over `grid` (groups of `local_size` x `local_size` grid pixels) that hold a
// pixel of `rect`: [first, end) per axis.
struct GroupRect {
    std::uint32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
GroupRect groups_covering(const PixelRect& rect, const PixelGrid& grid, std::uint32_t local_size);

}  // namespace volcast::render
