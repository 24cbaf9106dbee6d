// End-to-end: the one-line render (volcast render VOLUME), volcast scene, presets, named views, the
// warnings of a render that shows nothing, and the overrides' precedence, on the Colin27 head and on a
// CT-like phantom written here as NIfTI.
#include <OpenImageIO/imageio.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "e2e/cli_support.h"

namespace {

using volcast::e2e::Cli;
using volcast::e2e::CliResult;
using volcast::e2e::run;
using volcast::e2e::volcast_cli;
using volcast::e2e::write_nifti_int16;
namespace fs = std::filesystem;

const std::string kHead = "/usr/share/mricron/templates/ch2.nii.gz";
const std::string kSmall = " --set render.width=96 render.height=96 ";

struct Image {
    int width = 0, height = 0;
    std::vector<float> rgba;
    const float* at(int x, int y) const { return &rgba[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4]; }
};

Image read_rgba(const fs::path& file) {
    Image image;
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) return image;
    image.width = in->spec().width;
    image.height = in->spec().height;
    image.rgba.resize(std::size_t(image.width) * std::size_t(image.height) * 4);
    if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, image.rgba.data())) image.rgba.clear();
    return image;
}

bool is_background(const float* px) { return px[0] == 0 && px[1] == 0 && px[2] == 0 && px[3] == 1; }

// A 48^3 CT-like phantom in Hounsfield units, 4 mm voxels: air, a soft-tissue ellipsoid (40 HU), a bone
// shell inside it (700 HU) and two lungs (-750 HU), as a NIfTI-1 int16 file.
void write_ct_phantom(const fs::path& file) {
    constexpr int n = 48;
    std::vector<std::int16_t> voxels(std::size_t(n) * n * n);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const double x = (i + 0.5) / n * 2 - 1, y = (j + 0.5) / n * 2 - 1, z = (k + 0.5) / n * 2 - 1;
                const double r = std::sqrt(x * x / 0.8 + y * y / 0.6 + z * z / 0.9);
                std::int16_t hu = -1000;
                if (r < 0.95) hu = 40;
                if (r > 0.75 && r < 0.85) hu = 700;
                for (const double cx : {-0.3, 0.3})
                    if ((x - cx) * (x - cx) + y * y + z * z < 0.2 * 0.2) hu = -750;
                voxels[std::size_t(i) + std::size_t(n) * (std::size_t(j) + std::size_t(n) * std::size_t(k))] = hu;
            }
    write_nifti_int16(file, n, n, n, 4.0f, voxels);
}

// The number of pixels that are not the black background, and the span of their bounding box.
struct Coverage {
    std::size_t pixels = 0;
    int span_x = 0, span_y = 0;
    bool border_clear = true;
};
Coverage coverage(const Image& image) {
    Coverage c;
    int x0 = image.width, x1 = -1, y0 = image.height, y1 = -1;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            if (is_background(image.at(x, y))) continue;
            ++c.pixels;
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
            if (x == 0 || y == 0 || x == image.width - 1 || y == image.height - 1) c.border_clear = false;
        }
    c.span_x = x1 - x0 + 1, c.span_y = y1 - y0 + 1;
    return c;
}

