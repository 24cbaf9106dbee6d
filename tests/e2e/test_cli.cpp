// End-to-end: the real volcast binary on real scene files, as a user or a CI script runs it.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <OpenImageIO/detail/pugixml/pugixml.hpp>
#include <nlohmann/json.hpp>

#include "e2e/cli_support.h"

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace fs = std::filesystem;

using volcast::e2e::Cli;
using volcast::e2e::CliResult;
using volcast::e2e::run;
using volcast::e2e::volcast_cli;

namespace {

// A complete small scene; `volume` and `extra` vary per test.
std::string scene(const std::string& volume, const std::string& output = "out/frame.exr",
                  const std::string& render = R"("width": 48, "height": 32, "step": 0.5)") {
    return R"({
  "version": 1,
  "volume": )" +
           volume + R"(,
  "transfer_function": {"points": [[0, 0,0,0,0], [0.3, 0.2,0.4,1,0.1], [1, 1,0.8,0.5,0.8]], "opacity_unit": 4},
  "camera": {"eye": [60, -70, 40], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 35},
  "render": {)" +
           render + R"(},
  "output": {"path": ")" +
           output + R"("}
})";
}

const std::string kBlobs = R"({"procedural": "blobs", "dims": [32, 32, 32]})";

void expect_input_error(const CliResult& r, const std::vector<std::string>& needles) {
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("volcast: error: "), std::string::npos) << r.output;
    for (const auto& n : needles)
        EXPECT_NE(r.output.find(n), std::string::npos) << "missing '" << n << "' in: " << r.output;
}

}  // namespace

TEST_F(Cli, RendersExrWithProvenanceUnderValidation) {
    const auto file = write("blobs.json", scene(kBlobs));
    const CliResult r = run("render --vk-validation " + file.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("device: "), std::string::npos) << "every render logs its device";
    EXPECT_EQ(r.output.find("validation"), std::string::npos) << r.output;
    const fs::path image = dir_ / "out" / "frame.exr";
    ASSERT_TRUE(fs::exists(image));
    EXPECT_NE(r.output.find(image.string()), std::string::npos) << "prints where the image went";

    auto in = OIIO::ImageInput::open(image.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, 48);
    EXPECT_EQ(in->spec().height, 32);
    EXPECT_EQ(in->spec().get_string_attribute("volcast:scene_hash").size(), 16u);
    EXPECT_FALSE(in->spec().get_string_attribute("volcast:device").empty());
    EXPECT_NE(in->spec().get_string_attribute("volcast:settings").find("\"step\":0.5"), std::string::npos);
    EXPECT_NE(in->spec().get_string_attribute("volcast:error_estimate").find("\"rms\":"), std::string::npos);
    EXPECT_NE(r.output.find("estimated error against the exact integral"), std::string::npos) << r.output;
    std::vector<float> px(48 * 32 * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data()));
    double alpha_sum = 0.0;
    for (std::size_t i = 3; i < px.size(); i += 4) alpha_sum += px[i];
    EXPECT_GT(alpha_sum, 10.0) << "the blobs should cover part of the frame";
    EXPECT_EQ(px[3], 0.0f) << "the corner ray misses the volume: transparent background";
}

// output.compression reaches the file, also through --output, and leaves the pixels as they were.
TEST_F(Cli, ExrCompressionReachesTheFileWithTheSamePixels) {
    const auto file = write("blobs.json", scene(kBlobs));
    auto pixels_and_compression = [&](const std::string& args, const fs::path& image) {
        const CliResult r = run("render -q " + file.string() + " " + args);
        EXPECT_EQ(r.code, 0) << r.output;
        auto in = OIIO::ImageInput::open(image.string());
        EXPECT_TRUE(in) << image;
        if (!in) return std::pair{std::vector<float>(), std::string()};
        std::vector<float> px(48 * 32 * 4);
        EXPECT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data()));
        return std::pair{px, std::string(in->spec().get_string_attribute("compression"))};
    };
    const auto [zipped, zip] = pixels_and_compression("", dir_ / "out" / "frame.exr");
    EXPECT_EQ(zip, "zip");
    const auto [plain, none] = pixels_and_compression(
        "--set output.compression='\"none\"' -o " + (dir_ / "plain.exr").string(), dir_ / "plain.exr");
    EXPECT_EQ(none, "none");
    EXPECT_EQ(plain, zipped);
    EXPECT_GT(fs::file_size(dir_ / "plain.exr"), fs::file_size(dir_ / "out" / "frame.exr"));
}

TEST_F(Cli, SameSceneSameHashAndPngOutput) {
    const auto file = write("blobs.json", scene(kBlobs, "out/frame.png"));
    ASSERT_EQ(run("render -q " + file.string()).code, 0);
    const fs::path image = dir_ / "out" / "frame.png";
    ASSERT_TRUE(fs::exists(image));
    auto in = OIIO::ImageInput::open(image.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().nchannels, 4);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
    const std::string hash = in->spec().get_string_attribute("volcast:scene_hash");
    in->close();
    // --output overrides the path (relative to the working directory) and keeps the scene hash.
    const fs::path other = dir_ / "elsewhere.png";
    ASSERT_EQ(run("render -q " + file.string() + " -o " + other.string()).code, 0);
    auto again = OIIO::ImageInput::open(other.string());
    ASSERT_TRUE(again);
    EXPECT_EQ(again->spec().get_string_attribute("volcast:scene_hash"), hash);
}

TEST_F(Cli, ValidateAndDevices) {
    const auto file = write("blobs.json", scene(kBlobs));
    const CliResult v = run("validate " + file.string());
    EXPECT_EQ(v.code, 0) << v.output;
    EXPECT_NE(v.output.find("valid"), std::string::npos);
    EXPECT_TRUE(out_is_empty()) << "validate renders nothing";
    const CliResult d = run("devices");
    EXPECT_EQ(d.code, 0) << d.output;
    EXPECT_NE(d.output.find("* ["), std::string::npos) << "marks the chosen device: " << d.output;
    EXPECT_NE(d.output.find("chosen"), std::string::npos);
}

TEST_F(Cli, BundledScenesValidate) {
    int count = 0;
    for (const auto& entry : fs::directory_iterator(VOLCAST_SCENES)) {
        if (entry.path().extension() != ".json") continue;
        const CliResult r = run("validate " + entry.path().string());
        EXPECT_EQ(r.code, 0) << entry.path() << ": " << r.output;
        ++count;
    }
    EXPECT_GE(count, 3);
}

