// NIfTI and Analyze files written by nibabel (Debian's python3-nibabel), an independent writer, at test
// time: NIfTI-1 and -2, gzipped, .hdr/.img pairs, Analyze 7.5, 4-D, and frames stated by sform or qform.
// Each renders bit for bit as the same voxels written raw by numpy, turned as the file's frame says.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "e2e/cli_support.h"

namespace volcast::e2e {
namespace {

// Debian's interpreter, whose dist-packages hold nibabel (a python3 earlier on PATH may not).
constexpr const char* kPython = "/usr/bin/python3";

// Writes every file the tests read: the volume v[i, j, k] (int16, 20x16x12) as raw (x fastest) and
// through nibabel, and the raw voxels each frame should turn it into.
constexpr const char* kWriter = R"PY(
import sys, numpy as np, nibabel as nib
out = sys.argv[1]
i, j, k = np.meshgrid(np.arange(20), np.arange(16), np.arange(12), indexing="ij")
v = ((i * 7 + j * 3 + k * 11) % 300 - 50).astype(np.int16)
def raw(name, a):
    a.T.tofile(f"{out}/{name}")  # the transpose in C order: x fastest
spacing = np.diag([1.5, 2.0, 2.5, 1.0])
raw("v.raw", v)
nib.save(nib.Nifti1Image(v, spacing), f"{out}/n1.nii")
nib.save(nib.Nifti2Image(v, spacing), f"{out}/n2.nii")
nib.save(nib.Nifti1Image(v, spacing), f"{out}/n1.nii.gz")
nib.save(nib.Nifti1Pair(v, spacing), f"{out}/pair.hdr")
nib.save(nib.AnalyzeImage(v, spacing), f"{out}/analyze.hdr")
# Voxel i toward the subject's left (LAS): placed, x runs reversed.
las = np.diag([-1.5, 2.0, 2.5, 1.0])
nib.save(nib.Nifti1Image(v, las), f"{out}/las.nii")
raw("las.raw", v[::-1, :, :])
# The same frame in the qform alone.
q = nib.Nifti1Image(v, None)
q.set_qform(las, code=1)
q.set_sform(None, code=0)
nib.save(q, f"{out}/qform.nii")
# Voxel i along world y, j along world x: placed, the volume is transposed.
swap = np.array([[0, 2.0, 0, 0], [1.5, 0, 0, 0], [0, 0, 2.5, 0], [0, 0, 0, 1]])
nib.save(nib.Nifti1Image(v, swap), f"{out}/swap.nii")
raw("swap.raw", v.transpose(1, 0, 2))
# LAS again, voxel 0 at (30, -12.5, 7): the box's centre at (15.75, 2.5, 20.75), in the sform and in the qform.
moved = las.copy()
moved[:3, 3] = [30, -12.5, 7]
nib.save(nib.Nifti1Image(v, moved), f"{out}/moved.nii")
q = nib.Nifti1Image(v, None)
q.set_qform(moved, code=1)
q.set_sform(None, code=0)
nib.save(q, f"{out}/moved-qform.nii")
# Turned 30 degrees about z (oblique: no axis-aligned frame is it), voxel 0 at (30, -12.5, 7).
c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
oblique = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) @ spacing
oblique[:3, 3] = [30, -12.5, 7]
nib.save(nib.Nifti1Image(v, oblique), f"{out}/oblique.nii")
# A 4-D series: volume t is v + 10 t.
nib.save(nib.Nifti1Image(np.stack([v + 10 * t for t in range(3)], axis=3).astype(np.int16), spacing),
         f"{out}/series.nii")
raw("series2.raw", (v + 20).astype(np.int16))
# A statistical map: float32, NaN outside a ball.
ball = (i - 10.0) ** 2 + (j - 8.0) ** 2 + (k - 6.0) ** 2 < 30
nib.save(nib.Nifti1Image(np.where(ball, (v + 60) / 300.0, np.nan).astype(np.float32), spacing), f"{out}/map.nii")
)PY";

class Nibabel : public Cli {
protected:
    void SetUp() override {
        Cli::SetUp();
        write("writer.py", kWriter);
        const int code = std::system(
            (std::string(kPython) + " " + (dir_ / "writer.py").string() + " " + dir_.string() + " 2>&1").c_str());
        ASSERT_EQ(code, 0) << "nibabel writer (python3-nibabel, scripts/debian-packages.txt)";
    }
    std::vector<float> render(const std::string& volume,
                              const std::string& camera = R"({"frame": "auto", "view": "front"})") {
        return render_frame(R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[-50, 0, 0, 0, 0], [100, 1, 0.5, 0.2, 0.3], [249, 1, 1, 1, 0.9]], "opacity_unit": 4},
          "camera": )" + camera +
                                R"(, "render": {"width": 32, "height": 24},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            32, 24);
    }
    std::vector<float> raw(const std::string& file, const std::string& dims, const std::string& spacing) {
        return render(R"({"file": ")" + file + R"(", "dims": )" + dims + R"(, "type": "int16", "spacing": )" + spacing +
                      "}");
    }
};