bool bit_equal(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && !a.rgba.empty() &&
           std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

TEST_F(Cli, InfoFiguresMatchClosedFormsOnARamp) {
    // 10 x 10 x 10 voxels: value v = i + 10 j (0 .. 99, each 10 times, along z): a uniform distribution.
    std::vector<std::int16_t> voxels(1000);
    for (std::size_t n = 0; n < voxels.size(); ++n) voxels[n] = std::int16_t(n % 100);
    const fs::path file = dir_ / "ramp.nii";
    write_nifti_int16(file, 10, 10, 10, 2.5f, voxels);
    const CliResult r = run("info --json " + file.string());
    ASSERT_EQ(r.code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    EXPECT_EQ(j["dims"], nlohmann::json::array({10, 10, 10}));
    EXPECT_EQ(j["type"], "int16");
    EXPECT_EQ(j["spacing"], nlohmann::json::array({2.5, 2.5, 2.5}));
    EXPECT_EQ(j["min"], 0.0);
    EXPECT_EQ(j["max"], 99.0);
    EXPECT_EQ(j["fraction_at_min"], 0.01);
    // Nearest rank: the smallest value with at least p% of the voxels at or below it, p% of 1000 = 10p voxels.
    EXPECT_EQ(j["percentiles"]["1"], 0.0);
    EXPECT_EQ(j["percentiles"]["50"], 49.0);
    EXPECT_EQ(j["percentiles"]["99"], 98.0);
    std::uint64_t total = 0;
    for (const auto& count : j["histogram"]["counts"]) total += count.get<std::uint64_t>();
    EXPECT_EQ(total, 1000u);
}

TEST_F(Cli, OneLineRenderFramesTheWholeHeadInEveryMode) {
    for (const std::string mode : {"dvr", "mip", "minip", "average", "iso"}) {
        SCOPED_TRACE(mode);
        const fs::path out = dir_ / "out" / (mode + ".exr");
        const CliResult r = run("render -q " + kHead + " --mode " + mode + " --view front -o " + out.string() + kSmall);
        ASSERT_EQ(r.code, 0) << r.output;
        const Image image = read_rgba(out);
        ASSERT_EQ(image.width, 96);
        const Coverage c = coverage(image);
        EXPECT_TRUE(c.border_clear) << "nothing but background on the image border";
        if (mode == "minip") continue;  // the minimum along most chords is the background's 0: black
        EXPECT_GE(std::max(c.span_x, c.span_y), 48) << "the head fills at least half the frame";
    }
    // The default view and an orthographic camera of another aspect frame it too.
    const fs::path wide = dir_ / "out" / "wide.exr";
    ASSERT_EQ(run("render -q " + kHead + " -o " + wide.string() +
                  " --set render.width=128 render.height=64 camera.projection=orthographic")
                  .code,
              0);
    const Coverage c = coverage(read_rgba(wide));
    EXPECT_TRUE(c.border_clear);
    EXPECT_GE(c.span_y, 32);
}

TEST_F(Cli, NamedViewsEqualScenesWithTheEquivalentExplicitCamera) {
    const std::regex framed(R"(camera framed: eye \[([^\]]+)\], target \[([^\]]+)\], up \[([^\]]+)\])");
    struct Expect {
        std::string view;
        int axis;  // the eye lies on this axis of the centre
        double sign;
    };
    for (const Expect& e : {Expect{"front", 1, 1}, Expect{"back", 1, -1}, Expect{"left", 0, -1}, Expect{"right", 0, 1},
                            Expect{"top", 2, 1}, Expect{"bottom", 2, -1}, Expect{"iso", -1, 1}}) {
        SCOPED_TRACE(e.view);
        const fs::path a = dir_ / "out" / (e.view + "-named.exr");
        const CliResult r = run("render -v " + kHead + " --view " + e.view + " -o " + a.string() + kSmall);
        ASSERT_EQ(r.code, 0) << r.output;
        std::smatch m;
        ASSERT_TRUE(std::regex_search(r.output, m, framed)) << r.output;
        const auto eye = nlohmann::json::parse("[" + m[1].str() + "]");
        const auto target = nlohmann::json::parse("[" + m[2].str() + "]");
        // The target is the box's centre, where the file places it: Colin27's sform puts it at (0, -17, 19).
        EXPECT_EQ(target, nlohmann::json::parse("[0, -17, 19]"));
        auto from_centre = [&](int i) { return eye[i].get<double>() - target[i].get<double>(); };
        for (int i = 0; i < 3; ++i) {
            if (e.axis < 0)  // iso: on the diagonal toward +x, +y, +z
                EXPECT_NEAR(from_centre(i), from_centre(0), 1e-9 * std::abs(from_centre(0)));
            else if (i == e.axis)
                EXPECT_GT(e.sign * from_centre(i), 100.0);
            else
                EXPECT_EQ(from_centre(i), 0.0);
        }
        // The same scene with the camera written out.
        nlohmann::json scene = nlohmann::json::parse(run("scene " + kHead + " --view " + e.view).output);
        const fs::path b = dir_ / "out" / (e.view + "-explicit.exr");
        scene["camera"] = {{"eye", eye},
                           {"target", nlohmann::json::parse("[" + m[2].str() + "]")},
                           {"up", nlohmann::json::parse("[" + m[3].str() + "]")},
                           {"fov_y", 36}};
        scene["render"]["width"] = 96;
        scene["render"]["height"] = 96;
        scene["output"]["path"] = b.string();
        const fs::path file = write(e.view + ".json", scene.dump());
        ASSERT_EQ(run("render -q " + file.string()).code, 0);
        EXPECT_TRUE(bit_equal(read_rgba(a), read_rgba(b))) << "the named view is exactly that camera";
    }
}

TEST_F(Cli, SceneCommandPrintsTheSceneTheOneLineRenderUses) {
    for (const std::string mode : {"dvr", "iso", "mip"}) {
        SCOPED_TRACE(mode);
        const fs::path scene = dir_ / (mode + ".json");
        const CliResult s = run("scene " + kHead + " --mode " + mode + " --preset " +
                                (mode == "mip" ? std::string("x") : std::string("mr-default")) + " -o out/s.exr");
        if (mode == "mip") {  // a preset is for classified modes
            EXPECT_EQ(s.code, 2) << s.output;
            continue;
        }
        ASSERT_EQ(s.code, 0) << s.output;
        write(mode + ".json", s.output);
        ASSERT_EQ(run("validate " + scene.string()).code, 0) << "complete and valid";
        ASSERT_EQ(run("render -q " + scene.string() + kSmall).code, 0);
        const fs::path one_line = dir_ / "out" / "o.exr";
        ASSERT_EQ(
            run("render -q " + kHead + " --mode " + mode + " --preset mr-default -o " + one_line.string() + kSmall)
                .code,
            0);
        EXPECT_TRUE(bit_equal(read_rgba(dir_ / "out" / "s.exr"), read_rgba(one_line)));
    }
    // Standard input takes a scene as well.
    const fs::path piped = dir_ / "out" / "piped.exr";
    const CliResult p = run("scene " + kHead + " | " + std::string(volcast_cli()) + " render -q - -o " +
                            piped.string() + " --set render.width=32 render.height=32");
    ASSERT_EQ(p.code, 0) << p.output;
    EXPECT_EQ(read_rgba(piped).width, 32);
}

TEST_F(Cli, EveryPresetShowsSomethingOnItsKindOfData) {
    const fs::path phantom = dir_ / "phantom.nii";
    write_ct_phantom(phantom);
    for (const std::string preset : {"ct-bone", "ct-soft-tissue", "ct-lung", "mr-default", "mr-angio", "generic"}) {
        SCOPED_TRACE(preset);
        const std::string volume = preset.rfind("ct-", 0) == 0 ? phantom.string() : kHead;
        const fs::path out = dir_ / "out" / (preset + ".exr");
        const CliResult r = run("render -q " + volume + " --preset " + preset + " -o " + out.string() +
                                " --set render.width=48 render.height=48");
        ASSERT_EQ(r.code, 0) << r.output;
        EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
        const Coverage c = coverage(read_rgba(out));
        EXPECT_GT(c.pixels, 200u) << "a non-empty image";
    }
    // A CT volume gets ct-bone when no preset is named.
    const CliResult s = run("scene " + phantom.string());
    EXPECT_NE(s.output.find("-16.4458"), std::string::npos) << s.output;
    EXPECT_EQ(run("render -q " + phantom.string() + " --preset ct-bnoe").code, 2);
}

TEST_F(Cli, ARenderThatShowsNothingSaysWhyAndValidateSaysItToo) {
    const CliResult clear = run("render " + kHead + " -o out/clear.png --set render.width=16 render.height=16 " +
                                "'transfer_function.points=[[0, 1, 1, 1, 0], [300, 1, 1, 1, 0]]'");
    EXPECT_EQ(clear.code, 0) << clear.output;
    EXPECT_NE(clear.output.find("warning: the transfer function is transparent over all of the volume's values"),
              std::string::npos)
        << clear.output;
    const fs::path scene = write("away.json", run("scene " + kHead + " -o out/away.png").output);
    const std::string away =
        " --unset camera.frame --unset camera.view --set 'camera.eye=[0, 0, 1000]' "
        "'camera.target=[0, 0, 2000]' 'camera.up=[0, 1, 0]'";
    for (const std::string command : {"validate ", "render "}) {
        const CliResult r = run(command + scene.string() + away + " render.width=16 render.height=16");
        EXPECT_EQ(r.code, 0) << r.output;
        EXPECT_NE(r.output.find("warning: the volume lies outside the view"), std::string::npos) << r.output;
    }
    const CliResult iso =
        run("validate " + scene.string() + " --set render.mode=iso 'render.isosurfaces=[{\"value\": 999}]'");
    EXPECT_NE(iso.output.find("warning: no isovalue lies within the volume's values"), std::string::npos) << iso.output;
    const CliResult fine = run("validate " + scene.string());
    EXPECT_EQ(fine.output.find("warning"), std::string::npos) << fine.output;
}

TEST_F(Cli, OutputFlagWinsOverSetAndUnsetRemovesKeys) {
    const std::string blobs = R"({"version": 1, "volume": {"procedural": "blobs", "dims": [16, 16, 16]},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.5]]},
      "camera": {"frame": "auto"}, "render": {"width": 24, "height": 16}, "output": {"path": "out/a.png"}})";
    const fs::path file = write("blobs.json", blobs);
    ASSERT_EQ(
        run("render -q " + file.string() + " -o " + (dir_ / "out/b.exr").string() + " --set output.path=out/c.png")
            .code,
        0);
    EXPECT_TRUE(fs::exists(dir_ / "out/b.exr"));
    EXPECT_FALSE(fs::exists(dir_ / "out/a.png"));
    EXPECT_FALSE(fs::exists(dir_ / "out/c.png"));
    ASSERT_EQ(
        run("render -q " + file.string() + " --unset render.height --set output.path=" + (dir_ / "out/d.exr").string())
            .code,
        0);
    EXPECT_EQ(read_rgba(dir_ / "out/d.exr").height, 512) << "an unset key takes its default";
    // A path typed on the command line is relative to the current folder, not the scene's.
    fs::create_directories(dir_ / "elsewhere");
    ASSERT_EQ(std::system(("cd " + (dir_ / "elsewhere").string() + " && " + volcast_cli() + " render -q " +
                           file.string() + " --set output.path=here.png > /dev/null 2>&1")
                              .c_str()),
              0);
    EXPECT_TRUE(fs::exists(dir_ / "elsewhere/here.png"));
    EXPECT_FALSE(fs::exists(dir_ / "here.png"));
    const CliResult bad = run("render -q " + file.string() + " --unset camera.frame");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.output.find("missing required key \"eye\""), std::string::npos) << bad.output;
    const CliResult missing = run("validate " + file.string() + " --unset render.step");
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.output.find("--unset render.step: /render has no key \"step\""), std::string::npos)
        << missing.output;
}