TEST_F(Cli, DemoHeadRenders) {
    const fs::path demo = fs::path(VOLCAST_SCENES) / "head.json";
    const fs::path image = dir_ / "out" / "head.png";
    const CliResult r = run("render " + demo.string() + " -o " + image.string());
    ASSERT_EQ(r.code, 0) << r.output;
    auto in = OIIO::ImageInput::open(image.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, 512);
    std::vector<unsigned char> px(512 * 512 * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
    // The demo composites over an opaque dark background: the head is where the frame is bright.
    std::size_t covered = 0;
    for (std::size_t i = 0; i < px.size(); i += 4) covered += px[i] > 100;
    EXPECT_EQ(px[3], 255) << "opaque background";
    EXPECT_GT(covered, 512u * 512u / 10u) << "the head should fill a good part of the frame";
    EXPECT_LT(covered, 512u * 512u * 9u / 10u);
}

// ---- bad input: exit code 2, a message that names the problem, no output file ----

TEST_F(Cli, MissingSceneFile) {
    expect_input_error(run("render " + (dir_ / "nope.json").string()), {"nope.json"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, MalformedJsonNamesLineAndColumn) {
    const auto file = write("bad.json", "{\n  \"version\": 1,\n  \"volume\": {\"procedural\": \"blobs\",,}\n}");
    expect_input_error(run("render " + file.string()), {"bad.json:3:", "byte offset"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, UnknownKeyWithDidYouMean) {
    std::string text = scene(R"({"procedural": "blobs", "dims": [32, 32, 32], "spcing": [1, 1, 1]})");
    const auto file = write("typo.json", text);
    expect_input_error(run("render " + file.string()), {"typo.json:", "/volume/spcing", "did you mean \"spacing\""});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, WrongTypeAndOutOfRange) {
    const auto wrong = write("type.json", scene(kBlobs, "out/frame.exr", R"("width": "wide")"));
    expect_input_error(run("render " + wrong.string()), {"type.json:", "/render/width"});
    const auto range = write("range.json", scene(kBlobs, "out/frame.exr", R"("step": -1)"));
    expect_input_error(run("render " + range.string()), {"range.json:", "/render/step"});
    const auto version = write("version.json", std::string(R"({"version": 2})"));
    expect_input_error(run("render " + version.string()), {"/version"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, TransferFunctionOrderNamesThePoint) {
    std::string text = scene(kBlobs);
    const std::string from = "[0.3, 0.2,0.4,1,0.1], [1,";
    text.replace(text.find(from), from.size(), "[0.3, 0.2,0.4,1,0.1], [0.2,");
    const auto file = write("tf.json", text);
    expect_input_error(run("render " + file.string()), {"/transfer_function/points/2", "non-decreasing"});
}

TEST_F(Cli, UpParallelToViewIsAnError) {
    std::string text = scene(kBlobs);
    const std::string from = R"("up": [0, 0, 1])";
    text.replace(text.find(from), from.size(), R"("up": [-60, 70, -40])");
    expect_input_error(run("render " + write("up.json", text).string()), {"/camera/up"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, MissingVolumeFile) {
    const auto file = write("s.json", scene(R"({"file": "absent.raw", "dims": [4, 4, 4], "type": "uint8"})"));
    expect_input_error(run("render " + file.string()), {"absent.raw"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, RawSizeMismatchSaysBothNumbers) {
    write_raw("v.raw", std::vector<std::uint16_t>(100, 7));
    const auto file = write("s.json", scene(R"({"file": "v.raw", "dims": [10, 10, 10], "type": "uint16"})"));
    expect_input_error(run("render " + file.string()), {"v.raw", "200", "2000"});
    expect_input_error(run("validate " + file.string()), {"v.raw", "200", "2000"});  // validate reads the volume
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, BadDimsAreRejectedBeforeAllocating) {
    write_raw("v.raw", std::vector<std::uint8_t>(8, 1));
    for (const std::string dims : {"[0, 2, 2]", "[-2, 2, 2]", "[4294967296, 4294967296, 4294967296]"}) {
        const auto file = write("s.json", scene(R"({"file": "v.raw", "type": "uint8", "dims": )" + dims + "}"));
        const CliResult r = run("render " + file.string());
        expect_input_error(r, {"dims"});
        EXPECT_TRUE(out_is_empty()) << dims;
    }
}

TEST_F(Cli, NonFiniteVoxelsNameCountAndFirstIndex) {
    std::vector<float> voxels(4 * 4 * 4, 0.5f);
    voxels[1 + 4 * (2 + 4 * 3)] = std::numeric_limits<float>::quiet_NaN();  // (1, 2, 3)
    voxels[63] = std::numeric_limits<float>::infinity();
    write_raw("v.raw", voxels);
    const auto file = write("s.json", scene(R"({"file": "v.raw", "dims": [4, 4, 4], "type": "float32"})"));
    expect_input_error(run("render " + file.string()), {"v.raw", "2 of 64 voxels are NaN or infinite", "(1, 2, 3)"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, BadOutputExtension) {
    const auto file = write("s.json", scene(kBlobs, "out/frame.tiff"));
    expect_input_error(run("render " + file.string()), {"/output/path"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, UsageErrorsExit2) {
    const auto file = write("s.json", scene(kBlobs));
    expect_input_error(run("rendr " + file.string()), {"unknown command \"rendr\""});
    expect_input_error(run("render " + file.string() + " -o ''"), {"--output"});
    expect_input_error(run("render " + file.string() + " -o " + (dir_ / "out" / "x.jpg").string()), {".jpg"});
    expect_input_error(run("render " + file.string() + " --device ''"), {"--device"});
    EXPECT_TRUE(out_is_empty());
    // CLI11's own usage errors read like every other error.
    expect_input_error(run(""), {"subcommand is required", "volcast --help"});
    expect_input_error(run("render"), {"scene is required"});
    expect_input_error(run("render --no-such-flag x.json"), {"--no-such-flag"});
    expect_input_error(run("render " + file.string() + " --frames"), {"--frames"});
    expect_input_error(run("validate ''"), {"the scene file name is empty"});
    EXPECT_EQ(run("--version").code, 0);
    EXPECT_EQ(run("render --help").code, 0);
}

TEST_F(Cli, NoMatchingDeviceIsARuntimeError) {
    const auto file = write("s.json", scene(kBlobs));
    const CliResult r = run("render --device no-such-device-anywhere " + file.string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("volcast devices"), std::string::npos) << r.output;
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, NoVulkanDriverIsARuntimeErrorThatSaysWhatToDo) {
    const auto file = write("s.json", scene(kBlobs));
    // An ICD list that names no driver: the loader then finds no Vulkan implementation at all.
    const std::string no_driver = "VK_ICD_FILENAMES=" + (dir_ / "no-such-icd.json").string() +
                                  " VK_DRIVER_FILES=" + (dir_ / "no-such-icd.json").string();
    const CliResult r = run("render " + file.string(), no_driver);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("mesa-vulkan-drivers"), std::string::npos) << r.output;
    EXPECT_TRUE(out_is_empty());
    EXPECT_EQ(run("devices", no_driver).code, 1);
}

TEST_F(Cli, UnreadableVolumeFile) {
    fs::create_directories(dir_ / "folder.raw");  // exists, but is no file
    const auto file = write("s.json", scene(R"({"file": "folder.raw", "dims": [4, 4, 4], "type": "uint8"})"));
    expect_input_error(run("render " + file.string()), {"s.json: /volume: ", "folder.raw: is a directory"});
    EXPECT_TRUE(out_is_empty());
}

// A FIFO would block the reader forever and a device never ends: both are refused before opening.
// (`timeout` keeps a regression from hanging the suite; it would show as exit 124.)
TEST_F(Cli, AFifoOrADeviceAsTheVolumeIsRefusedNotWaitedOn) {
    ASSERT_EQ(::mkfifo((dir_ / "v.raw").c_str(), 0600), 0);
    ASSERT_EQ(::mkfifo((dir_ / "v.nii").c_str(), 0600), 0);
    for (const std::string volume : {R"({"file": "v.raw", "dims": [4, 4, 4], "type": "uint8"})", R"({"file": "v.nii"})",
                                     R"({"file": "/dev/zero", "dims": [4, 4, 4], "type": "uint8"})"}) {
        const auto file = write("s.json", scene(volume));
        for (const char* command : {"render ", "validate "}) {
            const CliResult r = run(command + file.string(), "timeout 20");
            expect_input_error(r, {"s.json: /volume: ", "is not a regular file"});
        }
    }
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, ProceduralDimsTooLargeNameTheSceneAndTheVolume) {
    const auto file = write("s.json", scene(R"({"procedural": "sphere", "dims": [3037000500, 3037000500, 1]})"));
    expect_input_error(run("validate " + file.string()), {"s.json: /volume: ", "3037000500x3037000500x1", "overflow"});
}

TEST_F(Cli, ProjectionModesRenderAndCheckTheirSettings) {
    for (const std::string mode : {"mip", "minip", "average"}) {
        const auto file = write(mode + ".json", scene(kBlobs, "out/" + mode + ".exr",
                                                      R"("width": 32, "height": 32, "mode": ")" + mode + "\""));
        const CliResult r = run("render --vk-validation " + file.string());
        EXPECT_EQ(r.code, 0) << mode << ": " << r.output;
        EXPECT_TRUE(fs::exists(dir_ / "out" / (mode + ".exr"))) << mode;
    }
    const auto ranged =
        write("ranged.json", scene(kBlobs, "out/r.exr", R"("mode": "average", "value_range": [0.2, 2])"));
    EXPECT_EQ(run("render -q " + ranged.string()).code, 0);
    const auto misplaced = write("dvr.json", scene(kBlobs, "out/d.exr", R"("value_range": [0, 1])"));
    expect_input_error(run("render " + misplaced.string()), {"/render/value_range", "average"});
    const auto inverted = write("inv.json", scene(kBlobs, "out/i.exr", R"("mode": "average", "value_range": [2, 1])"));
    expect_input_error(run("render " + inverted.string()), {"/render/value_range/1"});
    const auto early = write("early.json", scene(kBlobs, "out/e.exr", R"("mode": "mip", "early_termination": 0.01)"));
    expect_input_error(run("render " + early.string()), {"/render/early_termination"});
    const auto typo = write("typo.json", scene(kBlobs, "out/t.exr", R"("mode": "mpi")"));
    expect_input_error(run("render " + typo.string()), {"/render/mode", "did you mean \"mip\""});
}

TEST_F(Cli, AovsBecomeFloatChannelsOfTheExr) {
    const auto dvr =
        write("dvr.json", scene(kBlobs, "out/dvr.exr", R"("width": 16, "height": 16, "aovs": ["Z", "T"])"));
    ASSERT_EQ(run("render -q --vk-validation " + dvr.string()).code, 0);
    auto in = OIIO::ImageInput::open((dir_ / "out" / "dvr.exr").string());
    ASSERT_TRUE(in);
    ASSERT_EQ(in->spec().nchannels, 6);
    const int z = in->spec().channelindex("Z"), t = in->spec().channelindex("T");
    ASSERT_GE(z, 4);
    ASSERT_GE(t, 4);
    EXPECT_EQ(in->spec().channelformat(z), OIIO::TypeDesc::FLOAT);
    std::vector<float> px(16 * 16 * 6);
    ASSERT_TRUE(in->read_image(0, 0, 0, 6, OIIO::TypeDesc::FLOAT, px.data()));
    EXPECT_TRUE(std::isinf(px[z])) << "the corner ray misses: Z = +inf";
    EXPECT_EQ(px[t], 1.0f) << "and T = 1";

    const auto mip = write(
        "mip.json", scene(kBlobs, "out/mip.exr", R"("mode": "mip", "width": 16, "height": 16, "aovs": ["value"])"));
    ASSERT_EQ(run("render -q " + mip.string()).code, 0);
    auto mip_in = OIIO::ImageInput::open((dir_ / "out" / "mip.exr").string());
    ASSERT_TRUE(mip_in);
    EXPECT_GE(mip_in->spec().channelindex("value"), 4);

    const auto png = write("png.json", scene(kBlobs, "out/dvr.png", R"("width": 16, "height": 16, "aovs": ["T"])"));
    const CliResult warned = run("render " + png.string());
    EXPECT_EQ(warned.code, 0);
    EXPECT_NE(warned.output.find("warning: "), std::string::npos) << warned.output;

    const auto normal = write("n.json", scene(kBlobs, "out/n.exr", R"("aovs": ["N"])"));
    expect_input_error(run("render " + normal.string()), {"/render/aovs/0", "iso"});
    const auto twice = write("twice.json", scene(kBlobs, "out/t.exr", R"("aovs": ["T", "T"])"));
    expect_input_error(run("render " + twice.string()), {"/render/aovs/1", "twice"});
    const auto value = write("value.json", scene(kBlobs, "out/v.exr", R"("aovs": ["value"])"));
    expect_input_error(run("render " + value.string()), {"/render/aovs/0", "mip"});
}

TEST_F(Cli, AStepARayCouldNotFinishIsRejected) {
    // lavapipe ends shader loops after 65535 iterations: such a step would silently cut rays short.
    const auto file = write("s.json", scene(kBlobs, "out/frame.exr", R"("step": 0.0001)"));
    expect_input_error(run("render " + file.string()), {"s.json", "/render/step", "use a step of at least"});
    expect_input_error(run("validate " + file.string()), {"s.json", "/render/step"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, APureStepTransferFunctionShowsItsUpperSide) {
    // Every blob value above 0.3 is opaque white; below it, nothing.
    std::string text = scene(kBlobs, "out/step.exr", R"("width": 16, "height": 16, "mode": "mip")");
    const std::string from = R"([[0, 0,0,0,0], [0.3, 0.2,0.4,1,0.1], [1, 1,0.8,0.5,0.8]])";
    text.replace(text.find(from), from.size(), R"([[0.3, 0,0,0,0], [0.3, 1,1,1,1]])");
    ASSERT_EQ(run("render -q " + write("step.json", text).string()).code, 0);
    auto in = OIIO::ImageInput::open((dir_ / "out" / "step.exr").string());
    ASSERT_TRUE(in);
    std::vector<float> px(16 * 16 * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data()));
    float centre_alpha = px[(8 * 16 + 8) * 4 + 3];
    EXPECT_EQ(centre_alpha, 1.0f) << "the centre ray's maximum is above the step";
}

TEST_F(Cli, IsoScenesRenderWithTheirAovsAndCheckTheirSettings) {
    const std::string iso = R"("mode": "iso", "width": 16, "height": 16,
        "isosurfaces": [{"value": 0.3, "opacity": 0.5}, {"value": 0.6, "color": [1, 0, 0]}],
        "shading": "phong", "phong": {"ks": 0.5, "shininess": 16}, "aovs": ["Z", "N", "value"])";
    ASSERT_EQ(run("render -q --vk-validation " + write("iso.json", scene(kBlobs, "out/iso.exr", iso)).string()).code,
              0);
    auto in = OIIO::ImageInput::open((dir_ / "out" / "iso.exr").string());
    ASSERT_TRUE(in);
    for (const char* channel : {"Z", "N.X", "N.Y", "N.Z", "value"})
        EXPECT_GE(in->spec().channelindex(channel), 4) << channel;

    expect_input_error(run("render " + write("none.json", scene(kBlobs, "out/n.exr", R"("mode": "iso")")).string()),
                       {"/render", "isosurfaces"});
    expect_input_error(
        run("render " +
            write("many.json", scene(kBlobs, "out/m.exr",
                                     R"("mode": "iso", "isosurfaces": [)" +
                                         std::string("{\"value\": 1},{\"value\": 1},{\"value\": 1},{\"value\": 1},"
                                                     "{\"value\": 1},{\"value\": 1},{\"value\": 1},{\"value\": 1},"
                                                     "{\"value\": 1}]")))
                .string()),
        {"/render/isosurfaces", "1 to 8"});
    expect_input_error(
        run("render " + write("op.json", scene(kBlobs, "out/o.exr",
                                               R"("mode": "iso", "isosurfaces": [{"value": 1, "opacity": 2}])"))
                            .string()),
        {"/render/isosurfaces/0/opacity"});
    expect_input_error(
        run("render " +
            write("flat.json",
                  scene(kBlobs, "out/f.exr",
                        R"("mode": "iso", "isosurfaces": [{"value": 1}], "shading": "none", "phong": {"ka": 1})"))
                .string()),
        {"/render/phong"});
    expect_input_error(
        run("render " + write("mip.json", scene(kBlobs, "out/d.exr", R"("mode": "mip", "shading": "phong")")).string()),
        {"/render/shading", "dvr", "iso"});
    EXPECT_FALSE(fs::exists(dir_ / "out" / "n.exr"));
}

namespace {

std::vector<float> read_pixels(const fs::path& file) {
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) return {};
    const auto& spec = in->spec();
    std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data());
    return px;
}

std::string orbit_scene(const std::string& path, int frames,
                        const std::string& volume = R"({"procedural": "blobs", "dims": [24, 24, 24]})") {
    return R"({"volume": )" + volume + R"(,
  "transfer_function": {"points": [[0, 0,0,0,0], [0.3, 0.2,0.4,1,0.1], [1, 1,0.8,0.5,0.8]], "opacity_unit": 4},
  "camera": {"eye": [50, -60, 30], "target": [0, 0, 0]}, "render": {"width": 24, "height": 16},
  "animation": {"frames": )" +
           std::to_string(frames) + R"(, "orbit": {"axis": [0, 0, 1], "degrees": 360}},
  "output": {"path": ")" +
           path + R"("}})";
}

}  // namespace

TEST_F(Cli, OrbitSequencesRenderEveryFrameAndShardsMatchOneRun) {
    const auto file = write("orbit.json", orbit_scene("out/all/f_%03d.exr", 7));
    const CliResult all = run("render -q " + file.string());
    ASSERT_EQ(all.code, 0) << all.output;
    for (int f = 0; f < 7; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "f_%03d.exr", f);
        ASSERT_TRUE(fs::exists(dir_ / "out" / "all" / name)) << name;
        EXPECT_NE(all.output.find(name), std::string::npos) << "each written frame is printed";
    }
    EXPECT_NE(read_pixels(dir_ / "out/all/f_000.exr"), read_pixels(dir_ / "out/all/f_001.exr")) << "the camera moves";

    // Three shards into another folder: together exactly the frames of the single run, bit for bit.
    const std::string sharded = (dir_ / "out" / "shard" / "f_%03d.exr").string();
    for (int k = 0; k < 3; ++k)
        ASSERT_EQ(run("render -q " + file.string() + " --shard " + std::to_string(k) + "/3 -o " + sharded).code, 0);
    std::size_t count = 0;
    for (const auto& entry : fs::directory_iterator(dir_ / "out" / "shard")) {
        ++count;
        EXPECT_EQ(read_pixels(entry.path()), read_pixels(dir_ / "out" / "all" / entry.path().filename()))
            << entry.path();
    }
    EXPECT_EQ(count, 7u);

    const fs::path stats = dir_ / "stats.jsonl";
    const CliResult some = run("render -q " + file.string() + " --frames 2-3 --stats " + stats.string() + " -o " +
                               (dir_ / "out/some/f_%03d.exr").string());
    ASSERT_EQ(some.code, 0) << some.output;
    std::ifstream lines(stats);
    std::string first, second, third;
    ASSERT_TRUE(std::getline(lines, first));
    ASSERT_TRUE(std::getline(lines, second));
    EXPECT_FALSE(std::getline(lines, third)) << "one line per frame rendered";
    for (const char* key :
         {"\"frame\":2", "\"file\":", "\"dispatch_ms\":", "\"total_ms\":", "\"samples\":", "\"device\":"})
        EXPECT_NE(first.find(key), std::string::npos) << key << " in " << first;
    EXPECT_NE(second.find("\"frame\":3"), std::string::npos) << second;
    EXPECT_TRUE(fs::exists(dir_ / "out/some/f_002.exr"));
    EXPECT_TRUE(fs::exists(dir_ / "out/some/f_003.exr"));
    EXPECT_FALSE(fs::exists(dir_ / "out/some/f_004.exr"));

    // The summary of a sequence names its worst frame's error estimate.
    const CliResult two = run("render " + file.string() + " --frames 4-5 -o " + (dir_ / "out/two/f_%03d.exr").string());
    ASSERT_EQ(two.code, 0) << two.output;
    EXPECT_NE(two.output.find("rendered 2 frames of 24x16"), std::string::npos) << two.output;
    const bool names_a_frame = two.output.find("worst frame (4)") != std::string::npos ||
                               two.output.find("worst frame (5)") != std::string::npos;
    EXPECT_TRUE(names_a_frame) << two.output;

    // More shards than frames: the empty ones succeed and say so, writing nothing.
    const CliResult empty =
        run("render " + file.string() + " --frames 2 --shard 1/2 -o " + (dir_ / "out/empty/f_%03d.exr").string());
    EXPECT_EQ(empty.code, 0) << empty.output;
    EXPECT_NE(empty.output.find("nothing to render: the selection holds no frame"), std::string::npos) << empty.output;
    EXPECT_FALSE(fs::exists(dir_ / "out/empty"));
}

TEST_F(Cli, SequencePatternsAndSelectionsAreChecked) {
    expect_input_error(run("render " + write("s.json", orbit_scene("out/f_%s.exr", 3)).string()),
                       {"/output/path", "%s"});
    expect_input_error(run("render " + write("n.json", orbit_scene("out/f_%n.exr", 3)).string()), {"%n"});
    expect_input_error(run("render " + write("two.json", orbit_scene("out/f_%d_%d.exr", 3)).string()),
                       {"/output/path", "second frame field"});
    expect_input_error(run("render " + write("still.json", orbit_scene("out/still.exr", 3)).string()),
                       {"/output/path", "frame field"});
    const auto ok = write("ok.json", orbit_scene("out/f_%d.exr", 3));
    expect_input_error(run("render " + ok.string() + " --frames 2-9"), {"--frames 2-9"});
    expect_input_error(run("render " + ok.string() + " --frames 3-1"), {"--frames"});
    expect_input_error(run("render " + ok.string() + " --shard 3/3"), {"--shard"});
    expect_input_error(run("render " + ok.string() + " -o " + (dir_ / "out" / "one.exr").string()), {"frames"});
    EXPECT_TRUE(out_is_empty());
}

// File names are bytes, not UTF-8: -o takes any, and --stats still writes valid JSON for them.
TEST_F(Cli, AnOutputNameThatIsNotUtf8IsWrittenAndReportedAsJson) {
    const auto file = write("s.json", scene(kBlobs));
    const CliResult r = run("render -q " + file.string() + " -o \"$(printf '" + (dir_ / "out").string() +
                            "/\\377.png')\" --stats " + (dir_ / "s.jsonl").string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "\xff.png"));
    std::ifstream stats(dir_ / "s.jsonl");
    std::string line;
    ASSERT_TRUE(std::getline(stats, line));
    EXPECT_NE(line.find("\"file\":"), std::string::npos) << line;
    EXPECT_NE(line.find("\xEF\xBF\xBD.png"), std::string::npos) << "the byte becomes U+FFFD: " << line;
}

TEST_F(Cli, SetOverridesSceneValuesWithTheirOwnErrors) {
    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 3));
    ASSERT_EQ(
        run("render -q " + file.string() + " --set render.width=10 --set /render/height=6 --set animation.frames=2")
            .code,
        0);
    auto in = OIIO::ImageInput::open((dir_ / "out" / "f_1.exr").string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().width, 10);
    EXPECT_EQ(in->spec().height, 6);
    EXPECT_FALSE(fs::exists(dir_ / "out" / "f_2.exr")) << "animation.frames=2 leaves frame 2 out";
    fs::remove_all(dir_ / "out");
    fs::create_directories(dir_ / "out");
    expect_input_error(run("render " + file.string() + " --set render.width=0"),
                       {"--set render.width=0", "/render/width"});
    expect_input_error(run("render " + file.string() + " --set render.wdth=3"), {"did you mean \"width\""});
    expect_input_error(run("render " + file.string() + " --set oops"), {"PATH=VALUE"});
    expect_input_error(run("validate " + file.string() + " --set render.width=0"),
                       {"--set render.width=0", "/render/width"});
    EXPECT_EQ(run("validate " + file.string() + " --set render.width=10").code, 0);
    // A value in JSON syntax is held to the scene file's rules; a plain string must still be UTF-8.
    expect_input_error(run("render " + file.string() + R"( --set 'render={"width":16,"width":17}')"),
                       {"duplicate key \"width\""});
    expect_input_error(run("render " + file.string() + R"( --set 'output.path="out/a\u0000.exr"')"), {"NUL character"});
    expect_input_error(run("render " + file.string() + " --set \"$(printf 'output.path=out/\\377_%%d.exr')\""),
                       {"invalid UTF-8"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, ResumeRendersOnlyMissingOrStaleFrames) {
    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 6));
    ASSERT_EQ(run("render -q " + file.string()).code, 0);
    fs::remove(dir_ / "out" / "f_3.exr");
    std::ofstream(dir_ / "out" / "f_4.exr", std::ios::trunc) << "not an image";
    const fs::path stats = dir_ / "stats.jsonl";
    ASSERT_EQ(run("render -q --resume " + file.string() + " --stats " + stats.string()).code, 0);
    std::ifstream lines(stats);
    std::vector<std::string> rendered;
    for (std::string line; std::getline(lines, line);) rendered.push_back(line);
    ASSERT_EQ(rendered.size(), 2u) << "only the missing and the broken frame";
    EXPECT_NE(rendered[0].find("\"frame\":3"), std::string::npos);
    EXPECT_NE(rendered[1].find("\"frame\":4"), std::string::npos);
    EXPECT_FALSE(read_pixels(dir_ / "out" / "f_4.exr").empty());
    // All done: the device is never asked for (a device that does not exist does not matter).
    const CliResult done = run("render --resume --device no-such-device " + file.string());
    EXPECT_EQ(done.code, 0) << done.output;
    EXPECT_NE(done.output.find("nothing to render: the 6 selected frame(s) are done"), std::string::npos)
        << done.output;
    // Another scene (here a different width) has another hash: everything is stale.
    ASSERT_EQ(run("render -q --resume " + file.string() + " --set render.width=20 --stats " + stats.string()).code, 0);
    std::ifstream again(stats);
    int count = 0;
    for (std::string line; std::getline(again, line);) ++count;
    EXPECT_EQ(count, 6);
}

TEST_F(Cli, ResumeReadsFramesInFullAndClearsAKilledRunsTemporaries) {
    for (const char* extension : {"exr", "png"}) {
        fs::remove_all(dir_ / "out");
        fs::create_directories(dir_ / "out");
        const auto file = write("orbit.json", orbit_scene(std::string("out/f_%d.") + extension, 5));
        ASSERT_EQ(run("render -q " + file.string()).code, 0);
        auto frame = [&](int f) { return dir_ / "out" / ("f_" + std::to_string(f) + "." + extension); };
        // Frame 1 cut to half its size; frame 2 with its last 64 bytes overwritten (the header, and so
        // the scene hash, intact): both read back wrong and are rendered again.
        const auto size = fs::file_size(frame(1));
        fs::resize_file(frame(1), size / 2);
        {
            std::fstream f(frame(2), std::ios::in | std::ios::out | std::ios::binary);
            f.seekp(-64, std::ios::end);
            const std::string zeros(64, '\0');
            f.write(zeros.data(), 64);
        }
        // What a killed run on this machine leaves: a temporary of frame 3 by a process that is gone (pid
        // 999999999 is above any Linux pid_max), and one of a live process (this test), kept.
        char host[256] = {};
        ::gethostname(host, sizeof host - 1);
        std::string tag;
        for (const char* c = host; *c && tag.size() < 32; ++c)
            tag += (std::isalnum(static_cast<unsigned char>(*c)) || *c == '.' || *c == '_') ? *c : '_';
        const fs::path stale = dir_ / "out" / (".f_3.tmp-" + tag + "-999999999-0." + extension);
        const fs::path live = dir_ / "out" / (".f_3.tmp-" + tag + "-" + std::to_string(::getpid()) + "-0." + extension);
        std::ofstream(stale) << "half a frame";
        std::ofstream(live) << "a frame being written";
        const fs::path stats = dir_ / "stats.jsonl";
        const CliResult resumed = run("render --resume " + file.string() + " --stats " + stats.string());
        ASSERT_EQ(resumed.code, 0) << resumed.output;
        EXPECT_NE(resumed.output.find("removed 1 temporary file(s)"), std::string::npos) << resumed.output;
        EXPECT_FALSE(fs::exists(stale));
        EXPECT_TRUE(fs::exists(live));
        fs::remove(live);
        std::ifstream lines(stats);
        std::vector<std::string> rendered;
        for (std::string line; std::getline(lines, line);) rendered.push_back(line);
        ASSERT_EQ(rendered.size(), 2u) << extension << ": only the cut and the overwritten frame";
        EXPECT_NE(rendered[0].find("\"frame\":1"), std::string::npos);
        EXPECT_NE(rendered[1].find("\"frame\":2"), std::string::npos);
        // Now every frame reads back whole: nothing is left to do.
        const CliResult done = run("render --resume " + file.string());
        EXPECT_NE(done.output.find("nothing to render: the 5 selected frame(s) are done"), std::string::npos)
            << done.output;
    }
}

TEST_F(Cli, SmallFailuresSayWhatTheSystemSaid) {
    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 1));
    // A failed write of the image names to stdout fails the command.
    const fs::path errors = dir_ / "errors.txt";
    const CliResult full = run("render -q " + file.string() + " > /dev/full 2> " + errors.string() + "; code=$?; cat " +
                               errors.string() + "; exit $code");
    EXPECT_EQ(full.code, 1) << full.output;
    EXPECT_NE(full.output.find("standard output: cannot write: No space left on device"), std::string::npos)
        << full.output;
    fs::remove_all(dir_ / "out");  // the frame itself was written
    fs::create_directories(dir_ / "out");
    // A symlink loop is not "not found".
    fs::create_symlink(dir_ / "loop_a.json", dir_ / "loop_b.json");
    fs::create_symlink(dir_ / "loop_b.json", dir_ / "loop_a.json");
    expect_input_error(run("render " + (dir_ / "loop_a.json").string()), {"Too many levels of symbolic links"});
    // --stats names the reason.
    const CliResult stats = run("render -q " + file.string() + " --stats " + dir_.string());
    EXPECT_EQ(stats.code, 1);
    EXPECT_NE(stats.output.find("cannot write the statistics file: Is a directory"), std::string::npos) << stats.output;
    // A key an override invents is the override's fault, not the scene file's.
    expect_input_error(run("render " + file.string() + " --set render..width=3"), {"--set render..width=3: /render/"});
    // A newline in an output name would split the line scripts read: refused, and shown escaped.
    expect_input_error(run("render " + file.string() + " -o \"$(printf 'out/a\\nb.exr')\""),
                       {"out/a\\nb.exr", "control character (U+000A)"});
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, SigintStopsAfterTheFrameInProgressWithNoPartialFile) {
    std::string text = orbit_scene("out/f_%04d.exr", 5000);
    const std::string small = R"("width": 24, "height": 16)";
    text.replace(text.find(small), small.size(), R"("width": 160, "height": 160, "step": 0.1)");
    const auto file = write("long.json", text);
    for (const auto& [signal, code] : {std::pair{"INT", 130}, std::pair{"TERM", 143}}) {
        fs::remove_all(dir_ / "out");
        fs::create_directories(dir_ / "out");
        // Start the render, wait for its first frames, then signal it.
        const std::string script = std::string(volcast_cli()) + " render -q " + file.string() +
                                   " > /dev/null 2>&1 & pid=$!; " + "for i in $(seq 200); do [ -e " +
                                   (dir_ / "out" / "f_0001.exr").string() + " ] && break; sleep 0.05; done; kill -" +
                                   signal + " $pid; wait $pid; echo $?";
        FILE* pipe = popen(("bash -c '" + script + "'").c_str(), "r");
        ASSERT_TRUE(pipe);
        char buffer[64] = {0};
        ASSERT_TRUE(std::fgets(buffer, sizeof buffer, pipe));
        pclose(pipe);
        EXPECT_EQ(std::atoi(buffer), code) << "SIG" << signal;
        std::size_t frames = 0;
        for (const auto& entry : fs::directory_iterator(dir_ / "out")) {
            EXPECT_EQ(entry.path().extension(), ".exr") << entry.path();
            EXPECT_NE(entry.path().filename().string()[0], '.') << "a temporary file was left: " << entry.path();
            EXPECT_FALSE(read_pixels(entry.path()).empty()) << "every frame on disk is complete: " << entry.path();
            ++frames;
        }
        EXPECT_GE(frames, 2u);
        EXPECT_LT(frames, 5000u) << "it stopped early";
    }
}

// A write that fails mid-sequence is an error naming the file; the frames before it stay complete and
// nothing temporary is left. Two real failures, both of which bite even as root: a file-size limit
// (write fails with EFBIG, as it would with ENOSPC on a full disk) and a folder where a frame's file goes
// (the final rename fails).
TEST_F(Cli, AFailedWriteNamesTheFileAndTheFramesWrittenStayValid) {
    // Frames 0 and 1 look away from the volume (1.3 KB files); frames 2 and 3 look at it (58 KB).
    const std::string text = R"({"volume": {"procedural": "blobs", "dims": [32, 32, 32]},
  "transfer_function": {"points": [[0, 0,0,0,0], [0.3, 0.2,0.4,1,0.1], [1, 1,0.8,0.5,0.8]], "opacity_unit": 4},
  "camera": {"eye": [60, -70, 40], "target": [0, 0, 0]},
  "render": {"width": 96, "height": 96, "step": 0.5},
  "animation": {"frames": 4, "interpolation": "linear", "keyframes": [
    {"frame": 0, "camera": {"eye": [60, -70, 40], "target": [120, -140, 80]}},
    {"frame": 3, "camera": {"eye": [60, -70, 40], "target": [0, 0, 0]}}]},
  "output": {"path": "out/w_%d.exr", "pixel_type": "float"}})";
    const fs::path scene_file = write("w.json", text);
    auto check_out_folder = [&](std::size_t at_least) {
        std::size_t complete = 0;
        for (const auto& entry : fs::directory_iterator(dir_ / "out")) {
            EXPECT_NE(entry.path().filename().string()[0], '.') << "a temporary file was left: " << entry.path();
            if (entry.is_regular_file()) {
                EXPECT_FALSE(read_pixels(entry.path()).empty()) << "every frame on disk is complete: " << entry.path();
                ++complete;
            }
        }
        EXPECT_GE(complete, at_least);
    };

    // The shell ignores SIGXFSZ, so the limit turns into a failed write() rather than a killed process.
    const std::string limited = "bash -c \"trap '' XFSZ; ulimit -f 24; exec " + std::string(volcast_cli()) +
                                " render -q " + scene_file.string() + "\" 2>&1";
    CliResult r;
    FILE* pipe = popen(limited.c_str(), "r");
    ASSERT_TRUE(pipe);
    std::array<char, 4096> buffer;
    while (std::fgets(buffer.data(), int(buffer.size()), pipe)) r.output += buffer.data();
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("out/w_2.exr: cannot write image: File too large"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "w_0.exr")) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "w_1.exr")) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "w_2.exr"));
    check_out_folder(2);

    fs::remove_all(dir_ / "out");
    fs::create_directories(dir_ / "out" / "w_1.exr");
    std::ofstream(dir_ / "out" / "w_1.exr" / "keep") << "not empty";
    r = run("render -q " + scene_file.string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("out/w_1.exr: cannot write image"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "w_1.exr" / "keep")) << "nothing of the user's is lost";
    check_out_folder(1);
    EXPECT_TRUE(fs::exists(dir_ / "out" / "w_0.exr"));
}