TEST_F(Nibabel, EveryKindOfFileRendersAsItsVoxelsRaw) {
    const std::vector<float> want = raw("v.raw", "[20, 16, 12]", "[1.5, 2, 2.5]");
    ASSERT_FALSE(want.empty());
    for (const char* file : {"n1.nii", "n2.nii", "n1.nii.gz", "pair.hdr", "analyze.hdr"})
        EXPECT_EQ(render(std::string(R"({"file": ")") + file + R"("})"), want) << file;
    EXPECT_EQ(render(R"({"file": "series.nii", "index": 2})"), raw("series2.raw", "[20, 16, 12]", "[1.5, 2, 2.5]"));
    const CliResult info = run("info " + (dir_ / "n2.nii").string());
    EXPECT_NE(info.output.find("NIfTI-2, 20x16x12 int16, spacing 1.5 x 2 x 2.5"), std::string::npos) << info.output;
}

TEST_F(Nibabel, FramesTurnTheVoxelsAsTheyState) {
    const std::vector<float> las = raw("las.raw", "[20, 16, 12]", "[1.5, 2, 2.5]");
    ASSERT_FALSE(las.empty());
    EXPECT_EQ(render(R"({"file": "las.nii"})"), las) << "sform";
    EXPECT_EQ(render(R"({"file": "qform.nii"})"), las) << "qform";
    EXPECT_NE(las, raw("v.raw", "[20, 16, 12]", "[1.5, 2, 2.5]")) << "the flip shows from the front";
    EXPECT_EQ(render(R"({"file": "las.nii", "placement": "centred"})"), raw("v.raw", "[20, 16, 12]", "[1.5, 2, 2.5]"));
    EXPECT_EQ(render(R"({"file": "swap.nii"})"), raw("swap.raw", "[16, 20, 12]", "[2, 1.5, 2.5]"));
    EXPECT_NE(run("info " + (dir_ / "las.nii").string()).output.find("orientation LAS"), std::string::npos);
}

TEST_F(Nibabel, OriginsPlaceTheBoxWhereTheFileSays) {
    // Seen from the same world camera, the moved box is the centred one seen from the camera moved by minus
    // its centre, (15.75, 2.5, 20.75): voxel 0 at the file's (30, -12.5, 7) and the LAS axes' half spans.
    const std::string world = R"({"eye": [25.75, -87.5, 40.75], "target": [16.75, 4.5, 19.75], "fov_y": 40})";
    const std::string local = R"({"eye": [10, -90, 20], "target": [1, 2, -1], "fov_y": 40})";
    const std::vector<float> want = render(R"({"file": "las.raw", "dims": [20, 16, 12], "type": "int16",
                                                "spacing": [1.5, 2, 2.5]})",
                                           local);
    ASSERT_FALSE(want.empty());
    EXPECT_EQ(render(R"({"file": "moved.nii"})", world), want) << "sform";
    EXPECT_EQ(render(R"({"file": "moved-qform.nii"})", world), want) << "qform";
    EXPECT_NE(render(R"({"file": "moved.nii"})", local), want) << "the move shows";
    // Centred, the file's frame and origin are both left alone: the voxels as stored, around the origin.
    EXPECT_EQ(render(R"({"file": "moved.nii", "placement": "centred"})", local),
              render(R"({"file": "v.raw", "dims": [20, 16, 12], "type": "int16", "spacing": [1.5, 2, 2.5]})", local));
    const CliResult info = run("info " + (dir_ / "moved.nii").string());
    EXPECT_NE(info.output.find("the box centred at [15.75, 2.5, 20.75], voxel 0 at [30, -12.5, 7]"), std::string::npos)
        << info.output;
}

