// A volume longer than the device's 3-D images along one or two axes goes to the device in chunks stacked
// side by side (render/gpu_volume.h, TextureLayout): every kernel must read from them the field it reads from one
// image. Forced here on small volumes by a low image limit, so that the split and the whole image can be
// compared on one device.
#include <cmath>
#include <cstring>
#include <random>
#include <tuple>

#include "core/error.h"
#include "gpu_test.h"
#include "render/gpu_volume.h"

namespace volcast {
namespace {

using testing::GpuTest;

using volcast::testing::random_uint8;

scene::TransferFunction ramp_tf() {
    scene::TransferFunction tf;
    tf.points = {{0, {0.1, 0.2, 0.9}, 0.0}, {120, {0.9, 0.5, 0.1}, 0.4}, {255, {1.0, 1.0, 0.8}, 0.9}};
    tf.opacity_unit = 4.0;
    return tf;
}

// Along the long axis, at a slant: its rays cross every chunk boundary, the faces and the aprons.
scene::Camera slanted(const volume::Volume& v, int long_axis) {
    scene::Camera c;
    glm::dvec3 eye(9.0, -13.0, 7.0);
    eye[long_axis] = 1.2 * double(v.dims[std::size_t(long_axis)]);
    c.eye = eye;
    c.up = long_axis == 2 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    c.fov_y_degrees = 40;
    return c;
}

// The frames compared must show something: alpha over 5% of the pixels on average.
void expect_shows_enough(const Frame& frame, const char* name) {
    double alpha = 0.0;
    for (const auto& px : frame.rgba) alpha += px.a;
    EXPECT_GT(alpha, 0.05 * double(frame.rgba.size())) << name << ": the view shows too little to compare";
}

struct Case {
    const char* name;
    scene::Mode mode;
    scene::Reconstruction reconstruction;
    scene::Shading shading;
    bool bit_equal;  // the kernel reads texels by index: the same texels, so the same image
};

TEST(TextureLayout, SplitsTheOneLongAxisAndStacksTheChunksAlongAnother) {
    const render::TextureLayout whole = render::plan_texture({300, 20, 10}, 512, "v");
    EXPECT_FALSE(whole.split());
    EXPECT_EQ(whole.texels(), 300u * 20u * 10u);

    // 1000 voxels in 2 chunks of 500 (balanced, not 510 + 490), stacked along z, the shorter other axis.
    const render::TextureLayout split = render::plan_texture({1000, 20, 10}, 512, "v");
    ASSERT_TRUE(split.split());
    EXPECT_EQ(split.stack_axis, 2);
    EXPECT_EQ(split.chunks, (std::array<std::int64_t, 3>{2, 1, 1}));
    EXPECT_EQ(split.chunk[0], 500);
    EXPECT_EQ(split.image, (std::array<std::uint32_t, 3>{502, 20, 24}));
    // Every voxel is held by its chunk, and each apron texel copies the neighbour chunk's voxel (or the face's).
    using Index = std::array<std::int64_t, 3>;
    const Index dims{1000, 20, 10};
    EXPECT_EQ(split.voxel_of({1, 0, 1}, dims), (Index{0, 0, 0}));         // chunk 0's first voxel
    EXPECT_EQ(split.voxel_of({0, 0, 1}, dims), (Index{0, 0, 0}));         // its apron at the face: clamped
    EXPECT_EQ(split.voxel_of({501, 0, 1}, dims), (Index{500, 0, 0}));     // its upper apron: chunk 1's first
    EXPECT_EQ(split.voxel_of({0, 0, 13}, dims), (Index{499, 0, 0}));      // chunk 1's lower apron: chunk 0's last
    EXPECT_EQ(split.voxel_of({1, 0, 12}, dims), (Index{500, 0, 0}));      // chunk 1's apron along the stacking
    EXPECT_EQ(split.voxel_of({501, 19, 23}, dims), (Index{999, 19, 9}));  // past the far faces: clamped

    // Two long axes: 1000 x 700 in 2 x 2 chunks (500 and 350 voxels), the four stacked along z in x-fastest
    // order of their indices.
    const render::TextureLayout two = render::plan_texture({1000, 700, 10}, 512, "v");
    ASSERT_TRUE(two.split());
    EXPECT_EQ(two.stack_axis, 2);
    EXPECT_EQ(two.chunks, (std::array<std::int64_t, 3>{2, 2, 1}));
    EXPECT_EQ(two.chunk, (std::array<std::int64_t, 3>{500, 350, 10}));
    EXPECT_EQ(two.image, (std::array<std::uint32_t, 3>{502, 352, 48}));
    const Index wide{1000, 700, 10};
    EXPECT_EQ(two.voxel_of({1, 1, 1}, wide), (Index{0, 0, 0}));       // chunk (0, 0)
    EXPECT_EQ(two.voxel_of({1, 1, 13}, wide), (Index{500, 0, 0}));    // chunk (1, 0)
    EXPECT_EQ(two.voxel_of({1, 1, 25}, wide), (Index{0, 350, 0}));    // chunk (0, 1)
    EXPECT_EQ(two.voxel_of({0, 0, 37}, wide), (Index{499, 349, 0}));  // chunk (1, 1)'s corner apron
    EXPECT_EQ(two.voxel_of({501, 351, 47}, wide), (Index{999, 699, 9}));

    // What cannot be laid out is refused, naming the dims and the limit.
    EXPECT_THROW(render::plan_texture({1000, 1000, 1000}, 512, "v"), DeviceError);
    EXPECT_THROW(render::plan_texture({1000, 1000, 200}, 512, "v"), DeviceError) << "4 x 202 along z";
    try {
        render::plan_texture({5000, 300, 300}, 512, "big.nii");
        FAIL() << "a layout that cannot fit was planned";
    } catch (const DeviceError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("big.nii: dims 5000x300x300"), std::string::npos) << what;
        EXPECT_NE(what.find("at most 512 texels per axis"), std::string::npos) << what;
    }
}

TEST(TextureLayout, AVolumeTooLargeForTheDeviceIsRefusedWithWhatWouldFit) {
    const gpu::DeviceCapacity lavapipe{4096, std::uint64_t(2) << 30, std::uint64_t(2) << 30};
    EXPECT_NO_THROW(render::check_volume_fits({{512, 512, 512}, VoxelType::uint8}, lavapipe, "llvmpipe", "v"));
    EXPECT_NO_THROW(render::check_volume_fits({{8000, 256, 64}, VoxelType::int16}, lavapipe, "llvmpipe", "v"));
    // 4 GiB as float32, 1 GiB in its own 8 bits: it fits.
    EXPECT_NO_THROW(render::check_volume_fits({{1024, 1024, 1024}, VoxelType::uint8}, lavapipe, "llvmpipe", "v"));
    try {
        render::check_volume_fits({{1024, 1024, 1024}, VoxelType::float32}, lavapipe, "llvmpipe", "big.nrrd");
        FAIL() << "a 4 GiB texture was let through to a 2 GiB device";
    } catch (const DeviceError& e) {
        const std::string what = e.what();
        for (const char* expected :
             {"big.nrrd: 1024x1024x1024 float32 voxels need 4.00 GiB", "a float32 texture", "llvmpipe has 2.00 GiB",
              "\"downsample\": 2 needs 0.50 GiB", "\"region\": [[", "]]"})
            EXPECT_NE(what.find(expected), std::string::npos) << expected << " in " << what;
    }
    try {
        render::check_volume_fits({{1536, 1536, 1024}, VoxelType::int16}, lavapipe, "llvmpipe", "ct.nrrd");
        FAIL() << "a 4.5 GiB texture was let through to a 2 GiB device";
    } catch (const DeviceError& e) {
        const std::string what = e.what();
        for (const char* expected : {"ct.nrrd: 1536x1536x1024 int16 voxels need 4.50 GiB",
                                     "a texture of their own 16 bits", "\"downsample\": 2 needs 1.1"})
            EXPECT_NE(what.find(expected), std::string::npos) << expected << " in " << what;
    }
}

TEST(TexelFormat, AnIntegerVolumeGoesInItsOwnWidthOnlyWhenFloatDoesNotFit) {
    const std::uint64_t gib = std::uint64_t(1) << 30;
    using render::TexelFormat;
    EXPECT_EQ(render::choose_texel_format(VoxelType::uint8, gib / 8, 2 * gib, 2 * gib), TexelFormat::float32);
    EXPECT_EQ(render::choose_texel_format(VoxelType::uint8, gib, 2 * gib, 2 * gib), TexelFormat::unorm8);
    EXPECT_EQ(render::choose_texel_format(VoxelType::int16, gib / 2, 2 * gib, 2 * gib), TexelFormat::unorm16);
    EXPECT_EQ(render::choose_texel_format(VoxelType::int16, gib, 2 * gib, 2 * gib), TexelFormat::float32)
        << "2 GiB of 16-bit texels do not fit either: float32 is what is refused";
    EXPECT_EQ(render::choose_texel_format(VoxelType::int32, gib, 2 * gib, 2 * gib), TexelFormat::float32);
    EXPECT_EQ(render::choose_texel_format(VoxelType::int8, 8, 0, 0, true), TexelFormat::unorm8);
}

TEST_F(GpuTest, EveryKernelReadsASplitVolumeAsOneImage) {
    const std::array<Case, 6> cases{{
        {"dvr", scene::Mode::dvr, scene::Reconstruction::fast, scene::Shading::none, false},
        {"dvr exact", scene::Mode::dvr, scene::Reconstruction::exact, scene::Shading::none, true},
        {"dvr lit", scene::Mode::dvr, scene::Reconstruction::fast, scene::Shading::phong, false},
        {"iso", scene::Mode::iso, scene::Reconstruction::fast, scene::Shading::phong, true},
        {"mip", scene::Mode::mip, scene::Reconstruction::fast, scene::Shading::none, true},
        {"average", scene::Mode::average, scene::Reconstruction::fast, scene::Shading::none, false},
    }};
    // Split along x (stacked along y), along x and y (stacked along z) and along x and z (along y): at
    // limit 24, 40 or 36 voxels make 2 chunks.
    struct Split {
        std::array<std::int64_t, 3> dims;
        int long_axis;  // the camera's
    };
    for (const Split& split_case : {Split{{40, 6, 7}, 0}, Split{{40, 36, 4}, 0}, Split{{36, 4, 40}, 2}}) {
        const std::array<std::int64_t, 3> dims = split_case.dims;
        const int long_axis = split_case.long_axis;
        const volume::Volume v = random_uint8(dims, 11u + unsigned(dims[0] + dims[1]));
        const scene::Camera camera = slanted(v, long_axis);
        for (const Case& c : cases) {
            scene::RenderSettings s;
            s.width = s.height = 48;
            s.step = 0.5;
            s.mode = c.mode;
            s.reconstruction = c.reconstruction;
            s.shading = c.shading;
            if (c.mode == scene::Mode::iso) s.isosurfaces = {scene::IsoSurface{140.0, {}, 1.0}};
            render::RendererOptions whole;
            whole.gradient_texture = false;  // a split volume's gradients are six fetches: compare like with like
            whole.voxel_buffer = false;      // the cell walks read the (split) texture, as on a GPU
            render::RendererOptions chunks = whole;
            chunks.max_image_3d = 24;
            render::Renderer one(context(), v, ramp_tf(), s, camera.projection, whole);
            render::Renderer split(context(), v, ramp_tf(), s, camera.projection, chunks);
            ASSERT_FALSE(one.variant().split_texture) << c.name;
            ASSERT_TRUE(split.variant().split_texture) << c.name;
            const Frame a = one.render(camera);
            const Frame b = split.render(camera);
            const auto e = testing::compare(a, b);
            std::printf("[ figures ] split %s, %s: RMSE %.3g, max %.3g\n", volume::dims_string(dims).c_str(), c.name,
                        e.rmse, e.max_abs);
            expect_shows_enough(a, c.name);
            if (c.bit_equal)
                EXPECT_TRUE(testing::bit_equal(a, b))
                    << c.name << " of " << volume::dims_string(dims) << ": max " << e.max_abs;
            else
                EXPECT_LE(e.max_abs, 2e-5) << c.name << " of " << volume::dims_string(dims);
        }
    }
}

// The cell walks (iso, mip, minip) read voxels by index: from a texel buffer of the float32 texels (the
// default on a CPU device) they read what they read from the texture, so the images are the same bit for
// bit, AOVs included.
TEST_F(GpuTest, CellWalksReadTheSameVoxelsFromABufferAsFromTheTexture) {
    volume::Volume floats = volume::make_procedural(volume::ProceduralKind::blobs, {23, 19, 17}, {1.0, 1.3, 0.8});
    for (const volume::Volume& v : {random_uint8({13, 11, 9}, 31u), floats}) {
        scene::TransferFunction tf;
        tf.points = {{v.min_value, {0.1, 0.2, 0.9}, 0.0}, {v.max_value, {1.0, 1.0, 0.8}, 0.9}};
        const scene::Camera camera = slanted(v, 0);
        for (const scene::Mode mode : {scene::Mode::iso, scene::Mode::mip, scene::Mode::minip}) {
            scene::RenderSettings s;
            s.width = s.height = 40;
            s.mode = mode;
            s.aovs.value = true;
            if (mode == scene::Mode::iso) {
                s.isosurfaces = {scene::IsoSurface{0.4 * v.min_value + 0.6 * v.max_value, {}, 1.0}};
                s.aovs.depth = s.aovs.normal = true;
            }
            render::RendererOptions texture, buffer;
            texture.voxel_buffer = false;
            buffer.voxel_buffer = true;
            render::Renderer a(context(), v, tf, s, camera.projection, texture);
            render::Renderer b(context(), v, tf, s, camera.projection, buffer);
            ASSERT_FALSE(a.variant().voxel_buffer);
            ASSERT_TRUE(b.variant().voxel_buffer);
            // MIP and MinIP pass cells by their reach there (the image must not change).
            EXPECT_EQ(b.variant().cell_reach, mode != scene::Mode::iso) << scene::to_string(mode);
            const Frame fa = a.render(camera), fb = b.render(camera);
            // Rays that see a value (MinIP's lowest is often transparent, so not alpha).
            std::size_t seen = 0;
            for (const float value : fa.aovs.at("value")) seen += std::isfinite(value) ? 1 : 0;
            EXPECT_GT(seen, fa.rgba.size() / 20) << scene::to_string(mode) << ": too little to compare";
            EXPECT_TRUE(testing::bit_equal(fa, fb)) << scene::to_string(mode) << " of " << to_string(v.type);
            for (const auto& [name, plane] : fa.aovs)
                EXPECT_EQ(std::memcmp(plane.data(), fb.aovs.at(name).data(), plane.size() * sizeof(plane[0])), 0)
                    << scene::to_string(mode) << ", AOV " << name;
        }
    }
    // DVR (and the average) of a float volume filter the field through the texture: never a buffer.
    scene::RenderSettings dvr;
    dvr.width = dvr.height = 8;
    render::RendererOptions buffer;
    buffer.voxel_buffer = true;
    EXPECT_FALSE(render::Renderer(context(), floats, ramp_tf(), dvr, scene::Projection::perspective, buffer)
                     .variant()
                     .voxel_buffer);
}

// An 8- or 16-bit volume of `type` from random bytes: 8 bits as they are (int8: -128 .. 127), 16 bits
// spread over the type's range, its lowest value included.
volume::Volume random_integers(VoxelType type, std::array<std::int64_t, 3> dims, unsigned seed) {
    volume::Volume v = random_uint8(dims, seed);
    if (voxel_size(type) == 2) {
        std::vector<std::byte> wide(v.voxels.size() * 2);
        for (std::size_t i = 0; i < v.voxels.size(); ++i) {
            const int byte = std::to_integer<int>(v.voxels[i]);
            const auto code = std::uint16_t(i == 0 ? 0 : byte * 257);
            const auto value = type == VoxelType::int16 ? std::uint16_t(code ^ 0x8000u) : code;  // int16: -32768 ..
            std::memcpy(wide.data() + 2 * i, &value, 2);
        }
        v.voxels = std::move(wide);
    }
    v.type = type;
    volume::finish_volume(v);
    return v;
}

// DVR and the average of an 8- or 16-bit volume read its corner texels from a buffer (render/gpu_volume.h;
// the default on a CPU device) and blend them as exact reconstruction blends the texture's eight texels:
// every image is the float32 texture's with exact reconstruction, bit for bit, whichever reconstruction the
// scene asks for, lit (six samples a gradient), pre-integrated, with adaptive steps, and for signed types'
// codes.
TEST_F(GpuTest, CornerTexelsGiveTheImageOfExactReconstructionBitForBit) {
    for (const VoxelType type : {VoxelType::uint8, VoxelType::int8, VoxelType::uint16, VoxelType::int16}) {
        const volume::Volume v = random_integers(type, {12, 9, 8}, 40u + unsigned(type));
        scene::TransferFunction tf;
        tf.points = {{v.min_value, {0.1, 0.2, 0.9}, 0.0},
                     {0.5 * (v.min_value + v.max_value), {0.9, 0.5, 0.1}, 0.4},
                     {v.max_value, {1.0, 1.0, 0.8}, 0.9}};
        tf.opacity_unit = 4.0;
        const scene::Camera camera = slanted(v, 0);
        struct QuadCase {
            const char* name;
            scene::Mode mode;
            scene::Reconstruction reconstruction;
            scene::Shading shading;
            scene::Classification classification;
            bool adaptive;
        };
        using scene::Classification, scene::Mode, scene::Reconstruction, scene::Shading;
        for (const QuadCase& c : std::array<QuadCase, 6>{{
                 {"dvr", Mode::dvr, Reconstruction::fast, Shading::none, Classification::post, false},
                 {"dvr exact", Mode::dvr, Reconstruction::exact, Shading::none, Classification::post, false},
                 {"dvr lit", Mode::dvr, Reconstruction::fast, Shading::phong, Classification::post, false},
                 {"dvr pre-integrated", Mode::dvr, Reconstruction::fast, Shading::none, Classification::preintegrated,
                  false},
                 {"dvr adaptive", Mode::dvr, Reconstruction::fast, Shading::none, Classification::post, true},
                 {"average", Mode::average, Reconstruction::fast, Shading::none, Classification::post, false},
             }}) {
            scene::RenderSettings s;
            s.width = s.height = 40;
            s.step = 0.5;
            s.mode = c.mode;
            s.reconstruction = c.reconstruction;
            s.shading = c.shading;
            s.classification = c.classification;
            s.adaptive_steps = c.adaptive;
            scene::RenderSettings exact = s;
            exact.reconstruction = scene::Reconstruction::exact;
            render::RendererOptions texture;
            texture.voxel_buffer = false;
            texture.gradient_texture = false;  // lit: six exact samples on both sides
            render::RendererOptions quads = texture;
            quads.voxel_buffer = true;
            render::Renderer reference(context(), v, tf, exact, camera.projection, texture);
            render::Renderer buffered(context(), v, tf, s, camera.projection, quads);
            ASSERT_EQ(reference.variant().corners_per_texel, 0) << c.name;
            ASSERT_EQ(buffered.variant().corners_per_texel, voxel_size(type) == 1 ? 4 : 2) << c.name;
            const Frame a = reference.render(camera);
            const Frame b = buffered.render(camera);
            expect_shows_enough(a, c.name);
            EXPECT_TRUE(testing::bit_equal(a, b))
                << c.name << " of " << to_string(v.type) << ": max " << testing::compare(a, b).max_abs;
        }
    }
}

TEST(CellReach, IsTheExtremeOfEachCellsEightClampedCorners) {
    // Cells -1 .. dims - 1 per axis; corners clamp to the volume, texels as the voxel buffer holds them.
    const volume::Volume v = random_uint8({5, 4, 3}, 7u);
    render::GpuVolume uploaded;
    uploaded.stored_multiply = 1.0 / 255.0;
    const std::vector<float> highest = render::cell_reach(v, uploaded, true);
    const std::vector<float> lowest = render::cell_reach(v, uploaded, false);
    const auto nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    ASSERT_EQ(highest.size(), std::size_t((nx + 1) * (ny + 1) * (nz + 1)));
    auto texel = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        x = std::clamp<std::int64_t>(x, 0, nx - 1), y = std::clamp<std::int64_t>(y, 0, ny - 1);
        z = std::clamp<std::int64_t>(z, 0, nz - 1);
        return float((double(std::to_integer<int>(v.voxels[std::size_t((z * ny + y) * nx + x)])) - 0.0) *
                     uploaded.stored_multiply);
    };
    for (std::int64_t z = -1; z < nz; ++z)
        for (std::int64_t y = -1; y < ny; ++y)
            for (std::int64_t x = -1; x < nx; ++x) {
                float hi = -1.0f, lo = 2.0f;
                for (int c = 0; c < 8; ++c) {
                    const float t = texel(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2));
                    hi = std::max(hi, t);
                    lo = std::min(lo, t);
                }
                const std::size_t i = std::size_t(((z + 1) * (ny + 1) + (y + 1)) * (nx + 1) + (x + 1));
                EXPECT_EQ(highest[i], hi) << x << " " << y << " " << z;
                EXPECT_EQ(lowest[i], -lo) << x << " " << y << " " << z;
            }
}

