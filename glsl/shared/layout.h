// The one description of what the host hands the kernels: binding ids, specialization-constant ids and
// the parameter block. Included by C++ (src/render) and by GLSL (glsl/kernels). Every member is a
// vec4/uvec4 so std140 and the C++ ABI agree without hidden padding; tests/unit/test_layout.cpp checks
// the offsets against the compiled SPIR-V. Layout only: no math lives here.
#ifndef VOLCAST_LAYOUT_H
#define VOLCAST_LAYOUT_H

// Descriptor bindings (set 0).
#define VC_BINDING_PARAMS 0     // uniform MarchParams
#define VC_BINDING_VOLUME 1     // sampler3D: the volume, one channel
#define VC_BINDING_TF_TABLE 2   // texel buffer rgba32f: dvr: per data value, one step's (emitted rgb,
                                //   opacity); mip/minip/average: the TF's points, (position, rgba) pairs
#define VC_BINDING_OUTPUT 3     // storage buffer vec4[]: premultiplied RGBA, row-major over the pass's grid
#define VC_BINDING_AOV 4        // storage buffer vec4[]: x = Z, y = T, z = value (only the AOVs asked for)
#define VC_BINDING_ISO 5        // uniform IsoParams (iso kernel; lit dvr: the lighting and the grid)
#define VC_BINDING_AOV_NORMAL 6 // storage buffer vec4[]: xyz = world normal (iso with N)
#define VC_BINDING_OCCUPANCY 7  // texel buffer r32ui: per 8^3 brick, x fastest, 0 where a sample in it may
                                //   change a ray, else its distance to the nearest such brick
                                //   (render/occupancy.h, empty_radii; dvr with empty-space skipping)
#define VC_BINDING_BRICK_RANGE 8 // texel buffer rg32f: per 8^3 brick, x fastest, the (min, max) texel a
                                 //   cell of it can reach, widened by a few ulps (iso, mip, minip skipping)
#define VC_BINDING_COUNTERS 9   // storage buffer uint[2]: samples taken by the dispatch, low and high word
                                //   (cleared before it; glsl/lib/counters.glsl)
#define VC_BINDING_GRADIENT 10  // sampler3D, dvr with GRADIENT_TEXTURE: xyz = each voxel's central differences
                                //   (texel units, one voxel either side, clamped); the volume itself otherwise
#define VC_BINDING_BRICK_TABLE 11 // texel buffer rg32ui: a sparse volume's cells, x fastest: (1 + atlas slot,
                                  //   or 0, the cell's constant texel as bits) (render/gpu_volume.h, AtlasLayout)
#define VC_BINDING_NAN_CELLS 12   // texel buffer r32ui: with NAN_CELLS, a bit per cell, set where it has a NaN
                                  //   corner (volume::NanCells, glsl/lib/nan_cells.glsl)
#define VC_BINDING_VOXELS 13      // texel buffer r32f: with VOXEL_BUFFER, the volume's float32 texels, x fastest
                                  //   (rgba8 or rg16 with CORNERS_PER_TEXEL: an 8- or 16-bit volume's corner texels)
#define VC_BINDING_FRAME_PIXELS 14 // storage buffer vec4[]: the contrast probe reads its frame's colour plane here
                                   //   (glsl/lib/probe_pixel.glsl) without FRAME_TEXELS
#define VC_BINDING_CELL_REACH 15   // texel buffer r32f: with CELL_REACH, per cell (-1 .. dims - 1 per axis, x
                                   //   fastest), the largest corner (mip) or minus the smallest (minip)
#define VC_BINDING_FRAME_TEXELS 16 // texel buffer rgba32f: with FRAME_TEXELS, the same colour plane, read by the
                                   //   contrast probe as texels