TEST_F(Nibabel, AStatisticalMapsNaNsAreTransparentOrAValue) {
    // MinIP of a map whose outside is NaN: with "transparent" a ray that meets only NaN shows the background,
    // one through the ball its lowest value; with "nan": 0 every ray sees the 0 outside.
    const auto minip = [&](const std::string& nan) {
        return render_frame(R"({"volume": {"file": "map.nii", "nan": )" + nan + R"(},
          "transfer_function": {"points": [[0, 0.2, 0.4, 1, 1], [1.2, 1, 0.3, 0.1, 1]]},
          "camera": {"frame": "auto", "view": "front"}, "render": {"width": 32, "height": 24, "mode": "minip"},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            32, 24);
    };
    const std::vector<float> transparent = minip(R"("transparent")"), zero = minip("0");
    ASSERT_EQ(transparent.size(), 32u * 24u * 4u);
    ASSERT_EQ(zero.size(), transparent.size());
    // Rays that meet the box: with 0 each shows the TF at 0; with "transparent" those meeting only NaN show
    // the background and the others a value of the ball, above 0.
    std::size_t only_nan = 0, ball = 0;
    for (std::size_t i = 0; i < zero.size(); i += 4) {
        if (zero[i + 3] == 0.0f) continue;  // the box is not in this pixel
        EXPECT_EQ(std::vector<float>(zero.begin() + std::ptrdiff_t(i), zero.begin() + std::ptrdiff_t(i + 4)),
                  (std::vector<float>{0.2f, 0.4f, 1, 1}));
        if (transparent[i + 3] == 0.0f) {
            ++only_nan;
        } else {
            ++ball;
            EXPECT_GT(transparent[i], 0.2f);
        }
    }
    EXPECT_GT(only_nan, 20u);
    EXPECT_GT(ball, 20u);

    // info counts the NaN voxels apart from the values' figures.
    const CliResult info = run("info " + (dir_ / "map.nii").string());
    EXPECT_EQ(info.code, 0) << info.output;
    EXPECT_NE(info.output.find(" of 3840 voxels are NaN, in none of these figures"), std::string::npos) << info.output;
    EXPECT_EQ(info.output.find("values 0 .."), std::string::npos) << "NaN is not a value: " << info.output;

    // Without "nan" the map is refused, naming both ways; a word other than "transparent" at its key.
    write("map.json",
          R"({"volume": {"file": "map.nii"}, "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]},
      "camera": {"eye": [0, -100, 0], "target": [0, 0, 0]}, "output": {"path": "out/m.png"}})");
    CliResult r = run("render -q " + (dir_ / "map.json").string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("\"transparent\" shows nothing where they are"), std::string::npos) << r.output;
    r = run("render -q " + (dir_ / "map.json").string() + R"( --set 'volume.nan="clear"')");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("/volume/nan"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(R"(or "transparent", got "clear")"), std::string::npos) << r.output;
}

TEST_F(Nibabel, AnObliqueFrameTurnsTheBox) {
    // The box turned 30 degrees about z and moved: seen from a world camera, it is the stored voxels seen
    // from that camera brought into the box's frame, R^T (x - centre), to the float rounding of the file's
    // stored frame (float32 cosines).
    const double c = std::cos(std::numbers::pi / 6), s = std::sin(std::numbers::pi / 6);
    auto to_box = [&](glm::dvec3 d) { return glm::dvec3(c * d.x + s * d.y, -s * d.x + c * d.y, d.z); };
    const glm::dvec3 half_span(1.5 * 9.5, 2.0 * 7.5, 2.5 * 5.5);
    const glm::dvec3 centre = glm::dvec3(30, -12.5, 7) + glm::dvec3(c * half_span.x - s * half_span.y,
                                                                    s * half_span.x + c * half_span.y, half_span.z);
    auto camera = [](glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up) {
        char text[320];
        std::snprintf(text, sizeof text,
                      R"({"eye": [%.17g, %.17g, %.17g], "target": [%.17g, %.17g, %.17g], "up": [%.17g, %.17g, %.17g],
                          "fov_y": 40})",
                      eye.x, eye.y, eye.z, target.x, target.y, target.z, up.x, up.y, up.z);
        return std::string(text);
    };
    const glm::dvec3 eye = centre + glm::dvec3(40, -80, 30), target = centre + glm::dvec3(1, 2, -1), up(0, 0.3, 1);
    const std::string raw = R"({"file": "v.raw", "dims": [20, 16, 12], "type": "int16", "spacing": [1.5, 2, 2.5]})";
    const std::vector<float> want = render(raw, camera(to_box(eye - centre), to_box(target - centre), to_box(up)));
    const std::vector<float> placed = render(R"({"file": "oblique.nii"})", camera(eye, target, up));
    ASSERT_EQ(placed.size(), want.size());
    ASSERT_FALSE(want.empty());
    double worst = 0.0, turned = 0.0;
    const std::vector<float> unturned = render(raw, camera(eye - centre, target - centre, up));
    for (std::size_t i = 0; i < want.size(); ++i) {
        worst = std::max(worst, double(std::abs(placed[i] - want[i])));
        turned = std::max(turned, double(std::abs(unturned[i] - want[i])));
    }
    EXPECT_LT(worst, 1e-3) << "the turned box, as its frame says";
    EXPECT_GT(turned, 0.05) << "the turn shows";
    // A crop box is axis-aligned in the world: refused on a turned box, naming the key.
    const CliResult crop = run("render -q " + write("crop.json", R"({"volume": {"file": "oblique.nii"},
        "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}, "camera": {"frame": "auto"},
        "render": {"width": 8, "height": 8, "crop": {"min": [0, 0, 0], "max": [40, 40, 40]}},
        "output": {"path": "out/c.exr"}})")
                                                  .string());
    EXPECT_EQ(crop.code, 2) << crop.output;
    EXPECT_NE(crop.output.find("/render/crop"), std::string::npos) << crop.output;
}

}  // namespace
}  // namespace volcast::e2e