// An 8- or 16-bit volume in its own texel width (render/gpu_volume.h, TexelFormat) is read by texel and
// blended as exact reconstruction does: every kernel's image is the float32 texture's with exact
// reconstruction, bit for bit (the integers come back exactly from their UNORM codes).
TEST_F(GpuTest, EveryKernelReadsTexelsInTheVolumesOwnWidthExactly) {
    const volume::Volume signed16 = random_integers(VoxelType::int16, {9, 8, 7}, 21u);
    for (const volume::Volume& v : {random_uint8({9, 8, 7}, 20u), signed16}) {
        scene::TransferFunction tf;
        tf.points = {{v.min_value, {0.1, 0.2, 0.9}, 0.0},
                     {0.5 * (v.min_value + v.max_value), {0.9, 0.5, 0.1}, 0.4},
                     {v.max_value, {1.0, 1.0, 0.8}, 0.9}};
        tf.opacity_unit = 4.0;
        const scene::Camera camera = slanted(v, 0);
        for (const Case& c : std::array<Case, 5>{{
                 {"dvr", scene::Mode::dvr, scene::Reconstruction::fast, scene::Shading::none, true},
                 {"dvr lit", scene::Mode::dvr, scene::Reconstruction::fast, scene::Shading::phong, true},
                 {"iso", scene::Mode::iso, scene::Reconstruction::fast, scene::Shading::phong, true},
                 {"mip", scene::Mode::mip, scene::Reconstruction::fast, scene::Shading::none, true},
                 {"average", scene::Mode::average, scene::Reconstruction::fast, scene::Shading::none, true},
             }}) {
            scene::RenderSettings s;
            s.width = s.height = 40;
            s.step = 0.5;
            s.mode = c.mode;
            s.shading = c.shading;
            if (c.mode == scene::Mode::iso)
                s.isosurfaces = {scene::IsoSurface{0.4 * v.min_value + 0.6 * v.max_value, {}, 1.0}};
            scene::RenderSettings exact = s;
            exact.reconstruction = scene::Reconstruction::exact;
            render::RendererOptions float_texels;
            float_texels.gradient_texture = false;  // the own-width path takes six exact samples
            render::RendererOptions own = float_texels;
            own.native_texels = true;
            render::Renderer reference(context(), v, tf, exact, camera.projection, float_texels);
            render::Renderer narrow(context(), v, tf, s, camera.projection, own);
            ASSERT_FALSE(reference.variant().native_texels) << c.name;
            ASSERT_TRUE(narrow.variant().native_texels) << c.name;
            const Frame a = reference.render(camera);
            const Frame b = narrow.render(camera);
            expect_shows_enough(a, c.name);
            EXPECT_TRUE(testing::bit_equal(a, b))
                << c.name << " of " << to_string(v.type) << ": max " << testing::compare(a, b).max_abs;
        }
    }
}