// Every binding with its descriptor type, in binding order: the host builds its descriptor-set layout from
// this list (render/kernel_catalogue.cpp), so a binding is declared here once. GLSL never expands it.
#define VC_BINDING_TYPES(X)                      \
    X(VC_BINDING_PARAMS, UNIFORM_BUFFER)         \
    X(VC_BINDING_VOLUME, COMBINED_IMAGE_SAMPLER) \
    X(VC_BINDING_TF_TABLE, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_OUTPUT, STORAGE_BUFFER)         \
    X(VC_BINDING_AOV, STORAGE_BUFFER)            \
    X(VC_BINDING_ISO, UNIFORM_BUFFER)            \
    X(VC_BINDING_AOV_NORMAL, STORAGE_BUFFER)     \
    X(VC_BINDING_OCCUPANCY, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_BRICK_RANGE, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_COUNTERS, STORAGE_BUFFER)       \
    X(VC_BINDING_GRADIENT, COMBINED_IMAGE_SAMPLER)   \
    X(VC_BINDING_BRICK_TABLE, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_NAN_CELLS, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_VOXELS, UNIFORM_TEXEL_BUFFER)    \
    X(VC_BINDING_FRAME_PIXELS, STORAGE_BUFFER)     \
    X(VC_BINDING_CELL_REACH, UNIFORM_TEXEL_BUFFER) \
    X(VC_BINDING_FRAME_TEXELS, UNIFORM_TEXEL_BUFFER)

#define VC_MAX_ISOSURFACES 8
#define VC_MAX_CLIP_PLANES 6
#define VC_MAX_SHAPES 8
#define VC_STEP_LEVELS 4         // dvr with ADAPTIVE_STEPS: step tables for 1, 2, 4 and 8 base steps
#define VC_BRICK_SIZE 8u        // voxels per brick edge of the occupancy grid
#define VC_BRICK_SHIFT 3        // log2(VC_BRICK_SIZE)

// Specialization constants: features a scene does not use are compiled out, never branched over.
#define VC_SPEC_LOCAL_SIZE_X 0
#define VC_SPEC_LOCAL_SIZE_Y 1
#define VC_SPEC_ORTHOGRAPHIC 2        // bool: orthographic instead of perspective rays
#define VC_SPEC_EARLY_TERMINATION 3   // bool: stop a ray once transmittance < march.y
#define VC_SPEC_PROJECTION_MODE 4     // int, projection kernel: VC_PROJECTION_MAXIMUM / _MINIMUM / _AVERAGE
#define VC_SPEC_VALUE_RANGE 5         // bool, average: only values within value_range count
#define VC_SPEC_AOV_DEPTH 6           // bool: write Z
#define VC_SPEC_AOV_TRANSMITTANCE 7   // bool: write T
#define VC_SPEC_AOV_VALUE 8           // bool: write value
#define VC_SPEC_ISO_COUNT 9           // int, iso: number of isosurfaces (1 .. VC_MAX_ISOSURFACES)
#define VC_SPEC_PHONG 10              // bool, iso and dvr: Blinn-Phong shading instead of flat colour
#define VC_SPEC_AOV_NORMAL 11         // bool: write N
#define VC_SPEC_SKIP_EMPTY 12         // bool: dvr: step over bricks the occupancy grid marks empty; iso,
                                      //   mip, minip: walk through bricks whose range cannot change the ray
#define VC_SPEC_DIRECTIONAL_LIGHT 13  // bool, with PHONG: the light is MarchParams.light, not the headlight
#define VC_SPEC_PREINTEGRATED 14      // bool, dvr: the table is pre-integrated over (front, back) values
#define VC_SPEC_CROP 15               // bool: cut chords to MarchParams.crop_min/max
#define VC_SPEC_CLIP_PLANES 16        // int: cut chords to the first N of MarchParams.clip (0 .. VC_MAX_CLIP_PLANES)
#define VC_SPEC_JITTER 17             // bool, dvr: start each ray's steps a hashed fraction of a step in
#define VC_SPEC_EXACT_RECONSTRUCTION 18  // bool, dvr and average: trilinear from 8 texel fetches, float weights
#define VC_SPEC_SHAPES 19             // int, dvr: a 2-D TF of this many IsoParams shapes (0: the 1-D table)
#define VC_SPEC_TF_IMAGE 20           // bool, dvr: a 2-D TF picture, its pixels in the TF table buffer
#define VC_SPEC_GRADIENT_TEXTURE 21   // bool, dvr: gradients from VC_BINDING_GRADIENT, not six fetches
#define VC_SPEC_SPLIT 22              // bool: the volume texture holds chunks of a volume too long for one image
#define VC_SPEC_STACK_AXIS 24         // int, with SPLIT: the axis the chunks lie side by side along
#define VC_SPEC_SPARSE 27             // bool: the volume texture is a sparse volume's brick atlas
#define VC_SPEC_ATLAS_COLUMNS 28      // int, with SPARSE: atlas slots per row (render/gpu_volume.h, AtlasLayout)
#define VC_SPEC_ATLAS_ROWS 29         // int, with SPARSE: rows of slots per layer
#define VC_SPEC_SPARSE_SHIFT_X 30     // int, with SPARSE: the brick grid position of voxel 0 along x (0..7)
#define VC_SPEC_SPARSE_SHIFT_Y 31
#define VC_SPEC_SPARSE_SHIFT_Z 32
#define VC_SPEC_NATIVE_SCALE 33       // float: 255 or 65535 when the texels are UNORM codes of the volume's own
                                      //   width (render/gpu_volume.h, TexelFormat); 0: float32 texels
