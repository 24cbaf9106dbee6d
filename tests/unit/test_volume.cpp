// The volume room: raw and NIfTI loaders against files written here, the shared size / finiteness
// checks, and the procedural volumes at points whose values are known in closed form.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "core/error.h"
#include "volume/registry.h"
#include "volume/statistics.h"
#include "volume/volume.h"

namespace fs = std::filesystem;
using volcast::Endian;
using volcast::InputError;
using volcast::VolumeOptions;
using volcast::VoxelType;
using namespace volcast::volume;

namespace {

using Bytes = std::vector<std::byte>;

// Runs `f` and returns the InputError message it throws; fails the test if it does not throw one.
template <class F>
std::string input_error(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
        return {};
    }
    ADD_FAILURE() << "expected InputError, nothing was thrown";
    return {};
}

#define EXPECT_CONTAINS(text, part)                            \
    EXPECT_NE(std::string(text).find(part), std::string::npos) \
        << "message: " << (text) << "\nexpected to contain: " << (part)

template <class T>
void append(Bytes& out, T value, Endian endian) {
    std::byte b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    const Endian host = std::endian::native == std::endian::little ? Endian::little : Endian::big;
    if (endian != host) std::reverse(b, b + sizeof(T));
    out.insert(out.end(), b, b + sizeof(T));
}

template <class T>
Bytes encode(const std::vector<T>& values, Endian endian) {
    Bytes out;
    for (T v : values) append(out, v, endian);
    return out;
}

class VolumeFiles : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() / ("volcast_test_volume_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    fs::path write(const std::string& name, const Bytes& bytes) const {
        const fs::path path = dir_ / name;
        std::ofstream out(path, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        EXPECT_TRUE(out.good()) << "cannot write test file " << path;
        return path;
    }

    fs::path write_gz(const std::string& name, const Bytes& bytes) const {
        const fs::path path = dir_ / name;
        gzFile f = gzopen(path.string().c_str(), "wb");
        EXPECT_NE(f, nullptr);
        const auto n = static_cast<unsigned>(bytes.size());
        EXPECT_EQ(gzwrite(f, bytes.data(), n), static_cast<int>(n));
        EXPECT_EQ(gzclose(f), Z_OK);
        return path;
    }

    fs::path dir_;
};

// ---------------------------------------------------------------------------------------------------
// Shared checks

TEST(CheckedVoxelCount, AcceptsPositiveDims) {
    EXPECT_EQ(checked_voxel_count({3, 4, 5}, 2, "t"), 60u);
    EXPECT_EQ(checked_voxel_count({1, 1, 1}, 8, "t"), 1u);
}

TEST(CheckedVoxelCount, RejectsZeroNegativeOverflowingAndHugeDims) {
    std::string m = input_error([] { checked_voxel_count({0, 10, 10}, 1, "vol.raw"); });
    EXPECT_CONTAINS(m, "vol.raw");
    EXPECT_CONTAINS(m, "0x10x10");
    m = input_error([] { checked_voxel_count({10, -3, 10}, 1, "vol.raw"); });
    EXPECT_CONTAINS(m, "10x-3x10");
    m = input_error([] { checked_voxel_count({std::int64_t{1} << 40, std::int64_t{1} << 40, 2}, 1, "v"); });
    EXPECT_CONTAINS(m, "1099511627776x1099511627776x2");
    EXPECT_CONTAINS(m, "overflow");
    // The count fits in 64 bits, the byte count does not.
    m = input_error([] { checked_voxel_count({std::int64_t{1} << 31, std::int64_t{1} << 31, 4}, 8, "v"); });
    EXPECT_CONTAINS(m, "overflow");
    // Fits in 64 bits but is past the cap: the message gives the need and the limit.
    m = input_error([] { checked_voxel_count({4096, 4096, 1024}, 2, "v"); });
    EXPECT_CONTAINS(m, std::to_string(std::uint64_t{4096} * 4096 * 1024 * 2));
    EXPECT_CONTAINS(m, std::to_string(max_volume_bytes));
}

TEST(ByteOrder, SwapsWholeElementsOnlyWhenOrdersDiffer) {
    const Endian host = std::endian::native == std::endian::little ? Endian::little : Endian::big;
    const Endian other = host == Endian::little ? Endian::big : Endian::little;
    Bytes b{std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4}};
    to_host_byte_order(b, 2, host);
    EXPECT_EQ(b, (Bytes{std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4}}));
    to_host_byte_order(b, 2, other);
    EXPECT_EQ(b, (Bytes{std::byte{2}, std::byte{1}, std::byte{4}, std::byte{3}}));
    to_host_byte_order(b, 4, other);
    EXPECT_EQ(b, (Bytes{std::byte{3}, std::byte{4}, std::byte{1}, std::byte{2}}));
}

// ---------------------------------------------------------------------------------------------------
// Raw

// The ends of a test volume of type T, to catch a swap that misses a high byte: the type's own limits
// for integers; for floats, numbers with busy mantissas inside what volcast accepts (|values| and
// max - min <= max_abs_value), since the float32 and float64 limits overflow the float32 renderer.
template <class T>
T sample_lowest() {
    if constexpr (std::is_floating_point_v<T>) return static_cast<T>(-1.2345678901234567e29);
    return std::numeric_limits<T>::lowest();
}
template <class T>
T sample_highest() {
    if constexpr (std::is_floating_point_v<T>) return static_cast<T>(4.5678901234567891e29);
    return std::numeric_limits<T>::max();
}

template <class T>
std::vector<T> sample_values(std::size_t n) {
    // The ends and a spread in between.
    std::vector<T> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<T>((i * 37) % 100);
    v[1] = sample_lowest<T>();
    v[2] = sample_highest<T>();
    if constexpr (std::is_floating_point_v<T>) v[3] = static_cast<T>(-0.15625);
    return v;
}

class RawLoader : public VolumeFiles {
protected:
    template <class T>
    void round_trip(VoxelType type, Endian endian) {
        SCOPED_TRACE(std::string(volcast::to_string(type)) + (endian == Endian::big ? " big" : " little"));
        const std::array<std::int64_t, 3> dims{3, 4, 5};
        const std::vector<T> values = sample_values<T>(60);
        Bytes file;
        for (T v : values) append(file, v, endian);
        const fs::path path = write("rt.raw", file);
        RawLayout layout;
        layout.dims = dims;
        layout.type = type;
        layout.endian = endian;
        layout.spacing = {0.5, 1.0, 2.0};
        const Volume vol = load_raw(path, layout);
        EXPECT_EQ(vol.dims, dims);
        EXPECT_EQ(vol.type, type);
        EXPECT_EQ(vol.spacing, glm::dvec3(0.5, 1.0, 2.0));
        EXPECT_EQ(vol.scale, 1.0);
        EXPECT_EQ(vol.offset, 0.0);
        EXPECT_EQ(vol.origin, path.string());
        ASSERT_EQ(vol.voxel_count(), 60u);
        ASSERT_EQ(vol.voxels.size(), 60 * sizeof(T));
        for (std::size_t i = 0; i < values.size(); ++i) {
            ASSERT_EQ(vol.stored(i), static_cast<double>(values[i])) << "voxel " << i;
        }
        EXPECT_EQ(vol.value(2, 3, 4), static_cast<double>(values[2 + 3 * (3 + 4 * 4)]));  // x fastest
        EXPECT_EQ(vol.min_value, static_cast<double>(sample_lowest<T>()));
        EXPECT_EQ(vol.max_value, static_cast<double>(sample_highest<T>()));
    }
};