TEST_F(GpuTest, AVolumeLongerThanTheDevicesImagesRendersInChunks) {
    // 300 voxels past the device's own limit: split into two chunks, the boundary at the box's centre,
    // where this view looks. MIP and the average against the CPU reference of the contract.
    const auto limit = std::int64_t(context().limits().maxImageDimension3D);
    const volume::Volume v = random_uint8({limit + 300, 6, 5}, 5u);
    scene::Camera camera;
    camera.projection = scene::Projection::orthographic;
    camera.eye = {0, -50, 0};
    camera.up = {0, 0, 1};
    camera.ortho_height = 8;
    const reference::Field field(v);
    // MIP through the split texture (as on a GPU) and from the voxel buffer (lavapipe's default), which
    // no image limit cuts.
    for (const auto& [mode, reference_mode, buffer] :
         {std::tuple{scene::Mode::mip, reference::ProjectionMode::maximum, false},
          std::tuple{scene::Mode::mip, reference::ProjectionMode::maximum, true},
          std::tuple{scene::Mode::average, reference::ProjectionMode::average, false}}) {
        scene::RenderSettings s;
        s.width = s.height = 64;
        s.mode = mode;
        render::RendererOptions options;
        options.voxel_buffer = buffer;
        render::Renderer renderer(context(), v, ramp_tf(), s, camera.projection, options);
        ASSERT_EQ(renderer.variant().split_texture, !buffer);
        ASSERT_EQ(renderer.variant().voxel_buffer, buffer);
        const Frame frame = renderer.render(camera);
        const Frame exact = reference::render_projection(camera, ramp_tf(), s, field, reference_mode);
        const auto e = testing::compare(frame, exact);
        std::printf("[ figures ] %lldx6x5 in chunks, %s against the reference: RMSE %.3g, max %.3g\n",
                    static_cast<long long>(v.dims[0]), scene::to_string(mode), e.rmse, e.max_abs);
        // MIP is exact; the average is a midpoint sum at step 0.5 (about 1e-4 here); a wrong chunk's voxel
        // would be off by tenths.
        EXPECT_LE(e.max_abs, mode == scene::Mode::mip ? 1e-6 : 1e-3) << scene::to_string(mode);
    }
}

}  // namespace
}  // namespace volcast