#define VC_SPEC_NATIVE_LOWEST 34      // float, with NATIVE_SCALE or CORNERS_PER_TEXEL: the texel code 0 stands for
                                      //   (-32768, -128 or 0)
#define VC_SPEC_NAN_CELLS 35          // bool: the volume kept NaN voxels ("nan": "transparent"): the cells they
                                      //   touch hold no field (VC_BINDING_NAN_CELLS)
#define VC_SPEC_CHUNK_X 36            // int, with SPLIT: voxels per chunk along x (the volume's, unsplit)
#define VC_SPEC_CHUNK_Y 37
#define VC_SPEC_CHUNK_Z 38
#define VC_SPEC_CHUNKS_X 39           // int, with SPLIT: chunks along x (1: x is not split)
#define VC_SPEC_CHUNKS_Y 40
#define VC_SPEC_CHUNKS_Z 41
#define VC_SPEC_VOXEL_BUFFER 42       // bool: voxels are read by index from VC_BINDING_VOXELS, not the texture
#define VC_SPEC_CELL_REACH 43         // bool, mip/minip with VOXEL_BUFFER: the walk passes cells that cannot beat
                                      //   the extremum so far by VC_BINDING_CELL_REACH, without fetching corners
                                      //   (iso, mip, minip on a CPU device: render/gpu_volume.h)
#define VC_SPEC_ADAPTIVE_STEPS 44     // bool, dvr: steps of 2, 4, 8 base steps where the transmittance is low;
                                      //   the TF table then holds VC_STEP_LEVELS tables, lookup.z entries each
#define VC_SPEC_FRAME_TEXELS 45       // bool: the contrast probe reads its frame's pixels from VC_BINDING_FRAME_TEXELS
                                      //   (the frame has at most maxTexelBufferElements pixels)
#define VC_SPEC_CORNERS_PER_TEXEL 46  // int, with VOXEL_BUFFER: it holds an 8-bit volume's corner quads (4, RGBA8
                                      //   codes) or a 16-bit one's corner pairs (2, RG16); 0: float32 texels
                                      //   (render/gpu_volume.h, GpuVolume::corners_per_texel)

#define VC_PROJECTION_MAXIMUM 0
#define VC_PROJECTION_MINIMUM 1
#define VC_PROJECTION_AVERAGE 2