// Failure injection, each with a clear message, the documented exit code, no partial file and the frames
// before it intact.

// Every file in `folder` is a complete frame or a temporary (dot) file; returns the complete frames.
std::size_t complete_frames(const fs::path& folder, bool temporaries_allowed) {
    std::size_t complete = 0;
    for (const auto& entry : fs::directory_iterator(folder)) {
        const bool temporary = entry.path().filename().string()[0] == '.';
        if (temporary) {
            EXPECT_TRUE(temporaries_allowed) << "a temporary file was left: " << entry.path();
            continue;
        }
        EXPECT_FALSE(read_pixels(entry.path()).empty()) << "every frame on disk is complete: " << entry.path();
        ++complete;
    }
    return complete;
}

TEST_F(Cli, AFullDiskFailsTheFrameItHitsAndKeepsTheOnesBefore) {
    // fsync of frame 2 fails with ENOSPC: frames 0 and 1 are written, frame 2 is not. Frames are written on
    // worker threads, so one already in flight after frame 2 may land too, but only whole.
    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 6));
    const std::string env = std::string("LD_PRELOAD=") + VOLCAST_FAIL_FSYNC +
                            " VOLCAST_FAIL_FSYNC_MATCHING=f_2. ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0";
    const CliResult r = run("render -q " + file.string(), env);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("cannot write image: No space left on device"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("f_2.exr"), std::string::npos) << "the error names the frame it hit: " << r.output;
    const std::size_t complete = complete_frames(dir_ / "out", false);
    EXPECT_GE(complete, 2u) << r.output;
    EXPECT_LT(complete, 6u) << "the job stops at the failed frame: " << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "f_0.exr") && fs::exists(dir_ / "out" / "f_1.exr"));
    EXPECT_FALSE(fs::exists(dir_ / "out" / "f_2.exr"));
}