TEST_F(RawLoader, RoundTripsEveryTypeInBothByteOrders) {
    for (Endian e : {Endian::little, Endian::big}) {
        round_trip<std::uint8_t>(VoxelType::uint8, e);
        round_trip<std::int8_t>(VoxelType::int8, e);
        round_trip<std::uint16_t>(VoxelType::uint16, e);
        round_trip<std::int16_t>(VoxelType::int16, e);
        round_trip<std::uint32_t>(VoxelType::uint32, e);
        round_trip<std::int32_t>(VoxelType::int32, e);
        round_trip<float>(VoxelType::float32, e);
        round_trip<double>(VoxelType::float64, e);
    }
}

TEST_F(RawLoader, SkipsTheHeaderOffset) {
    Bytes file(17, std::byte{0xEE});  // a header of junk that must not be read as voxels
    for (std::int16_t v : {-7, 3, 1000, -32000, 5, 6, 7, 8}) append(file, v, Endian::big);
    RawLayout layout{{2, 2, 2}, VoxelType::int16, Endian::big, 17, {1, 1, 1}};
    const Volume vol = load_raw(write("off.raw", file), layout);
    EXPECT_EQ(vol.stored(0), -7);
    EXPECT_EQ(vol.stored(3), -32000);
    EXPECT_EQ(vol.value(1, 1, 1), 8);
    EXPECT_EQ(vol.min_value, -32000);
    EXPECT_EQ(vol.max_value, 1000);
}

TEST_F(RawLoader, SizeMismatchStatesBothNumbers) {
    const fs::path path = write("head.raw", Bytes(1000));
    RawLayout layout{{10, 10, 10}, VoxelType::uint16, Endian::little, 0, {1, 1, 1}};
    std::string m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, path.string() +
                           ": file is 1000 bytes, but dims 10x10x10 of uint16 at offset 0 need "
                           "2000 bytes");
    // One byte too many is as wrong as too few.
    layout.type = VoxelType::uint8;
    layout.offset = 0;
    layout.dims = {10, 10, 9};
    m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, "1000 bytes");
    EXPECT_CONTAINS(m, "900 bytes");
    layout.dims = {10, 10, 9};
    layout.offset = 100;
    EXPECT_NO_THROW(load_raw(path, layout));
}

TEST_F(RawLoader, RejectsBadDimsBeforeAllocating) {
    const fs::path path = write("small.raw", Bytes(8));
    RawLayout layout{{0, 2, 2}, VoxelType::uint8, Endian::little, 0, {1, 1, 1}};
    std::string m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, path.string());
    EXPECT_CONTAINS(m, "0x2x2");
    layout.dims = {2, -2, 2};
    m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, "2x-2x2");
    layout.dims = {std::int64_t{1} << 40, std::int64_t{1} << 40, 2};
    m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, "overflow");
    // 8 GiB is under the cap: had the loader allocated before checking the size this would be slow or
    // fail for memory; it must be a size mismatch instead.
    layout.dims = {2048, 2048, 1024};
    layout.type = VoxelType::uint16;
    m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, "file is 8 bytes");
    EXPECT_CONTAINS(m, std::to_string(std::uint64_t{2048} * 2048 * 1024 * 2) + " bytes");
}

TEST_F(RawLoader, RejectsNonFiniteVoxelsNamingCountAndFirstIndex) {
    std::vector<float> values(4 * 3 * 2, 1.0f);
    values[1 + 4 * 2] = std::numeric_limits<float>::quiet_NaN();  // (1, 2, 0), linear 9
    values[20] = std::numeric_limits<float>::infinity();
    Bytes file;
    for (float v : values) append(file, v, Endian::little);
    RawLayout layout{{4, 3, 2}, VoxelType::float32, Endian::little, 0, {1, 1, 1}};
    const fs::path path = write("nan.raw", file);
    const std::string m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, path.string());
    EXPECT_CONTAINS(m, "2 of 24 voxels");
    EXPECT_CONTAINS(m, "(1, 2, 0)");
    EXPECT_CONTAINS(m, "linear index 9");

    Bytes file64;
    for (int i = 0; i < 8; ++i) append(file64, i == 7 ? -HUGE_VAL : 1.0, Endian::big);
    layout = {{2, 2, 2}, VoxelType::float64, Endian::big, 0, {1, 1, 1}};
    const std::string m64 = input_error([&] { load_raw(write("inf.raw", file64), layout); });
    EXPECT_CONTAINS(m64, "1 of 8 voxels");
    EXPECT_CONTAINS(m64, "(1, 1, 1), linear index 7");
}

TEST_F(RawLoader, MissingFileNamesFileAndReason) {
    const fs::path path = dir_ / "absent.raw";
    RawLayout layout{{2, 2, 2}, VoxelType::uint8, Endian::little, 0, {1, 1, 1}};
    const std::string m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, path.string());
    EXPECT_CONTAINS(m, "No such file or directory");
    const std::string d = input_error([&] { load_raw(dir_, layout); });
    EXPECT_CONTAINS(d, "directory");
}

TEST_F(RawLoader, RejectsNonPositiveSpacing) {
    const fs::path path = write("sp.raw", Bytes(8));
    RawLayout layout{{2, 2, 2}, VoxelType::uint8, Endian::little, 0, {1, 0, 1}};
    EXPECT_CONTAINS(input_error([&] { load_raw(path, layout); }), "spacing along y");
}

// float32 keeps ~7 digits and ends near 1e38 and 1e-38: a box of 1e-12 voxels, or of 1e12, is lost to
// rounding on the GPU, so spacing must lie in [1e-9, 1e9] and the message names the value.
TEST_F(RawLoader, RejectsSpacingTheFloat32RendererCannotHold) {
    const fs::path path = write("sp.raw", Bytes(8));
    RawLayout layout{{2, 2, 2}, VoxelType::uint8, Endian::little, 0, {1, 1e-12, 1}};
    std::string m = input_error([&] { load_raw(path, layout); });
    EXPECT_CONTAINS(m, path.string() + ": spacing along y is 1e-12");
    EXPECT_CONTAINS(m, "from 1e-09 to 1e+09");
    layout.spacing = {1e10, 1, 1};
    EXPECT_CONTAINS(input_error([&] { load_raw(path, layout); }), "spacing along x is 1e+10");
    layout.spacing = {1, 1, std::numeric_limits<double>::quiet_NaN()};
    EXPECT_CONTAINS(input_error([&] { load_raw(path, layout); }), "spacing along z is nan");
    layout.spacing = {1e-9, 1e9, 1};  // the ends are fine
    EXPECT_EQ(load_raw(path, layout).spacing, glm::dvec3(1e-9, 1e9, 1));
}