#ifdef __cplusplus
#include <glm/vec4.hpp>
namespace volcast::gpu_layout {
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
using ivec4 = glm::ivec4;
#endif

struct MarchParams {
    vec4 eye;          // xyz: the eye moved w along forward (w >= 0: an anchor near the volume, so that a
                       // distant eye loses no precision; glsl/lib/camera.glsl), volume frame
    vec4 right;        // xyz: camera right; w: u scale (aspect * tan(fov_y/2), or aspect * ortho_height/2)
    vec4 true_up;      // xyz: camera up; w: v scale (tan(fov_y/2), or ortho_height/2)
    vec4 forward;      // xyz: view direction
    vec4 box_min;      // xyz: -extent/2 (world)
    vec4 box_max;      // xyz: +extent/2 (world)
    vec4 inv_extent;   // xyz: 1/extent, world offset from box_min -> texture coordinate
    vec4 classify;     // xy: texel -> TF table index + 0.5 ((texel - lookup.x) * x + y); zw: texel -> data
                       // value (z * texel + w)
    vec4 background;   // premultiplied RGBA composited under the volume
    vec4 march;        // x: step h (world units); y: early-termination transmittance;
                       // z: last table index + 0.5 (pre-integrated: the last index); w: 1 / h
    uvec4 image;       // xy: image width, height; z, w: pixel = invocation * z + w (probe grids)
    vec4 value_range;  // xy: [lo, hi] in data units (average with a value range)
    vec4 aov;          // x: depth opacity (Z of dvr)
    uvec4 bricks;      // xyz: bricks per axis of the brick grid (every kernel that skips empty space)
    vec4 texels;       // xyz: volume dims: texel coordinates (brick = floor(texel / 8)) = texture coordinates * dims
    vec4 lookup;       // dvr: x = the texel at step-table entry 0, rounded to float, z = entries per step
                       // length (ADAPTIVE_STEPS; 0 otherwise), w = a pre-integrated table's resolution;
                       // mip/minip/average: y = +1 or -1, the sign that puts texels in the TF's order,
                       // z = the number of TF points
    vec4 light;        // xyz: unit direction toward the directional light, volume frame (DIRECTIONAL_LIGHT)
    vec4 crop_min;     // xyz: the crop box, volume frame (CROP)
    vec4 crop_max;
    vec4 clip[VC_MAX_CLIP_PLANES];  // xyz: unit normal toward what is kept; w: -dot(point, normal) (CLIP_PLANES)
    uvec4 jitter;      // x: seed, y: frame number (JITTER)
    uvec4 contrast;    // the contrast probe, dispatched with the error probe after its rows
                       //   (glsl/lib/output.glsl, probe_pixel.glsl): x = the side of the frame's blocks (0: no
                       //   contrast probe), y = where in the output its colours go (the probe grid's size),
                       //   z = its first invocation row, w = where its chosen pixels go
    uvec4 contrast_groups;  // the contrast probe's workgroups that may see the box: x0, y0, x1, y1 (its own rows)
    uvec4 coarse;      // a trial's frame pass over the probe's pixels, dispatched with the probe after its rows:
                       //   x = its first invocation row (0: none), y = where its colours go (the probe grid's
                       //   size), z = its step table's first entry, w = its occupancy grid's first brick
    vec4 coarse_march; // its step: x = h, y = 1 / h
};

// The isosurfaces, in the volume's texel units, and what the iso kernel needs of the voxel grid.
struct IsoParams {
    vec4 surface[VC_MAX_ISOSURFACES];   // x: isovalue (texel units), y: opacity, z: isovalue (data units)
    vec4 color[VC_MAX_ISOSURFACES];     // rgb
    vec4 phong;                         // ka, kd, ks, shininess
    vec4 shading;                       // x: lit dvr: 1 / the gradient magnitude of full shading, texel units
                                        //   per world length (+inf: any gradient); y: 2-D TF: 1 / opacity_unit
    // The 2-D TF's shapes (dvr with SHAPES), in texel units: value x, y = box [lo, hi] or Gaussian
    // (centre, 1 / sigma), w = 0 box, 1 Gaussian; gradient likewise, per world length; color rgb, alpha.
    vec4 shape_value[VC_MAX_SHAPES];
    vec4 shape_gradient[VC_MAX_SHAPES];
    vec4 shape_color[VC_MAX_SHAPES];
    // A 2-D TF picture (TF_IMAGE): its pixel coordinates x = texel * image_value.x + image_value.y, clamped
    // to [0, image_value.z]; y = gradient * image_gradient.x + image_gradient.y, clamped to
    // [0, image_gradient.z]; image_value.w its width.
    vec4 image_value;
    vec4 image_gradient;
    vec4 grid;                          // xyz: 1 / spacing (world -> voxel-centre grid)
    ivec4 dims;                         // xyz: volume dims
};

#ifdef __cplusplus
static_assert(sizeof(MarchParams) == (24 + VC_MAX_CLIP_PLANES) * 16, "MarchParams must stay a whole number of vec4s");
}  // namespace volcast::gpu_layout
#endif

#endif