// Row vector p times the 4x4 row-major matrix m, divided by w: what OpenEXR's worldToNDC means.
std::array<double, 3> transform(const float* m, std::array<double, 3> p) {
    double out[4];
    for (int c = 0; c < 4; ++c) out[c] = p[0] * m[c] + p[1] * m[4 + c] + p[2] * m[8 + c] + m[12 + c];
    return {out[0] / out[3], out[1] / out[3], out[2] / out[3]};
}

TEST_F(Cli, ExrCarriesTheCameraAsOpenExrStandardAttributes) {
    const std::string camera = R"({"eye": [60, -70, 40], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 30})";
    for (const std::string projection : {"perspective", "orthographic"}) {
        SCOPED_TRACE(projection);
        const std::string cam = projection == "perspective"
                                    ? camera
                                    : R"({"eye": [60, -70, 40], "target": [0, 0, 0], "projection": "orthographic",
                                         "ortho_height": 20})";
        const fs::path file = write("s.json", R"({"volume": {"procedural": "blobs", "dims": [8, 8, 8]},
          "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}, "camera": )" +
                                                  cam + R"(, "render": {"width": 40, "height": 20},
          "output": {"path": "out/c.exr"}})");
        ASSERT_EQ(run("render -q " + file.string()).code, 0);
        auto in = OIIO::ImageInput::open((dir_ / "out/c.exr").string());
        ASSERT_TRUE(in);
        const OIIO::ParamValue* to_camera = in->spec().find_attribute("worldToCamera", OIIO::TypeMatrix44);
        const OIIO::ParamValue* to_ndc = in->spec().find_attribute("worldToNDC", OIIO::TypeMatrix44);
        ASSERT_TRUE(to_camera && to_ndc);
        const auto* v = static_cast<const float*>(to_camera->data());
        const auto* n = static_cast<const float*>(to_ndc->data());
        // The target lies straight ahead at the eye's distance, at the image's centre.
        const auto target = transform(v, {0, 0, 0});
        EXPECT_NEAR(target[0], 0, 1e-4);
        EXPECT_NEAR(target[1], 0, 1e-4);
        EXPECT_NEAR(target[2], std::sqrt(60.0 * 60 + 70 * 70 + 40 * 40), 1e-3);
        const auto centre = transform(n, {0, 0, 0});
        EXPECT_NEAR(centre[0], 0.5, 1e-6);
        EXPECT_NEAR(centre[1], 0.5, 1e-6);
        // The top-left corner of the image, by the contract's basis: NDC (0, 0). Above the target is up.
        const double fx = -60, fy = 70, fz = -40, len = std::sqrt(fx * fx + fy * fy + fz * fz);
        const std::array<double, 3> f{fx / len, fy / len, fz / len};
        std::array<double, 3> r{f[1] * 1 - f[2] * 0, f[2] * 0 - f[0] * 1, 0};  // cross(f, up)
        const double rl = std::sqrt(r[0] * r[0] + r[1] * r[1]);
        r = {r[0] / rl, r[1] / rl, 0};
        const std::array<double, 3> u{r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
        std::array<double, 3> corner{};
        if (projection == "perspective") {
            const double t = std::tan(15 * std::acos(-1.0) / 180);
            for (int i = 0; i < 3; ++i)
                corner[i] = (i == 0 ? 60 : i == 1 ? -70 : 40) + 10 * (f[i] - 2 * t * r[i] + t * u[i]);
        } else {
            for (int i = 0; i < 3; ++i) corner[i] = -20 * r[i] + 10 * u[i];  // half width 20, half height 10
        }
        const auto ndc = transform(n, corner);
        EXPECT_NEAR(ndc[0], 0, 1e-5);
        EXPECT_NEAR(ndc[1], 0, 1e-5);
    }
}