// Values are classified in float32 on the GPU: ends or a range past 1e30 would overflow there and
// render an empty image, so they fail at load with the span in the message.
TEST_F(RawLoader, RejectsValuesTheFloat32RendererCannotHold) {
    RawLayout layout{{2, 2, 1}, VoxelType::float32, Endian::little, 0, {1, 1, 1}};
    const fs::path f32 = write("f32.raw", encode(std::vector<float>{0, -3e38f, 3e38f, 1}, Endian::little));
    std::string m = input_error([&] { load_raw(f32, layout); });
    EXPECT_CONTAINS(m, f32.string() + ": values span -3e+38 .. 3e+38");
    EXPECT_CONTAINS(m, "float32");
    EXPECT_CONTAINS(m, "1e+30");

    layout.type = VoxelType::float64;
    const fs::path f64 = write("f64.raw", encode(std::vector<double>{1e300, 0, -1e300, 2}, Endian::little));
    EXPECT_CONTAINS(input_error([&] { load_raw(f64, layout); }), "values span -1e+300 .. 1e+300");
    // Each end within 1e30, but not their range.
    const fs::path wide = write("wide.raw", encode(std::vector<double>{6e29, 0, -6e29, 2}, Endian::little));
    EXPECT_CONTAINS(input_error([&] { load_raw(wide, layout); }), "values span -6e+29 .. 6e+29");
    // float32(1e30) is 1.0000000150e30: the limit as float32 data states it, so it passes; a double just
    // past it is refused, printed with the digits that show it is past.
    layout.type = VoxelType::float32;
    const fs::path at_limit = write("limit32.raw", encode(std::vector<float>{1e30f, 0, 0, 2}, Endian::little));
    EXPECT_NO_THROW(load_raw(at_limit, RawLayout{{4, 1, 1}, VoxelType::float32, Endian::little, 0, {1, 1, 1}}));
    layout.type = VoxelType::float64;
    const fs::path past = write("past.raw", encode(std::vector<double>{1.0000002e30, 0, 0, 0}, Endian::little));
    EXPECT_CONTAINS(input_error([&] { load_raw(past, layout); }), "values span 0 .. 1.0000002e+30");
    const fs::path fits = write("fits.raw", encode(std::vector<double>{5e29, 0, -5e29, 2}, Endian::little));
    const Volume vol = load_raw(fits, layout);
    EXPECT_EQ(vol.min_value, -5e29);
    EXPECT_EQ(vol.max_value, 5e29);
}

// ---------------------------------------------------------------------------------------------------
// NIfTI

struct NiftiSpec {
    std::array<std::int16_t, 8> dim{3, 2, 3, 4, 1, 1, 1, 1};
    std::int16_t datatype = 4;  // int16
    std::int16_t bitpix = 16;
    std::array<float, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
    float vox_offset = 352;
    float scl_slope = 0;
    float scl_inter = 0;
    std::int32_t sizeof_hdr = 348;
    std::array<char, 4> magic{'n', '+', '1', '\0'};
    Endian endian = Endian::little;
};

// A NIfTI-1 single file: the header at its nifti1.h offsets, zero padding up to vox_offset, then data
// (already in spec.endian byte order).
Bytes make_nifti(const NiftiSpec& spec, const Bytes& data) {
    Bytes h;
    append(h, spec.sizeof_hdr, spec.endian);
    h.resize(40);
    for (std::int16_t d : spec.dim) append(h, d, spec.endian);  // 40
    h.resize(70);
    append(h, spec.datatype, spec.endian);  // 70
    append(h, spec.bitpix, spec.endian);    // 72
    h.resize(76);
    for (float p : spec.pixdim) append(h, p, spec.endian);  // 76
    append(h, spec.vox_offset, spec.endian);                // 108
    append(h, spec.scl_slope, spec.endian);                 // 112
    append(h, spec.scl_inter, spec.endian);                 // 116
    h.resize(344);
    for (char c : spec.magic) h.push_back(static_cast<std::byte>(c));
    EXPECT_EQ(h.size(), 348u);
    h.resize(static_cast<std::size_t>(spec.vox_offset), std::byte{0});
    h.insert(h.end(), data.begin(), data.end());
    return h;
}

std::vector<std::int16_t> ramp16(std::size_t n) {
    std::vector<std::int16_t> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::int16_t>(static_cast<int>(i) * 10 - 50);
    return v;
}

class NiftiLoader : public VolumeFiles {};

TEST_F(NiftiLoader, ReadsScaledInt16WithAbsoluteSpacing) {
    NiftiSpec spec;
    spec.pixdim = {-1, -1.5f, 2.0f, 0.25f, 1, 1, 1, 1};  // negative pixdim: a flip in the affine only
    spec.scl_slope = 2.0f;
    spec.scl_inter = -3.0f;
    const auto values = ramp16(24);
    const fs::path path = write("scaled.nii", make_nifti(spec, encode(values, Endian::little)));
    const Volume vol = load_nifti(path);
    EXPECT_EQ(vol.dims, (std::array<std::int64_t, 3>{2, 3, 4}));
    EXPECT_EQ(vol.type, VoxelType::int16);
    EXPECT_EQ(vol.spacing, glm::dvec3(1.5, 2.0, 0.25));
    EXPECT_EQ(vol.scale, 2.0);
    EXPECT_EQ(vol.offset, -3.0);
    EXPECT_EQ(vol.stored(5), 0.0);
    EXPECT_EQ(vol.value(1, 2, 3), 2.0 * values[23] - 3.0);
    EXPECT_EQ(vol.min_value, 2.0 * -50 - 3.0);
    EXPECT_EQ(vol.max_value, 2.0 * 180 - 3.0);
    EXPECT_EQ(vol.origin, path.string());
}

TEST_F(NiftiLoader, NegativeSlopeReversesTheRange) {
    NiftiSpec spec;
    spec.scl_slope = -1.0f;
    spec.scl_inter = 0.5f;
    const Volume vol = load_nifti(write("neg.nii", make_nifti(spec, encode(ramp16(24), Endian::little))));
    EXPECT_EQ(vol.min_value, -180 + 0.5);
    EXPECT_EQ(vol.max_value, 50 + 0.5);
}

TEST_F(NiftiLoader, SlopeZeroOrNaNMeansNoScaling) {
    for (float slope : {0.0f, std::numeric_limits<float>::quiet_NaN()}) {
        NiftiSpec spec;
        spec.scl_slope = slope;
        spec.scl_inter = 100.0f;  // ignored along with the slope
        const Bytes file = make_nifti(spec, encode(ramp16(24), Endian::little));
        const Volume vol = load_nifti(write("unscaled.nii", file));
        EXPECT_EQ(vol.scale, 1.0);
        EXPECT_EQ(vol.offset, 0.0);
        EXPECT_EQ(vol.min_value, -50);
        EXPECT_EQ(vol.max_value, 180);
    }
}

TEST_F(NiftiLoader, GzipMatchesPlain) {
    NiftiSpec spec;
    spec.datatype = 16;  // float32
    spec.bitpix = 32;
    spec.vox_offset = 400;  // with room for an extension between header and data
    std::vector<float> values(24);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = 0.5f * static_cast<float>(i) - 2.0f;
    const Bytes file = make_nifti(spec, encode(values, Endian::little));
    const Volume plain = load_nifti(write("f.nii", file));
    const Volume gz = load_nifti(write_gz("f.nii.gz", file));
    EXPECT_EQ(gz.type, VoxelType::float32);
    EXPECT_EQ(gz.voxels, plain.voxels);
    EXPECT_EQ(gz.dims, plain.dims);
    EXPECT_EQ(gz.stored(7), 1.5);
    EXPECT_EQ(gz.min_value, -2.0);
    EXPECT_EQ(gz.max_value, 9.5);
}

TEST_F(NiftiLoader, ReadsBigEndianFiles) {
    NiftiSpec spec;
    spec.endian = Endian::big;
    spec.datatype = 512;  // uint16
    spec.pixdim = {1, 0.5f, 0.75f, 3.0f, 1, 1, 1, 1};
    spec.scl_slope = 0.5f;
    spec.scl_inter = 1.0f;
    std::vector<std::uint16_t> values(24);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint16_t>(1000 * i + 7);
    const Volume vol = load_nifti(write_gz("be.nii.gz", make_nifti(spec, encode(values, Endian::big))));
    EXPECT_EQ(vol.type, VoxelType::uint16);
    EXPECT_EQ(vol.spacing, glm::dvec3(0.5, 0.75, 3.0));
    EXPECT_EQ(vol.stored(23), 23007);
    EXPECT_EQ(vol.value(1, 0, 0), 0.5 * 1007 + 1.0);
    EXPECT_EQ(vol.max_value, 0.5 * 23007 + 1.0);
}

