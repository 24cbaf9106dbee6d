#pragma once
// What every end-to-end test needs: the real binary run as a shell runs it, and a scratch folder per test.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <sys/wait.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace volcast::e2e {

namespace fs = std::filesystem;

// The binary under test: this build's, or the one VOLCAST_TEST_CLI names. The sanitizer pass
// (scripts/test.sh) runs these tests, built once without sanitizers, against its instrumented binary:
// what it checks is the program, and the harness (OpenVDB and GDCM writing the inputs, images compared)
// is the costliest part of the build to instrument.
inline const char* volcast_cli() {
    const char* named = std::getenv("VOLCAST_TEST_CLI");
    return named && *named ? named : VOLCAST_BUILT_CLI;
}

struct CliResult {
    int code = -1;
    std::string output;  // stdout and stderr together
};

// `env` is prefixed to the command line, e.g. "VK_ICD_FILENAMES=/nowhere.json".
inline CliResult run(const std::string& args, const std::string& env = "") {
    const std::string command =
        (env.empty() ? "" : "env " + env + " ") + std::string(volcast_cli()) + " " + args + " 2>&1";
    CliResult r;
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return r;
    std::array<char, 4096> buffer;
    while (std::fgets(buffer.data(), int(buffer.size()), pipe)) r.output += buffer.data();
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// The float RGBA pixels of a `width` x `height` frame, or none when it cannot be read.
inline std::vector<float> read_rgba(const fs::path& file, int width, int height) {
    std::vector<float> px(std::size_t(width) * std::size_t(height) * 4);
    auto in = OIIO::ImageInput::open(file.string());
    if (!in || !in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data())) px.clear();
    return px;
}

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() / ("volcast-e2e-" + std::string(info->name()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "out");
    }
    void TearDown() override { fs::remove_all(dir_); }

    fs::path write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name, std::ios::binary) << text;
        return dir_ / name;
    }
    template <typename T>
    fs::path write_raw(const std::string& name, const std::vector<T>& voxels) {
        std::ofstream f(dir_ / name, std::ios::binary);
        f.write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size() * sizeof(T)));
        return dir_ / name;
    }
    bool out_is_empty() const { return fs::is_empty(dir_ / "out"); }

    // Renders the scene `text` (written to s.json, its output out/f.exr as float) and gives its RGBA pixels,
    // `width` x `height` as the scene says, removing the frame again; empty, with the test failed, when the
    // render fails.
    std::vector<float> render_frame(const std::string& text, int width, int height) {
        const fs::path scene = write("s.json", text);
        const CliResult r = run("render -q " + scene.string());
        EXPECT_EQ(r.code, 0) << text << ": " << r.output;
        std::vector<float> px = read_rgba(dir_ / "out/f.exr", width, height);
        fs::remove(dir_ / "out/f.exr");
        return px;
    }
    // A scene of `volume` (a scene's "volume" object) must be refused as bad input (exit 2) with `problem`
    // in the message, and write nothing.
    void expect_volume_refused(const std::string& volume, const std::string& problem) {
        const fs::path scene = write("bad.json", R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "out/b.png"}})");
        const CliResult r = run("render -q " + scene.string());
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_NE(r.output.find(problem), std::string::npos) << "want '" << problem << "' in: " << r.output;
        EXPECT_TRUE(out_is_empty());
    }

    fs::path dir_;
};

// A NIfTI-1 single file of int16 voxels, x fastest, written by hand from the format's header layout.
// With `sform_x` set, the header states an sform (sform_code 1): diag(sform_x, spacing, spacing), so a
// negative sform_x says that voxel x runs toward the subject's left.
inline void write_nifti_int16(const fs::path& file, int nx, int ny, int nz, float spacing,
                              const std::vector<std::int16_t>& voxels, std::optional<float> sform_x = std::nullopt) {
    std::vector<char> bytes(352 + voxels.size() * 2, 0);
    auto put = [&](std::size_t at, auto value) { std::memcpy(bytes.data() + at, &value, sizeof value); };
    put(0, std::int32_t{348});
    const std::int16_t dims[8] = {3, std::int16_t(nx), std::int16_t(ny), std::int16_t(nz), 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(40 + 2 * std::size_t(i), dims[i]);
    put(70, std::int16_t{4});   // int16
    put(72, std::int16_t{16});  // bits per voxel
    const float pixdim[8] = {1, spacing, spacing, spacing, 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(76 + 4 * std::size_t(i), pixdim[i]);
    put(108, 352.0f);  // vox_offset
    put(112, 1.0f);    // scl_slope
    std::memcpy(bytes.data() + 344, "n+1", 4);
    if (sform_x) {
        put(254, std::int16_t{1});  // sform_code: scanner-anatomical
        const float rows[3][4] = {{*sform_x, 0, 0, 0}, {0, spacing, 0, 0}, {0, 0, spacing, 0}};
        for (std::size_t r = 0; r < 3; ++r)
            for (std::size_t c = 0; c < 4; ++c) put(280 + 16 * r + 4 * c, rows[r][c]);
    }
    std::memcpy(bytes.data() + 352, voxels.data(), voxels.size() * 2);
    std::ofstream(file, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// The same as NIfTI-2 (nifti2.h: 540-byte header, int64 dims and vox_offset, double reals, int32 form
// codes, magic at byte 4), `volumes` volumes of `voxels` each (dim[4]), each volume v holding voxels + 100 v.
inline void write_nifti2_int16(const fs::path& file, int nx, int ny, int nz, double spacing,
                               const std::vector<std::int16_t>& voxels, std::optional<double> sform_x = std::nullopt,
                               int volumes = 1) {
    std::vector<char> bytes(544 + voxels.size() * 2 * std::size_t(volumes), 0);
    auto put = [&](std::size_t at, auto value) { std::memcpy(bytes.data() + at, &value, sizeof value); };
    put(0, std::int32_t{540});
    std::memcpy(bytes.data() + 4, "n+2\0\r\n\032\n", 8);
    put(12, std::int16_t{4});   // datatype int16
    put(14, std::int16_t{16});  // bitpix
    const std::int64_t dims[8] = {volumes > 1 ? 4 : 3, nx, ny, nz, volumes, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(16 + 8 * std::size_t(i), dims[i]);
    const double pixdim[8] = {1, spacing, spacing, spacing, 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put(104 + 8 * std::size_t(i), pixdim[i]);
    put(168, std::int64_t{544});  // vox_offset
    put(176, 1.0);                // scl_slope
    if (sform_x) {
        put(348, std::int32_t{1});  // sform_code: scanner-anatomical
        const double rows[3][4] = {{*sform_x, 0, 0, 0}, {0, spacing, 0, 0}, {0, 0, spacing, 0}};
        for (std::size_t r = 0; r < 3; ++r)
            for (std::size_t c = 0; c < 4; ++c) put(400 + 32 * r + 8 * c, rows[r][c]);
    }
    for (int v = 0; v < volumes; ++v)
        for (std::size_t i = 0; i < voxels.size(); ++i)
            put(544 + 2 * (std::size_t(v) * voxels.size() + i), std::int16_t(voxels[i] + 100 * v));
    std::ofstream(file, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace volcast::e2e