TEST_F(Cli, SigkillLeavesNoFrameHalfWrittenAndResumeFinishesTheSequence) {
    // Slow frames (96x96, step 0.2), so the kill lands mid-sequence.
    std::string text = orbit_scene("out/f_%04d.exr", 200);
    const std::string small = R"("width": 24, "height": 16)";
    text.replace(text.find(small), small.size(), R"("width": 96, "height": 96, "step": 0.2)");
    const auto file = write("long.json", text);
    const std::string script = std::string(volcast_cli()) + " render -q " + file.string() +
                               " > /dev/null 2>&1 & pid=$!; for i in $(seq 400); do [ -e " +
                               (dir_ / "out" / "f_0003.exr").string() +
                               " ] && break; sleep 0.02; done; kill -KILL $pid; wait $pid; echo $?";
    FILE* pipe = popen(("bash -c '" + script + "'").c_str(), "r");
    ASSERT_TRUE(pipe);
    char buffer[64] = {0};
    ASSERT_TRUE(std::fgets(buffer, sizeof buffer, pipe));
    pclose(pipe);
    ASSERT_EQ(std::atoi(buffer), 137);
    // What a killed process leaves: complete frames, and perhaps a temporary file no frame is mistaken for.
    const std::size_t before = complete_frames(dir_ / "out", true);
    EXPECT_GE(before, 3u);
    EXPECT_LT(before, 200u) << "it was killed early";
    // --resume removes the dead run's temporaries and renders exactly what is missing.
    const fs::path stats = dir_ / "stats.jsonl";
    const CliResult resumed = run("render -q --resume " + file.string() + " --stats " + stats.string());
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    EXPECT_EQ(complete_frames(dir_ / "out", false), 200u);
    std::ifstream lines(stats);
    std::size_t rendered = 0;
    for (std::string line; std::getline(lines, line);) ++rendered;
    EXPECT_EQ(rendered, 200u - before);
}