TEST_F(NiftiLoader, AcceptsTrailingUnitDims) {
    NiftiSpec spec;
    spec.dim = {5, 2, 3, 4, 1, 1, 7, 7};  // dim[6..7] are past dim[0] and mean nothing
    EXPECT_NO_THROW(load_nifti(write("5d.nii", make_nifti(spec, encode(ramp16(24), Endian::little)))));
}

TEST_F(NiftiLoader, RejectsBadMagic) {
    NiftiSpec spec;
    spec.magic = {'a', 'b', 'c', '\0'};
    const fs::path path = write("magic.nii", make_nifti(spec, encode(ramp16(24), Endian::little)));
    std::string m = input_error([&] { load_nifti(path); });
    EXPECT_CONTAINS(m, path.string() + ": byte 344");
    EXPECT_CONTAINS(m, "abc\\x00");
    // "ni1" is the header of a .hdr/.img pair: without its .img, the message names the file it needs.
    spec.magic = {'n', 'i', '1', '\0'};
    m = input_error([&] { load_nifti(write("pair.hdr", make_nifti(spec, {}))); });
    EXPECT_CONTAINS(m, "pair.img, which does not exist");
}

TEST_F(NiftiLoader, RejectsUnsupportedDatatypeNamingTheCode) {
    NiftiSpec spec;
    spec.datatype = 128;  // RGB24
    spec.bitpix = 24;
    const fs::path path = write("rgb.nii", make_nifti(spec, Bytes(72)));
    std::string m = input_error([&] { load_nifti(path); });
    EXPECT_CONTAINS(m, path.string() + ": byte 70: datatype 128 (RGB24)");
    spec.datatype = 32;
    m = input_error([&] { load_nifti(write("c.nii", make_nifti(spec, Bytes(192)))); });
    EXPECT_CONTAINS(m, "datatype 32 (complex64)");
}

TEST_F(NiftiLoader, RejectsTruncatedDataWithBothByteCounts) {
    NiftiSpec spec;
    Bytes file = make_nifti(spec, encode(ramp16(24), Endian::little));  // 352 + 48 = 400 bytes
    file.resize(390);
    std::string m = input_error([&] { load_nifti(write("short.nii", file)); });
    EXPECT_CONTAINS(m, "file is 390 bytes");
    EXPECT_CONTAINS(m, "need 400 bytes");
    EXPECT_CONTAINS(m, "2x3x4 of int16");
    m = input_error([&] { load_nifti(write_gz("short.nii.gz", file)); });
    EXPECT_CONTAINS(m, "decompresses to 390 bytes");
    EXPECT_CONTAINS(m, "need 400 bytes");

    // A .gz cut off mid-stream: still an InputError about this file, not a crash or garbage.
    std::vector<std::int16_t> noise(4000);
    for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<std::int16_t>((i * 7919) % 30011);
    spec.dim = {3, 10, 20, 20, 1, 1, 1, 1};
    const fs::path full = write_gz("cut.nii.gz", make_nifti(spec, encode(noise, Endian::little)));
    Bytes gz(fs::file_size(full));
    std::ifstream(full, std::ios::binary)
        .read(reinterpret_cast<char*>(gz.data()), static_cast<std::streamsize>(gz.size()));
    const Bytes gz_whole = gz;
    Bytes corrupt = gz;
    gz.resize(gz.size() / 2);
    const fs::path cut = write("cut.nii.gz", gz);
    m = input_error([&] { load_nifti(cut); });
    EXPECT_CONTAINS(m, cut.string());
    EXPECT_CONTAINS(m, "need 8352 bytes");
    // Flipped bits in the deflate stream: zlib's complaint reaches the message.
    for (std::size_t i = 20; i < 60; ++i) corrupt[i] ^= std::byte{0x5a};
    const fs::path bad = write("corrupt.nii.gz", corrupt);
    m = input_error([&] { load_nifti(bad); });
    EXPECT_CONTAINS(m, bad.string());
    // A wrong CRC (the trailer's first 4 bytes) inflates to the right length: only the checksum tells.
    corrupt = gz_whole;
    corrupt[corrupt.size() - 8] ^= std::byte{0xff};
    m = input_error([&] { load_nifti(write("crc.nii.gz", corrupt)); });
    EXPECT_CONTAINS(m, "incorrect data check");

    const std::string h = input_error([&] { load_nifti(write("tiny.nii", Bytes(100))); });
    EXPECT_CONTAINS(h, "file is 100 bytes, too short for the 348-byte NIfTI-1 header");
}

// The peak resident memory of this process so far (Linux reports it in KiB).
std::uint64_t peak_rss_bytes() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024;
}

// A header claiming 2048x2048x1024 uint8 (4 GiB) over 16 bytes of data: the plain file's size is
// checked before anything is allocated, and the .gz is read in chunks, so neither costs gigabytes.
// Allocating the claim up front zero-fills 4 GiB and raises the peak RSS by as much (or fails with
// std::bad_alloc where the memory is not there); either way this test fails.
TEST_F(NiftiLoader, ALyingHeaderFailsWithoutAllocatingItsClaim) {
    NiftiSpec spec;
    spec.dim = {3, 2048, 2048, 1024, 1, 1, 1, 1};
    spec.datatype = 2;  // uint8
    spec.bitpix = 8;
    const Bytes file = make_nifti(spec, Bytes(16));
    ASSERT_EQ(file.size(), 368u);
    const std::string need = "need " + std::to_string(352 + (std::uint64_t{1} << 32)) + " bytes";
    const std::uint64_t peak_before = peak_rss_bytes();

    std::string m = input_error([&] { load_nifti(write("liar.nii", file)); });
    EXPECT_CONTAINS(m, "liar.nii: file is 368 bytes, but dims 2048x2048x1024 of uint8 at vox_offset 352");
    EXPECT_CONTAINS(m, need);
    m = input_error([&] { load_nifti(write_gz("liar.nii.gz", file)); });
    EXPECT_CONTAINS(m, "liar.nii.gz: file decompresses to 368 bytes");
    EXPECT_CONTAINS(m, need);

    EXPECT_LT(peak_rss_bytes() - peak_before, std::uint64_t{1} << 30)
        << "loading a 368-byte file that claims 4 GiB raised the peak RSS by gigabytes";
}

// NIfTI-1 puts extensions between the header and vox_offset and nothing after the voxels (nifti1.h,
// "HEADER EXTENSIONS"), so a byte too many is as wrong as one too few, as it is for raw files.
TEST_F(NiftiLoader, RejectsBytesAfterTheVoxels) {
    NiftiSpec spec;
    Bytes file = make_nifti(spec, encode(ramp16(24), Endian::little));  // 352 + 48 = 400 bytes
    file.push_back(std::byte{0});
    std::string m = input_error([&] { load_nifti(write("long.nii", file)); });
    EXPECT_CONTAINS(m, "long.nii: file is 401 bytes, but dims 2x3x4 of int16 at vox_offset 352 need 400");
    EXPECT_CONTAINS(m, "nothing after the voxels");
    file.resize(4000, std::byte{7});
    m = input_error([&] { load_nifti(write_gz("long.nii.gz", file)); });
    EXPECT_CONTAINS(m, "long.nii.gz: file decompresses to 4000 bytes");
    EXPECT_CONTAINS(m, "need 400 bytes");
    // Bytes between the header and vox_offset are extensions, and fine.
    spec.vox_offset = 480;
    EXPECT_NO_THROW(load_nifti(write_gz("ext.nii.gz", make_nifti(spec, encode(ramp16(24), Endian::little)))));
}

