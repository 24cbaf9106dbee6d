// Integer data compares exactly at its own values: an isovalue equal to a voxel's value finds it, and
// MIP returns it unchanged, for every uint8 value and sweeps of uint16 and int16 (the texels hold the
// stored numbers themselves, not a normalized code).
#include <cstring>
#include <vector>

#include "gpu_test.h"

using namespace volcast;
using volcast::testing::GpuTest;

namespace {

// 16 x 16 columns of 3 x 3 voxels seen from above, one value each (column i + 16 j holds values[i + 16 j]),
// standing on and under a layer of `background`, so a ray down a column's centre crosses exactly its value.
constexpr int kColumns = 16, kWidth = 3, kDepth = 8;

template <typename T>
volume::Volume columns(VoxelType type, const std::vector<T>& values, T background) {
    volume::Volume v;
    v.dims = {kColumns * kWidth, kColumns * kWidth, kDepth};
    v.type = type;
    std::vector<T> voxels(std::size_t(v.dims[0] * v.dims[1] * v.dims[2]), background);
    for (int z = 2; z < kDepth - 2; ++z)
        for (int y = 0; y < v.dims[1]; ++y)
            for (int x = 0; x < v.dims[0]; ++x)
                voxels[std::size_t(x + v.dims[0] * (y + v.dims[1] * z))] =
                    values[std::size_t(x / kWidth + kColumns * (y / kWidth))];
    v.voxels.resize(voxels.size() * sizeof(T));
    std::memcpy(v.voxels.data(), voxels.data(), v.voxels.size());
    v.origin = "columns";
    volume::finish_volume(v);
    return v;
}

// Looking straight down, one pixel per column, through its centre.
scene::Camera from_above() {
    scene::Camera c;
    c.eye = {0.0, 0.0, 100.0};
    c.target = {0.0, 0.0, 0.0};
    c.up = {0.0, 1.0, 0.0};
    c.projection = scene::Projection::orthographic;
    c.ortho_height = kColumns * kWidth;
    return c;
}

// The column pixel (px, py) looks down: x to the right, y up the image.
std::size_t column_of(std::uint32_t px, std::uint32_t py) { return px + kColumns * (kColumns - 1 - py); }

scene::TransferFunction white() {
    scene::TransferFunction tf;
    tf.points = {{-40000.0, glm::dvec3(1.0), 1.0}, {70000.0, glm::dvec3(1.0), 1.0}};
    return tf;
}

class ExactValues : public GpuTest {
protected:
    // Every isovalue in `isovalues` finds exactly the columns at or above it.
    template <typename T>
    void expect_isosurfaces_at_their_values(const volume::Volume& v, const std::vector<T>& values,
                                            const std::vector<double>& isovalues) {
        scene::RenderSettings s;
        s.mode = scene::Mode::iso;
        s.width = s.height = kColumns;
        s.shading = scene::Shading::none;
        s.isosurfaces = {{isovalues.front(), glm::dvec3(1.0), 1.0}};
        render::Renderer renderer(context(), v, white(), s, scene::Projection::orthographic);
        for (const double isovalue : isovalues) {
            s.isosurfaces[0].value = isovalue;
            renderer.update(s);
            const Frame f = renderer.render(from_above());
            int wrong = 0;
            for (std::uint32_t py = 0; py < kColumns; ++py)
                for (std::uint32_t px = 0; px < kColumns; ++px) {
                    const double value = double(values[column_of(px, py)]);
                    const bool hit = f.at(px, py).a > 0.0f;
                    if (hit != (value >= isovalue)) {
                        if (++wrong <= 3)
                            ADD_FAILURE() << "isovalue " << isovalue << ": the column of " << value
                                          << (hit ? " shows a surface" : " shows none");
                    }
                }
            EXPECT_EQ(wrong, 0) << "isovalue " << isovalue;
        }
    }