TEST_F(Cli, AVolumeRemovedOrTruncatedMidSequenceDoesNotMatter) {
    // The volume is read once, before the first frame: what happens to its file afterwards changes nothing.
    std::vector<std::uint8_t> voxels(32 * 32 * 32);
    for (std::size_t i = 0; i < voxels.size(); ++i) voxels[i] = std::uint8_t((i * 37) % 251);
    std::ofstream(dir_ / "v.raw", std::ios::binary)
        .write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size()));
    std::string text =
        orbit_scene("out/f_%03d.exr", 200, R"({"file": "v.raw", "dims": [32, 32, 32], "type": "uint8"})");
    const auto file = write("raw.json", text);
    for (const char* damage : {"truncate -s 10", "rm -f"}) {
        fs::remove_all(dir_ / "out");
        fs::create_directories(dir_ / "out");
        std::ofstream(dir_ / "v.raw", std::ios::binary | std::ios::trunc)
            .write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size()));
        const std::string script = std::string(volcast_cli()) + " render -q " + file.string() +
                                   " > /dev/null 2>&1 & pid=$!; for i in $(seq 400); do [ -e " +
                                   (dir_ / "out" / "f_001.exr").string() + " ] && break; sleep 0.02; done; " + damage +
                                   " " + (dir_ / "v.raw").string() + "; wait $pid; echo $?";
        FILE* pipe = popen(("bash -c '" + script + "'").c_str(), "r");
        ASSERT_TRUE(pipe);
        char buffer[64] = {0};
        ASSERT_TRUE(std::fgets(buffer, sizeof buffer, pipe));
        pclose(pipe);
        EXPECT_EQ(std::atoi(buffer), 0) << damage;
        EXPECT_EQ(complete_frames(dir_ / "out", false), 200u) << damage;
    }
}