// float32 keeps ~7 digits and ends near 1e38 and 1e-38, so |pixdim| must lie in [1e-9, 1e9].
TEST_F(NiftiLoader, RejectsPixdimTheFloat32RendererCannotHold) {
    const Bytes data = encode(ramp16(24), Endian::little);
    const auto message = [&](std::array<float, 8> pixdim) {
        NiftiSpec spec;
        spec.pixdim = pixdim;
        return input_error([&] { load_nifti(write("sp.nii", make_nifti(spec, data))); });
    };
    std::string m = message({1, 1e-45f, 1, 1, 1, 1, 1, 1});  // a denormal: 1.4013e-45 as stored
    EXPECT_CONTAINS(m, "sp.nii: byte 80: pixdim[1] is 1.4013e-45");
    EXPECT_CONTAINS(m, "from 1e-09 to 1e+09");
    EXPECT_CONTAINS(message({1, 1, -1e-12f, 1, 1, 1, 1, 1}), "byte 84: pixdim[2] is -1e-12");
    EXPECT_CONTAINS(message({1, 1, 1, 1e10f, 1, 1, 1, 1}), "byte 88: pixdim[3] is 1e+10");
    EXPECT_CONTAINS(message({1, std::numeric_limits<float>::quiet_NaN(), 1, 1, 1, 1, 1, 1}),
                    "byte 80: pixdim[1] is nan");
    // The ends themselves, written as floats, are fine.
    NiftiSpec spec;
    spec.pixdim = {1, 1e-9f, -1e9f, 1, 1, 1, 1, 1};
    const Volume vol = load_nifti(write("ends.nii", make_nifti(spec, data)));
    EXPECT_EQ(vol.spacing, glm::dvec3(1e-9f, 1e9, 1));
}

// scl_slope can carry in-range stored numbers out of float32's reach, and a tiny slope can bring huge
// stored floats into range while their differences, which the renderer uploads, still overflow.
TEST_F(NiftiLoader, RejectsScaledValuesTheFloat32RendererCannotHold) {
    NiftiSpec spec;
    spec.scl_slope = 3e38f;
    std::string m =
        input_error([&] { load_nifti(write("slope.nii", make_nifti(spec, encode(ramp16(24), Endian::little)))); });
    EXPECT_CONTAINS(m, "slope.nii: values span -1.5e+40 .. 5.4e+40 (stored -50 .. 180 scaled by 3e+38");
    EXPECT_CONTAINS(m, "volcast renders in float32");

    spec.datatype = 64;  // float64
    spec.scl_slope = 1e-20f;
    std::vector<double> values(24, 0.0);
    values[5] = -5e39;
    values[9] = 5e39;
    m = input_error([&] { load_nifti(write("tiny.nii", make_nifti(spec, encode(values, Endian::little)))); });
    EXPECT_CONTAINS(m, "tiny.nii: stored values span -5e+39 .. 5e+39 (scaled to -5e+19 .. 5e+19)");
    EXPECT_CONTAINS(m, "float32");
}

// A gzip file of stored (uncompressed) deflate blocks, so its layout is exact: a 10-byte header,
// 5 bytes before each block of at most 65535 bytes, then CRC-32 and size (RFC 1952, RFC 1951 3.2.4).
Bytes stored_gzip(const Bytes& content, std::uint32_t crc_flip) {
    Bytes gz{std::byte{0x1f}, std::byte{0x8b}, std::byte{8}, std::byte{0}, std::byte{0},
             std::byte{0},    std::byte{0},    std::byte{0}, std::byte{0}, std::byte{0xff}};
    for (std::size_t at = 0; at < content.size(); at += 65535) {
        const auto len = static_cast<std::uint16_t>(std::min<std::size_t>(65535, content.size() - at));
        gz.push_back(std::byte{at + len == content.size() ? std::uint8_t{1} : std::uint8_t{0}});
        append(gz, len, Endian::little);
        append(gz, static_cast<std::uint16_t>(~len), Endian::little);
        gz.insert(gz.end(), content.begin() + static_cast<std::ptrdiff_t>(at),
                  content.begin() + static_cast<std::ptrdiff_t>(at + len));
    }
    const auto crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(content.data()), static_cast<uInt>(content.size())));
    append(gz, crc ^ crc_flip, Endian::little);
    append(gz, static_cast<std::uint32_t>(content.size()), Endian::little);
    return gz;
}

// zlib verifies the CRC only on reaching the trailer, and a read of 512 KiB or more inflates straight
// into the caller's buffer, stopping when it is full. Here the trailer starts exactly where the
// loader's 256 KiB input reads end (10 + 20 * 5 + 1310610 = 5 * 2^18) and the last 768 KiB are read
// directly, so the last voxel arrives before zlib has seen the checksum: only reading on to the end
// of the stream catches it.
TEST_F(NiftiLoader, ChecksTheGzipCrcEvenWhenTheDataEndsOnAReadBoundary) {
    NiftiSpec spec;
    spec.dim = {3, 100, 100, 131, 1, 1, 1, 1};
    spec.datatype = 2;      // uint8
    spec.vox_offset = 610;  // 610 + 1310000 = 1310610 bytes of content, in 20 stored blocks
    Bytes data(100 * 100 * 131);
    for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::byte>(i * 7 % 251);
    const Bytes content = make_nifti(spec, data);
    ASSERT_EQ(content.size(), 1310610u);
    const Bytes good = stored_gzip(content, 0);
    ASSERT_EQ(good.size() - 8, std::size_t{5} << 18);
    EXPECT_EQ(load_nifti(write("good.nii.gz", good)).voxels, data);
    const std::string m = input_error([&] { load_nifti(write("badcrc.nii.gz", stored_gzip(content, 1))); });
    EXPECT_CONTAINS(m, "badcrc.nii.gz");
    EXPECT_CONTAINS(m, "incorrect data check");
}

TEST_F(NiftiLoader, RejectsHeaderFieldsNamingTheirByteOffset) {
    const Bytes data = encode(ramp16(24), Endian::little);
    const auto message = [&](NiftiSpec spec) {
        return input_error([&] { load_nifti(write("bad.nii", make_nifti(spec, data))); });
    };
    NiftiSpec spec;
    spec.sizeof_hdr = 1234;
    EXPECT_CONTAINS(message(spec), "byte 0: sizeof_hdr is 1234");
    spec = {};
    spec.sizeof_hdr = 540;
    EXPECT_CONTAINS(message(spec), "NIfTI-2");
    spec = {};
    spec.dim = {2, 2, 3, 1, 1, 1, 1, 1};
    EXPECT_CONTAINS(message(spec), "byte 40: dim[0] is 2");
    spec = {};
    spec.dim = {4, 2, 3, 4, 2, 1, 1, 1};
    EXPECT_CONTAINS(message(spec), "a 4-D NIfTI of 2 volumes (dim[4]); \"index\" picks the one to render");
    spec.dim = {5, 2, 3, 4, 1, 2, 1, 1};
    EXPECT_CONTAINS(message(spec), "byte 50: dim[5] is 2");
    spec.dim = {4, 2, 3, 4, 0, 1, 1, 1};
    EXPECT_CONTAINS(message(spec), "byte 48: dim[4] is 0");
    spec = {};
    spec.dim = {3, 2, 0, 4, 1, 1, 1, 1};
    const std::string zero = message(spec);
    EXPECT_CONTAINS(zero, "byte 42");
    EXPECT_CONTAINS(zero, "2x0x4");
    spec = {};
    spec.pixdim = {1, 1, 0, 1, 1, 1, 1, 1};
    EXPECT_CONTAINS(message(spec), "byte 84: pixdim[2] is 0");
    spec = {};
    spec.pixdim = {1, 1, 1, std::numeric_limits<float>::infinity(), 1, 1, 1, 1};
    EXPECT_CONTAINS(message(spec), "byte 88: pixdim[3]");
    spec = {};
    spec.vox_offset = 348;
    EXPECT_CONTAINS(message(spec), "byte 108: vox_offset is 348");
    spec = {};
    spec.scl_slope = 2;
    spec.scl_inter = std::numeric_limits<float>::quiet_NaN();
    EXPECT_CONTAINS(message(spec), "byte 116: scl_inter");
}