TEST_F(Cli, SixteenBitPngResumesAndStatsAppendWithTheErrorEstimate) {
    const fs::path file = write("s.json", R"({"volume": {"procedural": "blobs", "dims": [8, 8, 8]},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 0.5, 0.2, 1]]}, "camera": {"frame": "auto"},
      "render": {"width": 32, "height": 16}, "animation": {"frames": 3, "orbit": {}},
      "output": {"path": "out/f_%d.png", "pixel_type": "uint16"}})");
    const fs::path stats = dir_ / "stats.jsonl";
    const CliResult first = run("render " + file.string() + " --frames 0,2 --stats " + stats.string());
    ASSERT_EQ(first.code, 0) << first.output;
    EXPECT_NE(first.output.find("s elapsed, ETA "), std::string::npos) << "progress lines without a terminal";
    auto in = OIIO::ImageInput::open((dir_ / "out/f_2.png").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT16);
    EXPECT_FALSE(fs::exists(dir_ / "out/f_1.png"));
    const CliResult second = run("render -q " + file.string() + " --resume --stats-append --stats " + stats.string());
    ASSERT_EQ(second.code, 0) << second.output;
    std::ifstream lines(stats);
    std::vector<nlohmann::json> entries;
    for (std::string line; std::getline(lines, line);) entries.push_back(nlohmann::json::parse(line));
    ASSERT_EQ(entries.size(), 3u) << "frames 0 and 2, then 1 alone: the 16-bit frames were found done";
    EXPECT_EQ(entries[2]["frame"], 1);
    for (const auto& e : entries) {
        EXPECT_GE(e["error"]["rms"].get<double>(), 0.0);
        EXPECT_LE(e["error"]["rms"].get<double>(), e["error"]["max"].get<double>()) << "a root mean square, not a max";
        EXPECT_GT(e["error"]["probe_pixels"].get<int>(), 0) << "the estimate of this frame, probed";
        // dvr: the max also covers each block's pixel of greatest contrast (those the box is seen in).
        EXPECT_GT(e["error"]["contrast_pixels"].get<int>(), 0);
    }
    EXPECT_EQ(run("render -q " + file.string() + " --stats-append").code, 2) << "needs --stats";
}

}  // namespace