TEST_F(Cli, WorkBeyondTheDevicesMemoryIsRefusedBeforeAnyAllocation) {
    // lavapipe allows 2 GiB per allocation: a 2048 x 2048 x 130 float32 volume needs 2.03 GiB as its
    // texture (a sparse file: no disk), and a 16384^2 frame 4 GiB per image. Both refused with the sizes,
    // exit 1, nothing written; the volume once its layout is known, before a voxel is read.
    const fs::path big = dir_ / "big.raw";
    { std::ofstream(big, std::ios::binary); }
    fs::resize_file(big, 2048ull * 2048ull * 130ull * 4ull);
    const auto file =
        write("big.json",
              orbit_scene("out/big.exr", 1, R"({"file": "big.raw", "dims": [2048, 2048, 130], "type": "float32"})"));
    CliResult r = run("render -q " + file.string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("big.raw: 2048x2048x130 float32 voxels need 2.03 GiB on the device"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("has 2.00 GiB per allocation"), std::string::npos) << r.output;
    const auto small = write("small.json", orbit_scene("out/huge.exr", 1));
    r = run("render -q " + small.string() + " --set render.width=16384 --set render.height=16384");
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("a 16384x16384 frame"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("needs 4.00 GiB in one allocation"), std::string::npos) << r.output;
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, CompareJudgesImagesAndSequencesWithExitCodes) {
    // Two renders of the same sequence are bit-identical: compare passes with zero error.
    const auto file = write("orbit.json", orbit_scene("a/f_%02d.exr", 3));
    ASSERT_EQ(run("render -q " + file.string()).code, 0);
    ASSERT_EQ(run("render -q " + file.string() + " -o " + (dir_ / "b" / "f_%02d.exr").string()).code, 0);
    const std::string a = (dir_ / "a" / "f_%02d.exr").string(), b = (dir_ / "b" / "f_%02d.exr").string();
    CliResult r = run("compare " + a + " " + b);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("3 frame(s) compared"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("RMSE 0, PSNR inf dB, max 0"), std::string::npos) << r.output;
    // Another step changes the pictures: compare fails (exit 3), names the worst frame and writes the
    // difference pictures; loose enough thresholds pass.
    ASSERT_EQ(
        run("render -q " + file.string() + " --set render.step=2 -o " + (dir_ / "b" / "f_%02d.exr").string()).code, 0);
    r = run("compare " + a + " " + b + " --diff " + (dir_ / "diffs").string());
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_NE(r.output.find("FAILURE"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("the worst is frame"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(dir_ / "diffs" / "f_01.png"));
    EXPECT_EQ(run("compare " + a + " " + b + " --fail 0.5 --warn 0.5").code, 0);
    // JSON, one frame, channels chosen.
    r = run("compare " + (dir_ / "a" / "f_00.exr").string() + " " + (dir_ / "b" / "f_00.exr").string() +
            " --channels R,A --json");
    EXPECT_EQ(r.code, 3) << r.output;
    const auto json = nlohmann::json::parse(r.output);
    EXPECT_EQ(json["verdict"], "FAILURE");
    EXPECT_TRUE(json["channels"].contains("R") && json["channels"].contains("A") && !json["channels"].contains("G"));
    EXPECT_GT(json["channels"]["R"]["rmse"].get<double>(), 0.0);
    // Bad input is exit 2, saying which: a missing channel, different sizes, a frame without its match.
    expect_input_error(run("compare " + a + " " + b + " --channels R,Z"), {"no channel \"Z\""});
    ASSERT_EQ(run("render -q " + file.string() + " --frames 0 --set render.width=12 -o " +
                  (dir_ / "c" / "f_%02d.exr").string())
                  .code,
              0);
    expect_input_error(run("compare " + (dir_ / "a" / "f_00.exr").string() + " " + (dir_ / "c" / "f_00.exr").string()),
                       {"differ in size", "24x16", "12x16"});
    expect_input_error(run("compare " + a + " " + (dir_ / "c" / "f_%02d.exr").string()),
                       {"frame 1", "has no counterpart"});
}

TEST_F(Cli, RendersAreBitIdenticalWhateverTheDevicesThreadCount) {
    // lavapipe's worker threads (LP_NUM_THREADS) split a dispatch differently; each pixel's arithmetic is
    // its own, so the bits do not change. Checked with compare at zero tolerance, in dvr, mip and iso.
    const auto file = write("orbit.json", orbit_scene("t/f_%d.exr", 2));
    for (const char* mode : {"dvr", "mip", "iso"}) {
        std::string set = std::string(" --set render.mode=") + mode;
        if (std::string(mode) == "iso")
            set += " --set 'render.isosurfaces=[{\"value\": 0.4}, {\"value\": 0.7, \"opacity\": 0.5}]'";
        for (const char* threads : {"1", "2"})
            ASSERT_EQ(run("render -q " + file.string() + set + " -o " +
                              (dir_ / ("t" + std::string(threads)) / "f_%d.exr").string(),
                          std::string("LP_NUM_THREADS=") + threads)
                          .code,
                      0)
                << mode;
        const CliResult r = run("compare " + (dir_ / "t1" / "f_%d.exr").string() + " " +
                                (dir_ / "t2" / "f_%d.exr").string() + " --fail 0 --warn 0");
        EXPECT_EQ(r.code, 0) << mode << ": " << r.output;
    }
}

TEST_F(Cli, KeyframedPathsRenderAndAreChecked) {
    const std::string keyframed = R"({"volume": {"procedural": "sphere", "dims": [20, 20, 20]},
  "transfer_function": {"points": [[0, 0,0,0,0], [8, 1,0.8,0.6,0.6]]},
  "camera": {"eye": [40, -40, 20], "target": [0, 0, 0]},
  "render": {"mode": "iso", "width": 16, "height": 16, "isosurfaces": [{"value": 2}], "aovs": ["Z"]},
  "animation": {"frames": 5, "interpolation": "smooth", "keyframes": [
    {"frame": 0, "camera": {"eye": [40, -40, 20], "target": [0, 0, 0]}, "isovalue": 2},
    {"frame": 4, "camera": {"eye": [-40, -40, 30], "target": [0, 0, 0], "fov_y": 50}, "isovalue": 6}]},
  "output": {"path": "out/k_%d.exr"}})";
    const CliResult r = run("render -q --vk-validation " + write("k.json", keyframed).string());
    ASSERT_EQ(r.code, 0) << r.output;
    // The isovalue grows from 2 to 6: the surface shrinks, so the centre ray hits it later.
    auto depth_at_centre = [&](int f) {
        auto in = OIIO::ImageInput::open((dir_ / "out" / ("k_" + std::to_string(f) + ".exr")).string());
        EXPECT_TRUE(in);
        const int z = in->spec().channelindex("Z");
        std::vector<float> px(16 * 16 * 5);
        in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, px.data());
        return px[std::size_t((8 * 16 + 8) * 5 + z)];
    };
    EXPECT_LT(depth_at_centre(0), depth_at_centre(4));
    // The header records what the frame was rendered with: the isovalue as interpolated at frame 2.
    auto settings_of = [&](const std::string& file) {
        auto in = OIIO::ImageInput::open((dir_ / "out" / file).string());
        EXPECT_TRUE(in);
        return in ? std::string(in->spec().get_string_attribute("volcast:settings")) : std::string();
    };
    EXPECT_NE(settings_of("k_2.exr").find(R"("isovalues":[4.0])"), std::string::npos) << settings_of("k_2.exr");

    // So is a keyframed DVR step: 0.5 at frame 0 to 1.0 at frame 2 gives 0.75 at frame 1.
    const std::string stepped = R"({"volume": {"procedural": "blobs", "dims": [24, 24, 24]},
  "transfer_function": {"points": [[0, 0,0,0,0], [1, 1,0.8,0.6,0.9]], "opacity_unit": 2},
  "camera": {"eye": [40, -40, 20], "target": [0, 0, 0]},
  "render": {"width": 16, "height": 16, "step": 0.5},
  "animation": {"frames": 3, "interpolation": "linear", "keyframes": [
    {"frame": 0, "camera": {"eye": [40, -40, 20], "target": [0, 0, 0]}, "step": 0.5},
    {"frame": 2, "camera": {"eye": [40, -40, 20], "target": [0, 0, 0]}, "step": 1.0}]},
  "output": {"path": "out/s_%d.exr"}})";
    const CliResult rs = run("render -q --vk-validation " + write("s.json", stepped).string());
    ASSERT_EQ(rs.code, 0) << rs.output;
    EXPECT_NE(settings_of("s_0.exr").find(R"("step":0.5,)"), std::string::npos) << settings_of("s_0.exr");
    EXPECT_NE(settings_of("s_1.exr").find(R"("step":0.75,)"), std::string::npos) << settings_of("s_1.exr");
    EXPECT_NE(settings_of("s_2.exr").find(R"("step":1.0,)"), std::string::npos) << settings_of("s_2.exr");
    EXPECT_NE(settings_of("s_1.exr").find(R"("step_world":0.75)"), std::string::npos) << settings_of("s_1.exr");
    // A keyframed step no ray could finish is refused before any frame is rendered, naming the frame.
    fs::remove_all(dir_ / "out");
    std::string too_fine = stepped;
    too_fine.replace(too_fine.find(R"("step": 1.0)"), 11, R"("step": 0.0001)");
    const CliResult rf = run("render -q " + write("f.json", too_fine).string());
    expect_input_error(rf, {"frame 2: /render/step"});
    EXPECT_FALSE(fs::exists(dir_ / "out" / "s_0.exr")) << rf.output;
    expect_input_error(run("validate " + (dir_ / "f.json").string()), {"f.json: frame 2: /render/step"});

    std::string backwards = keyframed;
    backwards.replace(backwards.find(R"("frame": 4)"), 10, R"("frame": 0)");
    expect_input_error(run("render " + write("b.json", backwards).string()),
                       {"/animation/keyframes/1/frame", "increase"});
    std::string outside = keyframed;
    outside.replace(outside.find(R"("frame": 4)"), 10, R"("frame": 9)");
    expect_input_error(run("render " + write("o.json", outside).string()), {"/animation/keyframes/1/frame"});
}

TEST_F(Cli, SlurmJobArrayFramesEqualOneProcessBitForBit) {
    // A real single-node Slurm cluster (scripts/slurm/local-cluster.sh, started by scripts/test.sh).
    if (std::system("sinfo -h > /dev/null 2>&1") != 0) {
        std::fprintf(stderr,
                     "\n*** SLURM TEST NOT RUN: no Slurm cluster answers sinfo on this machine. ***\n"
                     "*** Start one with scripts/slurm/local-cluster.sh start (scripts/test.sh does). ***\n\n");
        GTEST_SKIP() << "no Slurm cluster here: scripts/slurm/local-cluster.sh start brings one up";
    }
    const auto file = write("orbit.json", orbit_scene("out/single/f_%02d.exr", 7));
    ASSERT_EQ(run("render -q " + file.string()).code, 0);
    const std::string script = std::string(VOLCAST_SOURCE) + "/scripts/slurm/render-array.sbatch";
    const std::string command = "cd " + dir_.string() + " && VOLCAST=" + volcast_cli() +
                                " timeout 300 sbatch --wait --array=0-2 " + script + " " + file.string() + " -q -o " +
                                (dir_ / "out" / "slurm" / "f_%02d.exr").string() + " > sbatch.log 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << "sbatch failed; see " << (dir_ / "sbatch.log");
    std::size_t frames = 0;
    for (const auto& entry : fs::directory_iterator(dir_ / "out" / "slurm")) {
        ++frames;
        const fs::path single = dir_ / "out" / "single" / entry.path().filename();
        EXPECT_EQ(read_pixels(entry.path()), read_pixels(single)) << entry.path();
        auto a = OIIO::ImageInput::open(entry.path().string());
        auto b = OIIO::ImageInput::open(single.string());
        ASSERT_TRUE(a && b);
        EXPECT_EQ(a->spec().get_string_attribute("volcast:scene_hash"),
                  b->spec().get_string_attribute("volcast:scene_hash"));
    }
    EXPECT_EQ(frames, 7u) << "the array's three tasks together render every frame once";
}

TEST_F(Cli, GnuParallelShardsEqualOneProcessBitForBit) {
    if (std::system("parallel --version > /dev/null 2>&1") != 0) {
        std::fprintf(stderr,
                     "\n*** GNU PARALLEL TEST NOT RUN: parallel is not installed (Debian package parallel). ***\n\n");
        GTEST_SKIP() << "GNU parallel is not installed (scripts/install-deps.sh installs it)";
    }
    const auto file = write("orbit.json", orbit_scene("out/single/f_%02d.exr", 5));
    ASSERT_EQ(run("render -q " + file.string()).code, 0);
    const std::string command = "parallel --will-cite " + std::string(volcast_cli()) + " render -q " + file.string() +
                                " --shard {}/3 -o " + (dir_ / "out" / "parallel" / "f_%02d.exr").string() +
                                " ::: 0 1 2 > " + (dir_ / "parallel.log").string() + " 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << "see " << (dir_ / "parallel.log");
    std::size_t frames = 0;
    for (const auto& entry : fs::directory_iterator(dir_ / "out" / "parallel")) {
        ++frames;
        EXPECT_EQ(read_pixels(entry.path()), read_pixels(dir_ / "out" / "single" / entry.path().filename()))
            << entry.path();
    }
    EXPECT_EQ(frames, 5u);
}