    // MIP's value AOV gives each column's value exactly.
    template <typename T>
    void expect_mip_values_exact(const volume::Volume& v, const std::vector<T>& values) {
        scene::RenderSettings s;
        s.mode = scene::Mode::mip;
        s.width = s.height = kColumns;
        s.aovs.value = true;
        const Frame f = render(v, white(), s, from_above());
        const auto& got = f.aovs.at("value");
        for (std::uint32_t py = 0; py < kColumns; ++py)
            for (std::uint32_t px = 0; px < kColumns; ++px)
                EXPECT_EQ(got[std::size_t(py) * kColumns + px], float(values[column_of(px, py)]))
                    << "column " << column_of(px, py);
    }
};

TEST_F(ExactValues, EveryUint8Value) {
    std::vector<std::uint8_t> values(256);
    for (int i = 0; i < 256; ++i) values[std::size_t(i)] = std::uint8_t(i);
    const volume::Volume v = columns(VoxelType::uint8, values, std::uint8_t{0});
    std::vector<double> isovalues;
    for (int i = 1; i < 256; ++i) isovalues.push_back(i);
    expect_isosurfaces_at_their_values(v, values, isovalues);
    expect_mip_values_exact(v, values);
}

TEST_F(ExactValues, Uint16AndInt16Sweeps) {
    // The ends of each range, powers of two and their neighbours, and values spread between.
    std::vector<std::uint16_t> u16(256);
    std::vector<std::int16_t> i16(256);
    for (int i = 0; i < 256; ++i) {
        u16[std::size_t(i)] = std::uint16_t(i < 17 ? (1u << (i % 16)) - (i == 16 ? 1u : 0u) : 257u * unsigned(i));
        i16[std::size_t(i)] = std::int16_t(i < 16 ? (1 << i) - 1 : i < 32 ? -(1 << (i - 16)) : 257 * i - 32768);
    }
    u16[255] = 65535;
    i16[254] = 32767;
    i16[255] = -32768;
    const volume::Volume vu = columns(VoxelType::uint16, u16, std::uint16_t{0});
    const volume::Volume vi = columns(VoxelType::int16, i16, std::int16_t{-32768});
    expect_mip_values_exact(vu, u16);
    expect_mip_values_exact(vi, i16);
    std::vector<double> iso_u, iso_i;
    for (int i = 0; i < 256; i += 5) {
        if (u16[std::size_t(i)] > 0) iso_u.push_back(u16[std::size_t(i)]);
        if (i16[std::size_t(i)] > -32768) iso_i.push_back(i16[std::size_t(i)]);
    }
    expect_isosurfaces_at_their_values(vu, u16, iso_u);
    expect_isosurfaces_at_their_values(vi, i16, iso_i);
}

}  // namespace

namespace {

volume::Volume constant_uint8(std::uint8_t value) {
    return columns(VoxelType::uint8, std::vector<std::uint8_t>(256, value), value);
}

TEST_F(ExactValues, ATransferFunctionStepAtTheDataValueShowsItsUpperSideInEveryMode) {
    // [[64, 0,0,0,0], [64, 1,0,0,1]]: right-continuous, so a voxel of exactly 64 is opaque red.
    scene::TransferFunction step;
    step.points = {{64.0, glm::dvec3(0.0), 0.0}, {64.0, glm::dvec3(1.0, 0.0, 0.0), 1.0}};
    const volume::Volume v = constant_uint8(64);
    for (const scene::Mode mode : {scene::Mode::dvr, scene::Mode::mip, scene::Mode::minip, scene::Mode::average}) {
        SCOPED_TRACE(scene::to_string(mode));
        scene::RenderSettings s;
        s.mode = mode;
        s.width = s.height = kColumns;
        const Frame f = render(v, step, s, from_above());
        const glm::vec4 centre = f.at(kColumns / 2, kColumns / 2);
        EXPECT_GT(centre.r, 0.5f);
        EXPECT_GT(centre.a, 0.5f);
        EXPECT_EQ(centre.g, 0.0f);
    }
}

TEST_F(ExactValues, AValueRangeStartingAtTheDataValueCountsIt) {
    scene::TransferFunction ramp;
    ramp.points = {{0.0, glm::dvec3(0.0), 0.0}, {255.0, glm::dvec3(1.0), 1.0}};
    scene::RenderSettings s;
    s.mode = scene::Mode::average;
    s.width = s.height = kColumns;
    s.value_range = glm::dvec2(64.0, 255.0);
    s.aovs.value = true;
    const Frame f = render(constant_uint8(64), ramp, s, from_above());
    for (const glm::vec4& p : f.rgba)
        for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(p[c]));
    EXPECT_EQ(f.aovs.at("value")[std::size_t(kColumns / 2) * kColumns + kColumns / 2], 64.0f)
        << "the mean of a chord of 64s, all inside [64, 255], is 64";
}

}  // namespace