TEST_F(NiftiLoader, RejectsNonFiniteVoxels) {
    NiftiSpec spec;
    spec.datatype = 64;  // float64
    std::vector<double> values(24, 0.0);
    values[13] = std::numeric_limits<double>::quiet_NaN();  // (1, 0, 2)
    const std::string m =
        input_error([&] { load_nifti(write("nan.nii", make_nifti(spec, encode(values, Endian::little)))); });
    EXPECT_CONTAINS(m, "1 of 24 voxels");
    EXPECT_CONTAINS(m, "(1, 0, 2), linear index 13");
}

TEST_F(NiftiLoader, MissingFileNamesFileAndReason) {
    const fs::path path = dir_ / "absent.nii.gz";
    const std::string m = input_error([&] { load_nifti(path); });
    EXPECT_CONTAINS(m, path.string());
    EXPECT_CONTAINS(m, "No such file or directory");
}

TEST(NanCells, AVoxelMarksTheEightCellsItIsACornerOf) {
    // 4x3x2 float32, NaN at (0, 0, 0) and (3, 2, 1): the cells around each (the margin cells included) are
    // marked, the voxels take the lowest value, and the rest stays.
    Volume v;
    v.dims = {4, 3, 2};
    v.type = VoxelType::float32;
    std::vector<float> values(24);
    for (std::size_t n = 0; n < values.size(); ++n) values[n] = float(n) + 5.0f;
    values[0] = values[23] = std::numeric_limits<float>::quiet_NaN();
    v.voxels.resize(values.size() * sizeof(float));
    std::memcpy(v.voxels.data(), values.data(), v.voxels.size());
    finish_volume(v, std::numeric_limits<double>::quiet_NaN());
    EXPECT_EQ(v.min_value, 6.0);
    EXPECT_EQ(v.max_value, 27.0);
    mark_nan_cells(v);
    ASSERT_TRUE(v.nan_cells.has_value());
    EXPECT_EQ(v.nan_cells->nan_voxels, 2u);
    EXPECT_EQ(v.nan_cells->grid, (std::array<std::int64_t, 3>{5, 4, 3}));
    std::size_t marked = 0;
    for (std::int64_t z = -1; z < 2; ++z)
        for (std::int64_t y = -1; y < 3; ++y)
            for (std::int64_t x = -1; x < 4; ++x) {
                const bool near_first = x <= 0 && y <= 0 && z <= 0;
                const bool near_last = x >= 2 && y >= 1 && z >= 0;
                EXPECT_EQ(v.nan_cells->at(x, y, z), near_first || near_last) << x << " " << y << " " << z;
                marked += v.nan_cells->at(x, y, z) ? 1 : 0;
            }
    EXPECT_EQ(marked, 16u);
    EXPECT_EQ(v.value(0, 0, 0), 6.0);
    EXPECT_EQ(v.value(3, 2, 1), 6.0);
    EXPECT_EQ(v.value(1, 0, 0), 6.0);
    EXPECT_EQ(v.value(2, 0, 0), 7.0);

    // Without "transparent" NaN is still an error naming the ways out; a volume without NaN gets no cells.
    Volume plain = v;
    plain.nan_cells.reset();
    mark_nan_cells(plain);
    EXPECT_FALSE(plain.nan_cells.has_value());
    std::memcpy(v.voxels.data(), values.data(), v.voxels.size());
    try {
        finish_volume(v);
        ADD_FAILURE() << "NaN accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("\"transparent\" shows nothing"), std::string::npos) << e.what();
    }
}

TEST(NiftiTemplate, LoadsColinBrainCh2) {
    const fs::path path = "/usr/share/mricron/templates/ch2.nii.gz";
    if (!fs::exists(path)) GTEST_SKIP() << path << " is absent (Debian package mricron-data)";
    const Volume vol = load_nifti(path);
    EXPECT_EQ(vol.dims, (std::array<std::int64_t, 3>{181, 217, 181}));
    EXPECT_EQ(vol.type, VoxelType::uint8);
    EXPECT_EQ(vol.spacing, glm::dvec3(1.0, 1.0, 1.0));
    EXPECT_EQ(vol.scale, 1.0);
    EXPECT_EQ(vol.offset, 0.0);
    EXPECT_EQ(vol.voxels.size(), 181u * 217u * 181u);
    EXPECT_EQ(vol.min_value, 0.0);
    EXPECT_EQ(vol.max_value, 254.0);
}

// ---------------------------------------------------------------------------------------------------
// Procedural

TEST(Procedural, SphereIsSignedDistanceAtVoxelCentres) {
    // extent (10, 12, 10), so R = 0.4 * 10 = 4.
    const Volume vol = make_procedural(ProceduralKind::sphere, {10, 6, 20}, {1.0, 2.0, 0.5});
    EXPECT_EQ(vol.type, VoxelType::float32);
    EXPECT_EQ(vol.origin, "procedural:sphere 10x6x20");
    const auto centre = [&](int i, int j, int k) {
        return glm::dvec3(-5.0 + (i + 0.5) * 1.0, -6.0 + (j + 0.5) * 2.0, -5.0 + (k + 0.5) * 0.5);
    };
    for (auto [i, j, k] : {std::array<int, 3>{0, 0, 0}, {5, 3, 10}, {4, 2, 9}, {9, 5, 19}, {7, 1, 12}}) {
        const glm::dvec3 x = centre(i, j, k);
        EXPECT_NEAR(vol.value(i, j, k), 4.0 - std::sqrt(x.x * x.x + x.y * x.y + x.z * x.z), 1e-6)
            << i << "," << j << "," << k;
    }
    // The centre voxels are half a voxel off the origin: (0.5, 1, 0.25) from it.
    EXPECT_NEAR(vol.max_value, 4.0 - std::sqrt(0.25 + 1.0 + 0.0625), 1e-6);
}

TEST(Procedural, MarschnerLobbMatchesTheFormulaAndStaysInZeroOne) {
    const Volume vol = make_procedural(ProceduralKind::marschner_lobb, {41, 41, 41}, {0.1, 0.1, 0.1});
    EXPECT_EQ(vol.origin, "procedural:marschner_lobb 41x41x41");
    EXPECT_GE(vol.min_value, 0.0);
    EXPECT_LE(vol.max_value, 1.0);
    EXPECT_LT(vol.min_value, 0.05);  // the signal nearly spans its range on this grid
    EXPECT_GT(vol.max_value, 0.95);
    // Voxel 20 of 41 sits at n = 0: rho = (1 + 0.25 * (1 + cos(12 pi))) / 2.5 = 0.6.
    EXPECT_NEAR(vol.value(20, 20, 20), 0.6, 1e-6);
    // An off-centre point against the formula written out here.
    const auto n = [](int i) { return 2.0 * (-2.05 + (i + 0.5) * 0.1) / 4.1; };
    const double x = n(30), y = n(8), z = n(35), pi = std::numbers::pi;
    const double rho =
        (1 - std::sin(pi * z / 2) + 0.25 * (1 + std::cos(2 * pi * 6 * std::cos(pi * std::sqrt(x * x + y * y) / 2)))) /
        2.5;
    EXPECT_NEAR(vol.value(30, 8, 35), rho, 1e-6);
}