namespace {

std::string read_bytes(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A raw volume whose name is an image name: raw files may be called anything.
std::string raw_volume(const std::string& file) {
    return R"({"file": ")" + file + R"(", "dims": [8, 8, 8], "type": "uint8"})";
}

}  // namespace

// Every way an output can name an input is refused before anything is written (exit 2, both named),
// and the input is left as it was: compared by file identity, so links do not slip through.
TEST_F(Cli, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
    const std::vector<unsigned char> voxels(8 * 8 * 8, 200);
    const fs::path volume = write_raw("vol.exr", voxels);
    const std::string volume_bytes = read_bytes(volume);
    fs::create_symlink(volume, dir_ / "link.exr");
    fs::create_hard_link(volume, dir_ / "hard.exr");

    struct Case {
        std::string what;
        std::string scene_name, scene_text, args;
        std::vector<std::string> needles;
    };
    const std::string plain = scene(raw_volume("vol.exr"), "out/frame.exr");
    const std::vector<Case> cases = {
        {"output.path is the raw volume",
         "a.json",
         scene(raw_volume("vol.exr"), "vol.exr"),
         "",
         {"output.path", "the volume file", "vol.exr", "(the same file)"}},
        {"output.path reaches the volume through a symlink",
         "a.json",
         scene(raw_volume("vol.exr"), "link.exr"),
         "",
         {"output.path", "link.exr", "the volume file", "symbolic link"}},
        {"-o is the volume", "a.json", plain, "-o " + volume.string(), {"--output", "the volume file"}},
        {"-o is the volume through a hard link",
         "a.json",
         plain,
         "-o " + (dir_ / "hard.exr").string(),
         {"--output", "hard.exr", "the volume file", "vol.exr", "hard link"}},
        {"-o is the scene file",
         "scene.png",
         plain,
         "-o " + (dir_ / "scene.png").string(),
         {"--output", "the scene file", "scene.png"}},
        {"frame 1 of a pattern is the volume",
         "a.json",
         orbit_scene("f_%d.exr", 3, raw_volume("f_1.exr")),
         "",
         {"frame 1 of output.path", "f_%d.exr", "the volume file", "f_1.exr"}},
        {"frame 1 of -o's pattern is the volume",
         "a.json",
         orbit_scene("out/f_%d.exr", 3, raw_volume("f_1.exr")),
         "-o " + (dir_ / "f_%d.exr").string(),
         {"frame 1 of --output", "the volume file"}},
        {"--stats is the scene file",
         "a.json",
         plain,
         "--stats " + (dir_ / "a.json").string(),
         {"--stats", "the scene file", "a.json"}},
        {"--stats is the scene file by a relative detour",
         "a.json",
         plain,
         "--stats " + (dir_ / "out" / ".." / "a.json").string(),
         {"--stats", "the scene file"}},
        {"--stats is the volume", "a.json", plain, "--stats " + volume.string(), {"--stats", "the volume file"}},
        {"--stats is the volume through a symlink",
         "a.json",
         plain,
         "--stats " + (dir_ / "link.exr").string(),
         {"--stats", "the volume file", "symbolic link"}},
    };
    for (const auto& c : cases) {
        SCOPED_TRACE(c.what);
        if (c.what.find("frame 1") != std::string::npos) write_raw("f_1.exr", voxels);
        const std::string scene_file = write(c.scene_name, c.scene_text).string();
        const std::string scene_bytes = read_bytes(scene_file);
        const CliResult r = run("render " + scene_file + " " + c.args);
        expect_input_error(r, c.needles);
        EXPECT_NE(r.output.find("would overwrite"), std::string::npos) << r.output;
        EXPECT_EQ(read_bytes(volume), volume_bytes) << "the volume is unchanged";
        EXPECT_EQ(read_bytes(scene_file), scene_bytes) << "the scene is unchanged";
        if (c.what.find("frame 1") != std::string::npos) {
            EXPECT_EQ(read_bytes(dir_ / "f_1.exr"), volume_bytes);
            EXPECT_FALSE(fs::exists(dir_ / "f_0.exr")) << "no frame was written before the refusal";
        }
        EXPECT_TRUE(out_is_empty()) << "nothing was written";
        EXPECT_TRUE(fs::is_symlink(dir_ / "link.exr"));
    }
    // Outputs that only resemble inputs render: a name in another folder, a volume never read.
    const auto fine = write("fine.json", plain);
    EXPECT_EQ(run("render -q " + fine.string() + " -o " + (dir_ / "out" / "vol.exr").string() + " --stats " +
                  (dir_ / "out" / "stats.jsonl").string())
                  .code,
              0);
    EXPECT_EQ(read_bytes(volume), volume_bytes);
}

// --stats naming one of the frames it reports would be replaced by that frame (or the other way round).
TEST_F(Cli, StatsNamingAFrameIsRefused) {
    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 3));
    expect_input_error(run("render " + file.string() + " --stats " + (dir_ / "out" / "f_2.exr").string()),
                       {"--stats", "frame 2 of output.path", "same file"});
    EXPECT_TRUE(out_is_empty());
}

// A file no format recognises gets the registry's verdict, with every format's reason, not the raw
// loader's complaint about dims; a NIfTI file is known by its content whatever its name.
TEST_F(Cli, AnUnknownVolumeFormatSaysWhatIsSupported) {
    write("head.mrc", std::string("\x40\0\0\0\x40\0\0\0", 8) + "a cryo-EM map (MRC), which volcast does not read");
    const auto file = write("s.json", scene(R"({"file": "head.mrc"})"));
    const CliResult r = run("render " + file.string());
    expect_input_error(
        r, {"s.json", "/volume", "head.mrc: unsupported volume format", "not NIfTI-1", "not NRRD", "not MetaImage",
            "not raw",
            "Supported: NIfTI-1 (.nii, .nii.gz), NIfTI-2 (.nii, .nii.gz), Analyze 7.5 (.hdr), NRRD (.nrrd, .nhdr), "
            "MetaImage (.mha, .mhd), OpenVDB (.vdb), DICOM (.dcm), raw (.raw), image stack (a folder of"});
    EXPECT_EQ(r.output.find("a raw file needs its dims"), std::string::npos) << r.output;
    EXPECT_TRUE(out_is_empty());
    expect_input_error(run("validate " + file.string()), {"unsupported volume format"});
}

// volcast info: the Colin27 head through the same loaders as render, as text and as JSON.
TEST_F(Cli, InfoDrawsTheHistogramWithTheScenesTransferFunction) {
    const std::string head = "/usr/share/mricron/templates/ch2.nii.gz";
    const fs::path plot = dir_ / "hist.png";
    const CliResult r =
        run("info " + head + " --histogram " + plot.string() + " --tf " + VOLCAST_SCENES + "/head.json");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("256 bins over 0 .. 254"), std::string::npos) << r.output;
    auto in = OIIO::ImageInput::open(plot.string());
    ASSERT_TRUE(in);
    const int w = in->spec().width, h = in->spec().height;
    EXPECT_EQ(w, 512);
    EXPECT_EQ(h, 228);  // the plot, a gap, the TF's colour band
    std::vector<unsigned char> px(std::size_t(w) * std::size_t(h) * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
    auto at = [&](int x, int y) { return &px[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4]; };
    // Bars rise from the bottom of the plot where the head's values are; the band ends in the TF's white.
    EXPECT_GT(at(100, 190)[0], at(100, 5)[0]) << "a bar at value ~50";
    EXPECT_GT(at(510, 220)[0], 200);
    // Without a plot there is nothing to draw a TF on; the plot is a PNG.
    expect_input_error(run("info " + head + " --tf " + std::string(VOLCAST_SCENES) + "/head.json"), {"--tf"});
    expect_input_error(run("info " + head + " --histogram " + (dir_ / "h.exr").string()), {"is a PNG"});
    expect_input_error(run("info " + head + " --histogram " + plot.string() + " --tf " + (dir_ / "none.json").string()),
                       {"none.json", "not found"});
}

TEST_F(Cli, InfoDescribesAVolumeFile) {
    const std::string head = "/usr/share/mricron/templates/ch2.nii.gz";
    const CliResult text = run("info " + head);
    ASSERT_EQ(text.code, 0) << text.output;
    EXPECT_NE(text.output.find("NIfTI-1, 181x217x181 uint8, spacing 1 x 1 x 1"), std::string::npos) << text.output;
    EXPECT_NE(text.output.find("percentiles 1 / 50 / 99"), std::string::npos) << text.output;
    EXPECT_NE(text.output.find("histogram, 32 bins, log scale"), std::string::npos) << text.output;

    const CliResult json = run("info --json " + head);
    ASSERT_EQ(json.code, 0) << json.output;
    const std::string& j = json.output;
    EXPECT_NE(j.find("\"dims\":[181,217,181]"), std::string::npos) << j;
    EXPECT_NE(j.find("\"format\":\"NIfTI-1\""), std::string::npos) << j;
    EXPECT_NE(j.find("\"percentiles\":{\"1\":"), std::string::npos) << j;
    // The counts add up to every voxel.
    const auto counts = j.find("\"counts\":[");
    ASSERT_NE(counts, std::string::npos) << j;
    std::uint64_t total = 0;
    for (std::size_t at = counts + 10; j[at] != ']';) {
        std::size_t used = 0;
        total += std::stoull(j.substr(at), &used);
        at += used;
        if (j[at] == ',') ++at;
    }
    EXPECT_EQ(total, 181u * 217u * 181u);

    write("v.nrrd", "NRRD0004\n");  // the magic alone: a NRRD, whose header says too little
    expect_input_error(run("info " + (dir_ / "v.nrrd").string()), {"v.nrrd: the NRRD header has no \"type\" field"});
    write("v.mrc", "not a volume\n");
    expect_input_error(run("info " + (dir_ / "v.mrc").string()), {"v.mrc: unsupported volume format"});
    expect_input_error(run("info " + (dir_ / "missing.nii").string()), {"missing.nii"});
}

// What render warns about before rendering, validate warns about too.
TEST_F(Cli, ValidateWarnsAsRenderDoes) {
    const auto file =
        write("s.json", scene(kBlobs, "out/frame.png", R"("width": 16, "height": 16, "aovs": ["Z", "T"])"));
    for (const std::string command : {"render", "validate"}) {
        const CliResult r = run(command + " " + file.string());
        EXPECT_EQ(r.code, 0) << r.output;
        EXPECT_NE(r.output.find("AOVs are written to EXR only"), std::string::npos) << command << ": " << r.output;
    }
}

// Scripts read devices and validate as JSON.
TEST_F(Cli, DevicesAndValidateSpeakJson) {
    const CliResult devices = run("devices --json");
    ASSERT_EQ(devices.code, 0) << devices.output;
    EXPECT_EQ(devices.output.rfind("{\"devices\":[{", 0), 0u) << devices.output;
    EXPECT_NE(devices.output.find("\"chosen\":true"), std::string::npos) << devices.output;
    const CliResult none = run("devices --json --device no-such-device-anywhere");
    EXPECT_EQ(none.code, 1) << none.output;
    EXPECT_NE(none.output.find("\"chosen\":false"), std::string::npos) << none.output;

    const auto file = write("orbit.json", orbit_scene("out/f_%d.exr", 3));
    const CliResult valid = run("validate --json " + file.string());
    ASSERT_EQ(valid.code, 0) << valid.output;
    for (const std::string part : {"\"valid\":true", "\"frames\":3", "\"mode\":\"dvr\"", "\"dims\":[24,24,24]"})
        EXPECT_NE(valid.output.find(part), std::string::npos) << part << " in " << valid.output;
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Cli, APictureTransferFunctionRendersAndIsGuardedAsAnInput) {
    // A 16x8 RGBA PNG: transparent on its left quarter, opaque and warmer further right and up.
    const fs::path picture = dir_ / "tf2d.png";
    {
        std::vector<unsigned char> px;
        for (int row = 0; row < 8; ++row)
            for (int i = 0; i < 16; ++i) {
                px.push_back(static_cast<unsigned char>(120 + 16 * (7 - row)));
                px.push_back(128);
                px.push_back(static_cast<unsigned char>(255 - 16 * (7 - row)));
                px.push_back(static_cast<unsigned char>(i < 4 ? 0 : 12 * i));
            }
        auto out = OIIO::ImageOutput::create(picture.string());
        ASSERT_TRUE(out);
        OIIO::ImageSpec spec(16, 8, 4, OIIO::TypeDesc::UINT8);
        ASSERT_TRUE(out->open(picture.string(), spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
        out->close();
    }
    auto with_output = [&](const std::string& output) {
        return R"({"volume": {"procedural": "blobs", "dims": [32, 32, 32]},
          "transfer_function": {"image": "tf2d.png", "value_range": [0, 1.2], "gradient_range": [0, 0.2],
                                "opacity_unit": 2},
          "camera": {"eye": [50, -60, 35], "target": [0, 0, 0]},
          "render": {"width": 32, "height": 32, "shading": "phong"},
          "output": {"path": ")" +
               output + R"("}})";
    };
    const CliResult ok = run("render " + write("picture.json", with_output("out/p.exr")).string());
    ASSERT_EQ(ok.code, 0) << ok.output;
    const auto px = read_pixels(dir_ / "out" / "p.exr");
    float max_alpha = 0;
    for (std::size_t i = 3; i < px.size(); i += 4) max_alpha = std::max(max_alpha, px[i]);
    EXPECT_GT(max_alpha, 0.3f) << "the blobs show through the picture's opaque columns";
    // The picture is one of the scene's inputs: no output may replace it.
    expect_input_error(run("render " + write("over.json", with_output("tf2d.png")).string()),
                       {"tf2d.png", "transfer function's image"});
    // A missing picture names the scene's key and the file.
    fs::remove(picture);
    expect_input_error(run("render " + (dir_ / "picture.json").string()), {"/transfer_function/image", "tf2d.png"});
}

// ---- volcast test: golden-image cases ----

TEST_F(Cli, TestBlessesPassesAndFailsWithDiffAndJunit) {
    const fs::path cases = dir_ / "cases";
    fs::create_directories(cases / "blobs");
    fs::create_directories(cases / "sphere");
    std::ofstream(cases / "blobs" / "scene.json") << scene(kBlobs, "image.exr", R"("width": 24, "height": 16)");
    // Two frames (the render text closes "render" and adds an "animation" beside it).
    std::ofstream(cases / "sphere" / "scene.json")
        << scene(R"({"procedural": "sphere", "dims": [16, 16, 16]})", "f_%02d.png",
                 R"("width": 16, "height": 16}, "animation": {"frames": 2, "orbit": {"degrees": 90})");
    // Nothing blessed yet: both fail, naming --update.
    const CliResult fresh = run("test " + cases.string());
    EXPECT_EQ(fresh.code, 3) << fresh.output;
    EXPECT_NE(fresh.output.find("--update"), std::string::npos) << fresh.output;
    // --update blesses every frame of every case; then both pass and leave nothing but ref/.
    const CliResult bless = run("test --update " + cases.string());
    ASSERT_EQ(bless.code, 0) << bless.output;
    EXPECT_TRUE(fs::exists(cases / "blobs" / "ref" / "image.exr"));
    EXPECT_TRUE(fs::exists(cases / "sphere" / "ref" / "f_00.png"));
    EXPECT_TRUE(fs::exists(cases / "sphere" / "ref" / "f_01.png"));
    const fs::path junit = dir_ / "report.xml";
    const CliResult pass = run("test " + cases.string() + " -j 2 --junit " + junit.string());
    ASSERT_EQ(pass.code, 0) << pass.output;
    EXPECT_NE(pass.output.find("2 of 2 case(s) passed"), std::string::npos) << pass.output;
    EXPECT_FALSE(fs::exists(cases / "blobs" / "actual")) << "a passing case leaves nothing behind";
    // A deliberately broken reference: the other case's picture in its place, and one pixel changed.
    {
        auto in = OIIO::ImageInput::open((cases / "blobs" / "ref" / "image.exr").string());
        ASSERT_TRUE(in);
        OIIO::ImageSpec spec = in->spec();
        std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
        ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
        in->close();
        px[0] += 0.25f;  // R of pixel (0, 0)
        spec.set_format(OIIO::TypeDesc::FLOAT);
        auto out = OIIO::ImageOutput::create((cases / "blobs" / "ref" / "image.exr").string());
        ASSERT_TRUE(out && out->open((cases / "blobs" / "ref" / "image.exr").string(), spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
        out->close();
    }
    const CliResult broken = run("test " + cases.string() + " --junit " + junit.string());
    EXPECT_EQ(broken.code, 3) << broken.output;
    EXPECT_NE(broken.output.find("FAIL " + (cases / "blobs").string()), std::string::npos) << broken.output;
    EXPECT_NE(broken.output.find("PASS " + (cases / "sphere").string()), std::string::npos) << broken.output;
    EXPECT_NE(broken.output.find("max 0.25"), std::string::npos) << broken.output;
    EXPECT_TRUE(fs::exists(cases / "blobs" / "diff" / "image.png")) << "the difference picture is kept";
    EXPECT_TRUE(fs::exists(cases / "blobs" / "actual" / "image.exr")) << "and what was rendered";
    // The JUnit XML parses and names the failing case.
    pugi::xml_document report;
    ASSERT_TRUE(report.load_file(junit.c_str())) << "JUnit XML that parses";
    const pugi::xml_node suite = report.child("testsuites").child("testsuite");
    EXPECT_STREQ(suite.attribute("tests").value(), "2");
    EXPECT_STREQ(suite.attribute("failures").value(), "1");
    std::vector<std::string> failed;
    for (const pugi::xml_node c : suite.children("testcase"))
        if (c.child("failure")) failed.push_back(c.attribute("name").value());
    EXPECT_EQ(failed, std::vector<std::string>{(cases / "blobs").string()});
    // --update blesses the current output, and the case passes again.
    ASSERT_EQ(run("test --update " + (cases / "blobs").string()).code, 0);
    EXPECT_EQ(run("test " + cases.string()).code, 0);
    EXPECT_FALSE(fs::exists(cases / "blobs" / "diff"));
}

TEST_F(Cli, TestHonoursToleranceAndRefusesBadInput) {
    const fs::path c = dir_ / "case";
    fs::create_directories(c);
    std::ofstream(c / "scene.json") << scene(kBlobs, "image.exr", R"("width": 16, "height": 16)");
    ASSERT_EQ(run("test --update " + c.string()).code, 0);
    // A reference off by 1e-3 everywhere fails at the default threshold and passes at fail 2e-3.
    {
        auto in = OIIO::ImageInput::open((c / "ref" / "image.exr").string());
        OIIO::ImageSpec spec = in->spec();
        std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
        in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data());
        in->close();
        for (float& v : px) v += 1e-3f;
        spec.set_format(OIIO::TypeDesc::FLOAT);
        auto out = OIIO::ImageOutput::create((c / "ref" / "image.exr").string());
        out->open((c / "ref" / "image.exr").string(), spec);
        out->write_image(OIIO::TypeDesc::FLOAT, px.data());
        out->close();
    }
    EXPECT_EQ(run("test " + c.string()).code, 3);
    std::ofstream(c / "tolerance.json") << R"({"fail": 2e-3, "channels": ["R", "G", "B", "A"]})";
    const CliResult loose = run("test " + c.string());
    EXPECT_EQ(loose.code, 0) << loose.output;
    std::ofstream(c / "tolerance.json") << R"({"fial": 1})";
    const CliResult typo = run("test " + c.string());
    EXPECT_EQ(typo.code, 3) << typo.output;
    EXPECT_NE(typo.output.find("tolerance.json: /fial: unknown key"), std::string::npos) << typo.output;
    expect_input_error(run("test " + (dir_ / "nowhere").string()), {"nowhere", "not a folder"});
    fs::create_directories(dir_ / "empty");
    expect_input_error(run("test " + (dir_ / "empty").string()), {"no scene.json"});
}

TEST_F(Cli, ToleranceChoosesEachFramesStepAndShardsStillMatchOneRun) {
    std::string text = orbit_scene("out/all/f_%d.exr", 4);
    const std::string small = R"("width": 24, "height": 16)";
    text.replace(text.find(small), small.size(), R"("width": 48, "height": 40, "tolerance": 0.002)");
    const auto file = write("tolerance.json", text);
    const fs::path stats = dir_ / "stats.jsonl";
    const CliResult all = run("render -v " + file.string() + " --stats " + stats.string());
    ASSERT_EQ(all.code, 0) << all.output;
    EXPECT_NE(all.output.find("frame 0: step "), std::string::npos)
        << "-v says what step each frame took: " << all.output;
    EXPECT_NE(all.output.find("for a tolerance of 0.002"), std::string::npos) << all.output;
    std::ifstream lines(stats);
    std::size_t frames = 0;
    for (std::string line; std::getline(lines, line); ++frames) {
        const auto j = nlohmann::json::parse(line);
        EXPECT_LE(j["error"]["rms"].get<double>(), 0.002) << line;
        EXPECT_GE(j["step"].get<double>(), 1.0 / 16.0) << line;
        EXPECT_LE(j["step"].get<double>(), 4.0) << line;
    }
    EXPECT_EQ(frames, 4u);
    // Under a tolerance the march takes adaptive steps, and the frame's header says so.
    EXPECT_NE(all.output.find("adaptive steps"), std::string::npos) << all.output;
    {
        auto in = OIIO::ImageInput::open((dir_ / "out" / "all" / "f_0.exr").string());
        ASSERT_TRUE(in);
        const std::string settings = in->spec().get_string_attribute("volcast:settings");
        EXPECT_NE(settings.find(R"("adaptive_steps":true)"), std::string::npos) << settings;
    }
    // Each frame's step depends on that frame alone: a shard renders what the single run did, bit for bit.
    const CliResult shard =
        run("render -q " + file.string() + " --shard 1/2 -o " + (dir_ / "out" / "shard" / "f_%d.exr").string());
    ASSERT_EQ(shard.code, 0) << shard.output;
    for (const char* name : {"f_1.exr", "f_3.exr"})
        EXPECT_TRUE(!read_pixels(dir_ / "out" / "shard" / name).empty() &&
                    read_pixels(dir_ / "out" / "shard" / name) == read_pixels(dir_ / "out" / "all" / name))
            << name;

    // Given with a step, the tolerance is refused: one of them decides.
    const CliResult both = run("render " + file.string() + " --set render.step=0.5");
    EXPECT_EQ(both.code, 2) << both.output;
    EXPECT_NE(both.output.find("/render/tolerance: give render.step or render.tolerance, not both"), std::string::npos)
        << both.output;
}