TEST(Procedural, BlobsArePositiveBoundedAndDeterministic) {
    const Volume a = make_procedural(ProceduralKind::blobs, {24, 20, 16}, {1, 1, 1});
    const Volume b = make_procedural(ProceduralKind::blobs, {24, 20, 16}, {1, 1, 1});
    EXPECT_EQ(a.origin, "procedural:blobs 24x20x16");
    EXPECT_EQ(a.voxels, b.voxels);
    EXPECT_GT(a.min_value, 0.0);
    EXPECT_LT(a.min_value, 0.05);  // the box corners are far from every blob
    EXPECT_GT(a.max_value, 0.5);   // at least one blob's peak is sampled near its weight
    EXPECT_LE(a.max_value, 6.0);   // the weights sum to 6
}

TEST(Procedural, RejectsBadDimsAndSpacing) {
    EXPECT_CONTAINS(input_error([] {
                        make_procedural(ProceduralKind::sphere, {0, 4, 4}, {1, 1, 1});
                    }),
                    "procedural:sphere 0x4x4");
    EXPECT_CONTAINS(input_error([] {
                        make_procedural(ProceduralKind::blobs, {4, 4, 4}, {1, -1, 1});
                    }),
                    "spacing along y");
    // Past what the float32 renderer can hold, naming the value.
    EXPECT_CONTAINS(input_error([] {
                        make_procedural(ProceduralKind::sphere, {4, 4, 4}, {1, 1, 1e-10});
                    }),
                    "procedural:sphere 4x4x4: spacing along z is 1e-10");
    EXPECT_CONTAINS(input_error([] {
                        make_procedural(ProceduralKind::sphere, {4, 4, 4}, {2e9, 1, 1});
                    }),
                    "spacing along x is 2e+09");
    EXPECT_NO_THROW(make_procedural(ProceduralKind::sphere, {4, 4, 4}, {1e-9, 1e9, 1}));
}

}  // namespace

// The registry recognises a file by its content first, then by a raw layout in the scene, then by its
// name; what it cannot place is "unsupported" with every format's reason.
class VolumeRegistry : public VolumeFiles {};

TEST_F(VolumeRegistry, ContentDecidesOverTheName) {
    const Bytes nifti = make_nifti(NiftiSpec{}, encode(ramp16(24), Endian::little));
    const Volume plain = load_file(write("brain.dat", nifti), {});
    EXPECT_EQ(plain.dims, (std::array<std::int64_t, 3>{2, 3, 4}));
    EXPECT_EQ(plain.type, VoxelType::int16);
    const Volume gz = load_file(write_gz("brain.bin", nifti), {});
    EXPECT_EQ(gz.voxels, plain.voxels) << "a gzip stream is inflated before sniffing";
    EXPECT_EQ(choose_format(write("looks.raw", nifti), {}).name, "NIfTI-1") << "magic beats the extension";
}

TEST_F(VolumeRegistry, ARawLayoutMakesAnyNameRaw) {
    const fs::path file = write("frame.exr", Bytes(8, std::byte{7}));
    VolumeOptions options;
    options.dims = {2, 2, 2};
    options.type = VoxelType::uint8;
    const Volume vol = load_file(file, options);
    EXPECT_EQ(vol.dims, (std::array<std::int64_t, 3>{2, 2, 2}));
    EXPECT_EQ(vol.max_value, 7.0);
    EXPECT_EQ(choose_format(dir_ / "absent.raw", {}).name, "raw") << "a .raw name is raw";
    EXPECT_EQ(choose_format(dir_, {}).name, "image stack") << "a folder is a stack of slices";
    EXPECT_EQ(choose_format(dir_ / "ct_%04d.png", {}).name, "image stack") << "a pattern names a stack";
    EXPECT_EQ(choose_format(dir_, options).name, "raw") << "a raw layout wins";
}

TEST_F(VolumeRegistry, UnknownContentIsUnsupportedWithEveryReason) {
    const std::string message = input_error([&] { load_file(write("head.mrc", Bytes(400, std::byte{'N'})), {}); });
    EXPECT_NE(message.find("head.mrc: unsupported volume format"), std::string::npos) << message;
    EXPECT_NE(message.find("not NIfTI-1: no NIfTI magic"), std::string::npos) << message;
    EXPECT_NE(message.find("not NRRD: no NRRD magic"), std::string::npos) << message;
    EXPECT_NE(message.find("not raw: the scene gives no \"dims\""), std::string::npos) << message;
    EXPECT_NE(
        message.find(
            "Supported: NIfTI-1 (.nii, .nii.gz), NIfTI-2 (.nii, .nii.gz), Analyze 7.5 (.hdr), NRRD (.nrrd, .nhdr), "
            "MetaImage (.mha, .mhd), OpenVDB (.vdb), DICOM (.dcm), raw (.raw), image stack (a folder of"),
        std::string::npos)
        << message;
    // A name that promises a format is that format's to judge: it says what is wrong inside.
    EXPECT_NE(input_error([&] {
                  load_file(write("head.nrrd", Bytes(400, std::byte{'N'})), {});
              }).find("head.nrrd: byte 0: not a NRRD file"),
              std::string::npos);
    EXPECT_EQ(message.find("a raw file needs its dims"), std::string::npos) << "not the raw loader's complaint";
    EXPECT_NE(input_error([&] { load_file(dir_ / "missing.mrc", {}); }).find("missing.mrc: volume file not found"),
              std::string::npos);
}

TEST_F(VolumeRegistry, SourcesRefuseOptionsTheyDoNotTakeNamingTheKey) {
    VolumeOptions options;
    options.spacing = glm::dvec3(1.0);
    const Bytes nifti = make_nifti(NiftiSpec{}, encode(ramp16(24), Endian::little));
    try {
        load_file(write("b.nii", nifti), options);
        FAIL() << "NIfTI takes its spacing from the header";
    } catch (const OptionError& e) {
        EXPECT_EQ(e.option, "spacing");
        EXPECT_EQ(e.kind, OptionError::Kind::refused);
    }
    options = {};
    options.type = VoxelType::uint8;
    try {
        generate("blobs", options);
        FAIL() << "a generator takes no voxel type";
    } catch (const OptionError& e) {
        EXPECT_EQ(e.option, "type");
    }
    options = {};
    options.dims = {4, 4, 4};
    EXPECT_EQ(generate("sphere", options).dims, (std::array<std::int64_t, 3>{4, 4, 4}));
    try {
        generate("marschner-lobb", options);
        FAIL();
    } catch (const OptionError& e) {
        EXPECT_EQ(e.kind, OptionError::Kind::invalid);
        EXPECT_NE(std::string(e.what()).find("did you mean \"marschner_lobb\"?"), std::string::npos) << e.what();
    }
}

// volcast info's figures, on a ramp whose answers are known.
TEST(ValueStatistics, PercentilesFractionAtMinimumAndHistogramOfARamp) {
    Volume v;
    v.dims = {10, 10, 1};
    v.type = VoxelType::uint8;
    v.voxels.resize(100);
    for (int i = 0; i < 100; ++i) v.voxels[std::size_t(i)] = std::byte(i);
    v.scale = 2.0;  // data values 2i + 1: the statistics are in data units
    v.offset = 1.0;
    finish_volume(v);
    const ValueStatistics s = value_statistics(v, 10);
    EXPECT_EQ(s.min, 1.0);
    EXPECT_EQ(s.max, 199.0);
    EXPECT_EQ(s.percentiles[0], 1.0);    // nearest rank: the 1st of 100
    EXPECT_EQ(s.percentiles[1], 99.0);   // the 50th: stored 49
    EXPECT_EQ(s.percentiles[2], 197.0);  // the 99th: stored 98
    EXPECT_DOUBLE_EQ(s.fraction_at_min, 0.01);
    ASSERT_EQ(s.histogram.size(), 10u);
    for (const std::uint64_t count : s.histogram) EXPECT_EQ(count, 10u);
}

TEST(ValueStatistics, AConstantVolumeIsOneBin) {
    Volume v;
    v.dims = {2, 2, 2};
    v.type = VoxelType::uint8;
    v.voxels.assign(8, std::byte{7});
    finish_volume(v);
    const ValueStatistics s = value_statistics(v, 32);
    ASSERT_EQ(s.histogram.size(), 1u);
    EXPECT_EQ(s.histogram[0], 8u);
    EXPECT_EQ(s.fraction_at_min, 1.0);
    EXPECT_EQ(s.percentiles[1], 7.0);
}

namespace volcast::volume {
namespace {

// A 2x3x4 uint8 volume whose voxel (i, j, k) holds i + 10 j + 100 k... as far as a byte goes: i + 3 j + 9 k.
Volume numbered() {
    Volume v;
    v.dims = {2, 3, 4};
    v.spacing = {1.0, 2.0, 3.0};
    v.type = VoxelType::uint8;
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 2; ++i) v.voxels.push_back(std::byte(i + 3 * j + 9 * k));
    return v;
}

TEST(Reorientation, AFlippedAndPermutedFrameIsBroughtToRasExactly) {
    Volume v = numbered();
    // Voxel i runs toward superior, j toward the left, k toward anterior: "SLA".
    v.frame = glm::dmat3(glm::dvec3(0, 0, 1), glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0));
    EXPECT_EQ(axis_codes(*v.frame), "SLA");
    const Reorientation done = reorient_to_frame(v);
    EXPECT_EQ(done.codes, "SLA");
    EXPECT_EQ(done.oblique_degrees, 0.0);
    EXPECT_FALSE(v.frame) << "in world axes now";
    // World x (R) is old j reversed, y (A) old k, z (S) old i.
    EXPECT_EQ(v.dims, (std::array<std::int64_t, 3>{3, 4, 2}));
    EXPECT_EQ(v.spacing, glm::dvec3(2.0, 3.0, 1.0));
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 3; ++x) {
                const int i = z, j = 2 - x, k = y;
                EXPECT_EQ(int(v.voxels[std::size_t(x + 3 * (y + 4 * z))]), i + 3 * j + 9 * k) << x << y << z;
            }
}

TEST(Reorientation, RasIsLeftAloneAndAnObliqueFrameSaysHowOblique) {
    Volume v = numbered();
    const auto before = v.voxels;
    v.frame = glm::dmat3(1.0);
    EXPECT_EQ(reorient_to_frame(v).codes, "RAS");
    EXPECT_EQ(v.voxels, before);
    const double t = 20.0 * std::numbers::pi / 180.0;  // 20 degrees about z
    v.frame = glm::dmat3(glm::dvec3(std::cos(t), std::sin(t), 0), glm::dvec3(-std::sin(t), std::cos(t), 0),
                         glm::dvec3(0, 0, 1));
    EXPECT_NEAR(describe_frame(*v.frame).oblique_degrees, 20.0, 1e-9);
    const glm::dmat3 frame = *v.frame;
    EXPECT_EQ(reorient_to_frame(v).codes, "RAS");
    EXPECT_EQ(v.voxels, before) << "the nearest axis-aligned frame is RAS itself";
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(v.rotation[c][r], frame[c][r], 1e-12) << "the box turns the rest";
    // Sheared (voxel j leaning 5% toward x): the rotation stays orthonormal, the shear is dropped.
    v.frame = glm::dmat3(glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(0.05, 1, 0)), glm::dvec3(0, 0, 1));
    reorient_to_frame(v);
    const glm::dmat3 should_be_identity = glm::transpose(v.rotation) * v.rotation;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(should_be_identity[c][r], c == r ? 1.0 : 0.0, 1e-12);
}

TEST(VolumeReduction, ARegionThenADownsampleMakeTheMeansOfTheKeptVoxels) {
    // int32 voxels v = i + 10 j + 100 k over 7x5x4, scaled by 0.5 (NIfTI-style): kept [1, 7) x [0, 5) x
    // [1, 4), then averaged in 2^3 blocks (partial at the far faces); the means of int32 stay float64.
    Volume v;
    v.dims = {7, 5, 4};
    v.type = VoxelType::int32;
    v.scale = 0.5;
    v.spacing = {1.0, 2.0, 3.0};
    v.origin = "ints";
    for (std::int32_t k = 0; k < 4; ++k)
        for (std::int32_t j = 0; j < 5; ++j)
            for (std::int32_t i = 0; i < 7; ++i) {
                const std::int32_t value = i + 10 * j + 100 * k;
                const auto* bytes = reinterpret_cast<const std::byte*>(&value);
                v.voxels.insert(v.voxels.end(), bytes, bytes + 4);
            }
    finish_volume(v);
    VolumeOptions options;
    options.region = VoxelRegion{{1, 0, 1}, {7, 5, 4}};
    options.downsample = 2;
    const VolumeShape shape = reduced_shape({v.dims, v.type}, options);
    EXPECT_EQ(shape.dims, (std::array<std::int64_t, 3>{3, 3, 2}));
    EXPECT_EQ(shape.type, VoxelType::float64);
    const Volume r = reduce_volume(v, options);
    EXPECT_EQ(r.dims, shape.dims);
    EXPECT_EQ(r.type, VoxelType::float64);
    EXPECT_EQ(r.spacing, glm::dvec3(2.0, 4.0, 6.0));
    EXPECT_EQ(r.origin, "ints (region [[1, 0, 1], [7, 5, 4]], downsample 2)");
    // Block (0, 0, 0): i in {1, 2}, j in {0, 1}, k in {1, 2}: mean 1.5 + 5 + 150; block (2, 2, 1): i in
    // {5, 6}, j = 4 alone, k = 3 alone: 5.5 + 40 + 300. Data values are half of these.
    EXPECT_DOUBLE_EQ(r.value(0, 0, 0), 0.5 * 156.5);
    EXPECT_DOUBLE_EQ(r.value(2, 2, 1), 0.5 * 345.5);
    EXPECT_DOUBLE_EQ(r.min_value, 0.5 * 156.5);
    EXPECT_DOUBLE_EQ(r.max_value, 0.5 * 345.5);
    // With a file's frame (LAS, voxel 0 at (10, 20, 30)), voxel 0 becomes block (0, 0, 0): the mean of the
    // kept voxels (1..2, 0..1, 1..2), at index (1.5, 0.5, 1.5): x runs toward -x, spacing 1, 2, 3.
    Volume framed = v;
    framed.frame = glm::dmat3(glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1));
    framed.frame_origin = glm::dvec3(10, 20, 30);
    const Volume placed = reduce_volume(framed, options);
    ASSERT_TRUE(placed.frame_origin);
    EXPECT_EQ(*placed.frame_origin, glm::dvec3(8.5, 21, 34.5));

    // A region alone keeps the voxels and their type; a region past the dims names the option.
    VolumeOptions crop;
    crop.region = VoxelRegion{{6, 4, 3}, {7, 5, 4}};
    const Volume corner = reduce_volume(v, crop);
    EXPECT_EQ(corner.type, VoxelType::int32);
    EXPECT_EQ(corner.voxel_count(), 1u);
    EXPECT_DOUBLE_EQ(corner.value(0, 0, 0), 0.5 * 346);
    crop.region->end[0] = 8;
    try {
        reduced_shape({v.dims, v.type}, crop);
        FAIL() << "a region past the dims was taken";
    } catch (const OptionError& e) {
        EXPECT_EQ(e.option, "region");
        EXPECT_NE(std::string(e.what()).find("reaches past the volume's dims 7x5x4"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace volcast::volume
