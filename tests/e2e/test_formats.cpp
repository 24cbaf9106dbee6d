// End-to-end: NRRD files written by Teem's unu and MetaImage files by ITK (independent tools), and
// MetaImage files written here from the format's text, each rendered against the same voxels as raw:
// bit-identical images; and malformed files of both formats refused with exit 2, naming the file and the
// problem.
#include <OpenImageIO/imageio.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "e2e/cli_support.h"

namespace {

using volcast::e2e::Cli;
using volcast::e2e::CliResult;
using volcast::e2e::run;
namespace fs = std::filesystem;

constexpr int kX = 20, kY = 16, kZ = 12;

std::vector<std::int16_t> ramp() {
    std::vector<std::int16_t> v;
    v.reserve(std::size_t(kX) * kY * kZ);
    for (int k = 0; k < kZ; ++k)
        for (int j = 0; j < kY; ++j)
            for (int i = 0; i < kX; ++i) v.push_back(std::int16_t((i * 7 + j * 3 + k * 11) % 300 - 50));
    return v;
}

// An asymmetric volume for the orientation tests: a block of 200 on the +i side only.
std::vector<std::int16_t> block() {
    std::vector<std::int16_t> voxels(std::size_t(kX) * kY * kZ, 0);
    for (int k = 3; k < 9; ++k)
        for (int j = 4; j < 12; ++j)
            for (int i = 13; i < 18; ++i) voxels[std::size_t(i + kX * (j + kY * k))] = 200;
    return voxels;
}

std::vector<char> as_bytes(const std::vector<std::int16_t>& v, bool big_endian = false) {
    std::vector<char> out(v.size() * 2);
    std::memcpy(out.data(), v.data(), out.size());
    if (big_endian)
        for (std::size_t i = 0; i < out.size(); i += 2) std::swap(out[i], out[i + 1]);
    return out;
}

std::vector<char> deflated(const std::vector<char>& bytes) {
    uLongf size = compressBound(uLong(bytes.size()));
    std::vector<char> out(size);
    compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(bytes.data()),
              uLong(bytes.size()), 6);
    out.resize(size);
    return out;
}

class Formats : public Cli {
protected:
    fs::path put(const std::string& name, const std::string& text, const std::vector<char>& data = {}) {
        std::ofstream out(dir_ / name, std::ios::binary);
        out << text;
        out.write(data.data(), std::streamsize(data.size()));
        return dir_ / name;
    }
    // The image of `volume` (a scene's "volume" object) under one camera and TF, as float RGBA.
    std::vector<float> render(const std::string& volume) {
        return render_frame(R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[-50, 0, 0, 0, 0], [100, 1, 0.5, 0.2, 0.3], [249, 1, 1, 1, 0.9]], "opacity_unit": 4},
          "camera": {"frame": "auto", "view": "iso"}, "render": {"width": 32, "height": 24},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            32, 24);
    }
    // The front view of the orientation tests' block (value 200) in `file`, 40x30 float RGBA.
    std::vector<float> front_view(const std::string& file, const std::string& placement = "file") {
        const std::string scene = R"({"volume": {"file": ")" + file + R"(", "placement": ")" + placement + R"("},
          "transfer_function": {"points": [[0, 0, 0, 0, 0], [200, 1, 0.6, 0.3, 0.8]], "opacity_unit": 8},
          "camera": {"frame": "auto", "view": "front"}, "render": {"width": 40, "height": 30},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})";
        const CliResult r = run("render -q " + write("o.json", scene).string());
        EXPECT_EQ(r.code, 0) << r.output;
        return volcast::e2e::read_rgba(dir_ / "out/f.exr", 40, 30);
    }
    std::vector<float> raw_reference() {
        write_raw("v.raw", ramp());
        return render(R"({"file": "v.raw", "dims": [20, 16, 12], "type": "int16", "spacing": [1.5, 2, 2.5]})");
    }
    void unu(const std::string& args) {
        const int code = std::system(("cd " + dir_.string() + " && teem-unu " + args + " 2>&1").c_str());
        ASSERT_EQ(code, 0) << "teem-unu " << args;
    }
};

std::string file_volume(const std::string& name) { return R"({"file": ")" + name + R"("})"; }

TEST_F(Formats, NrrdFromTeemRendersAsItsRawVoxels) {
    const std::vector<float> reference = raw_reference();
    ASSERT_FALSE(reference.empty());
    unu("make -i v.raw -t short -s 20 16 12 -sp 1.5 2 2.5 -e raw -en little -o a.nrrd");
    unu("save -i a.nrrd -e gzip -f nrrd -o gz.nrrd");
    unu("save -i a.nrrd -e raw -en big -f nrrd -o big.nrrd");
    unu("save -i a.nrrd -e gzip -f nrrd -o detached.nhdr");
    unu("save -i a.nrrd -e bzip2 -f nrrd -o bz2.nrrd");
    unu("axinsert -i a.nrrd -a 0 -o four.nrrd");
    for (const std::string name : {"a.nrrd", "gz.nrrd", "big.nrrd", "detached.nhdr", "bz2.nrrd", "four.nrrd"}) {
        SCOPED_TRACE(name);
        EXPECT_EQ(render(file_volume(name)), reference);
    }
    const CliResult info = run("info " + (dir_ / "gz.nrrd").string());
    EXPECT_NE(info.output.find("NRRD, 20x16x12 int16, spacing 1.5 x 2 x 2.5"), std::string::npos) << info.output;
}

TEST_F(Formats, NanVoxelsBecomeTheValueTheSceneGives) {
    // A statistical map's NaN outside the brain: refused by default, with the way out named; with
    // "nan": 7.5 the image is that of the same volume with 7.5 written in their place. Infinity stays an
    // error.
    std::vector<float> voxels;
    for (const std::int16_t v : ramp()) voxels.push_back(float(v));
    std::vector<float> with_nan = voxels;
    for (std::size_t i = 0; i < with_nan.size(); i += 7) {
        with_nan[i] = std::numeric_limits<float>::quiet_NaN();
        voxels[i] = 7.5f;
    }
    write_raw("nan.raw", with_nan);
    write_raw("filled.raw", voxels);
    const std::string layout = R"("dims": [20, 16, 12], "type": "float32", "spacing": [1.5, 2, 2.5])";
    const std::vector<float> filled = render(R"({"file": "filled.raw", )" + layout + "}");
    ASSERT_FALSE(filled.empty());
    EXPECT_EQ(render(R"({"file": "nan.raw", "nan": 7.5, )" + layout + "}"), filled);
    const fs::path scene = write("n.json", R"({"volume": {"file": "nan.raw", )" + layout + R"(},
      "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "out/n.png"}})");
    CliResult r = run("render -q " + scene.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(
                  "549 of 3840 voxels are NaN or infinite; the first is at (0, 0, 0), linear index 0 (\"nan\" in the "
                  "scene's volume: a value replaces NaN voxels, \"transparent\" shows nothing where they are)"),
              std::string::npos)
        << r.output;
    with_nan[3] = std::numeric_limits<float>::infinity();
    write_raw("nan.raw", with_nan);
    r = run("render -q " + scene.string() + " --set volume.nan=0");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("1 of 3840 voxels are NaN or infinite; the first is at (3, 0, 0)"), std::string::npos)
        << r.output;
}

TEST_F(Formats, NoFrameReplacesADetachedDataFile) {
    // The data file of an .nhdr (named like a frame, as nothing forbids) is an input: a frame onto it is
    // refused before anything is read or written.
    put("voxels.png", "", as_bytes(ramp()));
    put("d.nhdr",
        "NRRD0004\ntype: short\ndimension: 3\nsizes: 20 16 12\nendian: little\nencoding: raw\ndata file: "
        "voxels.png\n\n");
    const auto before = fs::file_size(dir_ / "voxels.png");
    const fs::path scene = write("d.json", R"({"volume": {"file": "d.nhdr"},
      "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "voxels.png"}})");
    const CliResult r = run("render -q " + scene.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("voxels.png would overwrite a file the volume reads"), std::string::npos) << r.output;
    EXPECT_EQ(fs::file_size(dir_ / "voxels.png"), before);
}

TEST_F(Formats, MetaImageRendersAsItsRawVoxels) {
    const std::vector<float> reference = raw_reference();
    const std::string head =
        "ObjectType = Image\nNDims = 3\nDimSize = 20 16 12\nElementType = MET_SHORT\n"
        // ITK's LPS directions of voxel axes along +R, +A, +S: the raw file's world axes.
        "ElementSpacing = 1.5 2 2.5\nOffset = 0 0 0\nTransformMatrix = -1 0 0 0 -1 0 0 0 1\n";
    put("local.mha", head + "BinaryData = True\nBinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n",
        as_bytes(ramp()));
    put("big.mha", head + "BinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n", as_bytes(ramp(), true));
    const std::vector<char> packed = deflated(as_bytes(ramp()));
    put("zlib.mha",
        head + "CompressedData = True\nCompressedDataSize = " + std::to_string(packed.size()) +
            "\nElementDataFile = LOCAL\n",
        packed);
    put("detached.raw", "", as_bytes(ramp()));
    put("detached.mhd", head + "ElementDataFile = detached.raw\n");
    for (const std::string name : {"local.mha", "big.mha", "zlib.mha", "detached.mhd"}) {
        SCOPED_TRACE(name);
        EXPECT_EQ(render(file_volume(name)), reference);
    }
}

// MetaImage as ITK writes it: plastimatch (Debian) converts with ITK's own MetaIO writer, an independent
// implementation of the format.
TEST_F(Formats, MetaImageFromItkRendersAsItsRawVoxels) {
    const std::vector<float> reference = raw_reference();
    ASSERT_FALSE(reference.empty());
    unu("make -i v.raw -t short -s 20 16 12 -sp 1.5 2 2.5 -e raw -en little -o a.nrrd");
    const auto plastimatch = [&](const std::string& args) {
        const int code =
            std::system(("cd " + dir_.string() + " && plastimatch convert " + args + " >/dev/null 2>&1").c_str());
        ASSERT_EQ(code, 0) << "plastimatch convert " << args;
    };
    plastimatch("--input a.nrrd --output-img local.mha");
    plastimatch("--input a.nrrd --output-img detached.mhd");
    plastimatch("--input a.nrrd --output-img float.mha --output-type float");
    // ITK states the identity TransformMatrix, LPS: in voxel axes ("centred") each is the raw volume.
    for (const std::string name : {"local.mha", "detached.mhd"}) {
        SCOPED_TRACE(name);
        EXPECT_EQ(render(R"({"file": ")" + name + R"(", "placement": "centred"})"), reference);
    }
    std::vector<float> values;
    for (const std::int16_t v : ramp()) values.push_back(float(v));
    write_raw("float.raw", values);
    EXPECT_EQ(render(R"({"file": "float.mha", "placement": "centred"})"),
              render(R"({"file": "float.raw", "dims": [20, 16, 12], "type": "float32", "spacing": [1.5, 2, 2.5]})"));

    // A frame ITK carries over from a NRRD's space directions renders as the NRRD does.
    put("o.nhdr",
        "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 20 16 12\n"
        "space directions: (-1.5,0,0) (0,2,0) (0,0,2.5)\nendian: little\nencoding: raw\ndata file: v.raw\n");
    plastimatch("--input o.nhdr --output-img oriented.mha");
    const std::vector<float> placed = render(file_volume("oriented.mha"));
    EXPECT_EQ(placed, render(file_volume("o.nhdr")));
    EXPECT_NE(placed, reference);
}

void expect_refused(const CliResult& r, const std::string& file, const std::string& problem) {
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(problem), std::string::npos) << "want '" << problem << "' in: " << r.output;
}

TEST_F(Formats, MalformedFilesAreRefusedWithoutAllocatingWhatTheyClaim) {
    const std::string nrrd = "NRRD0004\ntype: short\ndimension: 3\nendian: little\n";
    const std::vector<char> voxels = as_bytes(ramp());
    auto info = [&](const fs::path& file) { return run("info " + file.string()); };
    // Truncated data; a header claiming far more than the file; sizes that are not sizes.
    expect_refused(info(put("cut.nrrd", nrrd + "sizes: 20 16 12\nencoding: raw\n\n",
                            std::vector<char>(voxels.begin(), voxels.begin() + 1000))),
                   "cut.nrrd", "need 7680 bytes of data here, the file has 1000");
    expect_refused(info(put("huge.nrrd", nrrd + "sizes: 1000 1000 1000\nencoding: gzip\n\n", deflated(voxels))),
                   "huge.nrrd",
                   "the compressed data decompresses to 7680 bytes, but the header's voxels need 2000000000");
    expect_refused(info(put("huge-raw.nrrd", nrrd + "sizes: 1000 1000 1000\nencoding: raw\n\n", voxels)),
                   "huge-raw.nrrd", "need 2000000000 bytes of data here, the file has 7680");
    expect_refused(info(put("negative.nrrd", nrrd + "sizes: 20 -16 12\nencoding: raw\n\n", voxels)), "negative.nrrd",
                   "each size must be a whole number >= 1");
    expect_refused(
        info(put("overflow.nrrd", nrrd + "sizes: 4000000000 4000000000 4000000000\nencoding: raw\n\n", voxels)),
        "overflow.nrrd", "overflow.nrrd");
    // A stream that inflates beyond what the header's voxels need.
    expect_refused(info(put("bomb.nrrd", nrrd + "sizes: 2 2 2\nencoding: gzip\n\n", deflated(voxels))), "bomb.nrrd",
                   "decompresses beyond the 16 bytes");
    // Detached names that escape the header's folder, or are no file.
    put("../outside.raw", "", voxels);
    expect_refused(info(put("up.nhdr", nrrd + "sizes: 20 16 12\nencoding: raw\ndata file: ../outside.raw\n")),
                   "up.nhdr", "\"..\" would leave the header's folder");
    expect_refused(info(put("abs.nhdr", nrrd + "sizes: 20 16 12\nencoding: raw\ndata file: /dev/zero\n")), "abs.nhdr",
                   "an absolute path");
    fs::create_symlink("/dev/zero", dir_ / "zero.raw");
    expect_refused(info(put("link.nhdr", nrrd + "sizes: 20 16 12\nencoding: raw\ndata file: zero.raw\n")), "link.nhdr",
                   "not a regular file");
    expect_refused(info(put("nofield.nrrd", "NRRD0004\ntype: short\n\n")), "nofield.nrrd", "no \"dimension\" field");
    const std::string mha = "ObjectType = Image\nNDims = 3\nElementType = MET_SHORT\n";
    expect_refused(info(put("cut.mha", mha + "DimSize = 20 16 12\nElementDataFile = LOCAL\n",
                            std::vector<char>(voxels.begin(), voxels.begin() + 100))),
                   "cut.mha", "the file has 100");
    expect_refused(info(put("bomb.mha", mha + "DimSize = 2 2 2\nCompressedData = True\nElementDataFile = LOCAL\n",
                            deflated(voxels))),
                   "bomb.mha", "decompresses beyond");
    expect_refused(info(put("up.mhd", mha + "DimSize = 20 16 12\nElementDataFile = ../outside.raw\n")), "up.mhd",
                   "would leave the header's folder");
    expect_refused(info(put("list.mhd", mha + "DimSize = 20 16 12\nElementDataFile = LIST\n")), "list.mhd",
                   "a list or pattern");
    fs::remove(dir_ / "../outside.raw");
}

TEST_F(Formats, AnUnknownFormatListsTheKnownOnes) {
    const CliResult r = run("info " + put("x.mrc", "not a volume\n").string());
    EXPECT_EQ(r.code, 2) << r.output;
    for (const char* known : {"unsupported volume format", "NIfTI-1 (.nii, .nii.gz)", "NIfTI-2 (.nii, .nii.gz)",
                              "NRRD (.nrrd, .nhdr)", "MetaImage (.mha, .mhd)", "OpenVDB (.vdb)", "raw (.raw)"})
        EXPECT_NE(r.output.find(known), std::string::npos) << known << " in: " << r.output;
}

TEST_F(Formats, NiftiOrientationMirrorsAsTheFrameSays) {
    // An asymmetric volume: a bright block on the +i side only.
    const std::vector<std::int16_t> voxels = block();
    volcast::e2e::write_nifti_int16(dir_ / "ras.nii", kX, kY, kZ, 4, voxels, 4.0f);
    volcast::e2e::write_nifti_int16(dir_ / "las.nii", kX, kY, kZ, 4, voxels, -4.0f);
    EXPECT_NE(run("info " + (dir_ / "las.nii").string()).output.find("orientation LAS"), std::string::npos);
    const auto ras = front_view("ras.nii", "file"), las = front_view("las.nii", "file");
    ASSERT_EQ(ras.size(), las.size());
    // Seen from the front, the subject's left is the image's right: LAS data mirrors left to right.
    double most = 0.0, covered = 0.0;
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 4; ++c) {
                const float a = ras[std::size_t(((y * 40) + x) * 4 + c)],
                            b = las[std::size_t(((y * 40) + 39 - x) * 4 + c)];
                most = std::max(most, double(std::abs(a - b)));
                if (c == 3) covered += a;
            }
    EXPECT_LT(most, 1e-4) << "mirrored exactly, but for the last bits of the pixel grid";
    EXPECT_GT(covered, 20.0) << "the block shows";
    // And not symmetric by itself: the two are different pictures.
    EXPECT_NE(ras, las);
    // placement "centred" takes voxel axes as world axes: both files look alike, as before.
    EXPECT_EQ(front_view("ras.nii", "centred"), front_view("las.nii", "centred"));

    // The one-line render places the volume as the scene it prints does: the same pixels, bit for bit.
    auto one_line = [&](const std::string& file, const std::string& output) {
        const std::string sizes = " render.width=40 render.height=30 output.pixel_type=\"float\"";
        const CliResult r = run("render -q " + (dir_ / file).string() + " --view front -o " + (dir_ / output).string() +
                                " --set" + sizes);
        EXPECT_EQ(r.code, 0) << r.output;
        const CliResult printed = run("scene " + (dir_ / file).string() + " --view front");
        EXPECT_EQ(printed.code, 0) << printed.output;
        const fs::path scene = write("printed.json", printed.output);
        const CliResult again = run("render -q " + scene.string() + " --set output.path=\"" +
                                    (dir_ / ("s_" + output)).string() + "\"" + sizes);
        EXPECT_EQ(again.code, 0) << again.output;
        std::vector<float> px(40 * 30 * 4), from_scene(40 * 30 * 4);
        auto in = OIIO::ImageInput::open((dir_ / output).string());
        auto in_scene = OIIO::ImageInput::open((dir_ / ("s_" + output)).string());
        if (!in || !in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data())) px.clear();
        if (!in_scene || !in_scene->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, from_scene.data()))
            from_scene.clear();
        EXPECT_EQ(px, from_scene) << file;
        return px;
    };
    const auto quick_ras = one_line("ras.nii", "q_ras.exr"), quick_las = one_line("las.nii", "q_las.exr");
    ASSERT_FALSE(quick_ras.empty());
    EXPECT_NE(quick_ras, quick_las) << "the one-line render turns the LAS file too";
}

TEST_F(Formats, AFourDimensionalNiftiRendersTheVolumeItsIndexPicks) {
    // Three volumes of the ramp, each shifted by 100 * t.
    std::vector<std::int16_t> series, third;
    for (int t = 0; t < 3; ++t)
        for (const std::int16_t v : ramp()) {
            series.push_back(std::int16_t(v + 100 * t));
            if (t == 2) third.push_back(std::int16_t(v + 100 * t));
        }
    volcast::e2e::write_nifti_int16(dir_ / "series.nii", kX, kY, kZ, 2, series);
    {  // dim[0] = 4, dim[4] = 3
        std::fstream f(dir_ / "series.nii", std::ios::in | std::ios::out | std::ios::binary);
        const std::int16_t rank = 4, volumes = 3;
        f.seekp(40);
        f.write(reinterpret_cast<const char*>(&rank), 2);
        f.seekp(48);
        f.write(reinterpret_cast<const char*>(&volumes), 2);
    }
    volcast::e2e::write_nifti_int16(dir_ / "third.nii", kX, kY, kZ, 2, third);
    EXPECT_EQ(render(R"({"file": "series.nii", "index": 2})"), render(file_volume("third.nii")));
    const fs::path scene = write("series.json", R"({"volume": {"file": "series.nii"},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}, "camera": {"frame": "auto"},
      "output": {"path": "out/x.png"}})");
    expect_refused(run("validate " + scene.string()), "series.nii", "\"index\" picks the one to render, from 0 to 2");
    expect_refused(run("validate " + scene.string() + " --set volume.index=3"), "series.nii",
                   "index 3 is past the file's 3 volumes");
    expect_refused(run("validate " + write("third.json", R"({"volume": {"file": "third.nii", "index": 1},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}, "camera": {"frame": "auto"},
      "output": {"path": "out/x.png"}})")
                                         .string()),
                   "third.nii", "a 3-D file: 0 only");
    const CliResult info = run("info --json --index 2 " + (dir_ / "series.nii").string());
    EXPECT_NE(info.output.find("\"min\":150.0"), std::string::npos) << info.output;
}

}  // namespace

TEST_F(Formats, NrrdAndMetaImageOrientationIsTheFramesAsNiftisIs) {
    // The asymmetric block of the NIfTI test, as NRRD and MetaImage files that state their frames in LPS
    // (ITK's and Slicer's space) or RAS: each renders exactly as the NIfTI with the same RAS frame.
    const std::vector<std::int16_t> voxels = block();
    volcast::e2e::write_nifti_int16(dir_ / "ras.nii", kX, kY, kZ, 4, voxels, 4.0f);
    volcast::e2e::write_nifti_int16(dir_ / "las.nii", kX, kY, kZ, 4, voxels, -4.0f);
    const std::vector<char> bytes = as_bytes(voxels);
    const std::string sizes = std::to_string(kX) + " " + std::to_string(kY) + " " + std::to_string(kZ);
    auto nrrd = [&](const std::string& name, const std::string& space, const std::string& directions) {
        std::string text = "NRRD0004\ntype: short\ndimension: 3\nsizes: " + sizes + "\nspace: " + space +
                           "\nspace directions: " + directions + "\nencoding: raw\nendian: little\n\n";
        text.append(bytes.begin(), bytes.end());
        write(name, text);
    };
    auto mha = [&](const std::string& name, const std::string& matrix) {
        std::string text = "ObjectType = Image\nNDims = 3\nTransformMatrix = " + matrix +
                           "\nElementSpacing = 4 4 4\nDimSize = " + sizes +
                           "\nElementType = MET_SHORT\nElementDataFile = LOCAL\n";
        text.append(bytes.begin(), bytes.end());
        write(name, text);
    };
    nrrd("ras-as-lps.nrrd", "left-posterior-superior", "(-4,0,0) (0,-4,0) (0,0,4)");
    nrrd("las.nrrd", "right-anterior-superior", "(-4,0,0) (0,4,0) (0,0,4)");
    nrrd("scanner.nrrd", "scanner-xyz", "(-4,0,0) (0,4,0) (0,0,4)");
    mha("ras.mha", "-1 0 0 0 -1 0 0 0 1");
    mha("las.mha", "1 0 0 0 -1 0 0 0 1");
    EXPECT_NE(run("info " + (dir_ / "ras-as-lps.nrrd").string()).output.find("orientation RAS"), std::string::npos);
    EXPECT_NE(run("info " + (dir_ / "las.mha").string()).output.find("orientation LAS"), std::string::npos);
    EXPECT_NE(run("info " + (dir_ / "scanner.nrrd").string()).output.find("orientation voxel axes"), std::string::npos)
        << "scanner-xyz says nothing of the subject";

    const auto ras = front_view("ras.nii"), las = front_view("las.nii");
    ASSERT_FALSE(ras.empty());
    ASSERT_NE(ras, las) << "the block is not symmetric";
    EXPECT_EQ(front_view("ras-as-lps.nrrd"), ras);
    EXPECT_EQ(front_view("ras.mha"), ras);
    EXPECT_EQ(front_view("las.nrrd"), las);
    EXPECT_EQ(front_view("las.mha"), las);
    EXPECT_EQ(front_view("scanner.nrrd"), front_view("ras.nii", "centred")) << "no frame: voxel axes are world axes";

    // Axes that span no volume are refused, naming the field.
    nrrd("flat.nrrd", "left-posterior-superior", "(4,0,0) (0,4,0) (4,4,0)");
    const CliResult flat = run("info " + (dir_ / "flat.nrrd").string());
    EXPECT_EQ(flat.code, 2) << flat.output;
    EXPECT_NE(flat.output.find("space directions"), std::string::npos) << flat.output;
}

TEST_F(Formats, NrrdSpaceOriginAndMetaImageOffsetMoveTheBox) {
    // Both in LPS, voxel 0 at (-10, 20, 30): RAS (10, -20, 30), the RAS axes' half spans beyond it. Seen from
    // one world camera, each is the frame-only file seen from the camera moved by minus that centre.
    const std::vector<char> bytes = as_bytes(block());
    const std::string sizes = std::to_string(kX) + " " + std::to_string(kY) + " " + std::to_string(kZ);
    auto nrrd = [&](const std::string& name, const std::string& origin) {
        std::string text = "NRRD0004\ntype: short\ndimension: 3\nsizes: " + sizes +
                           "\nspace: left-posterior-superior\nspace directions: (-4,0,0) (0,-4,0) (0,0,4)\n" + origin +
                           "encoding: raw\nendian: little\n\n";
        text.append(bytes.begin(), bytes.end());
        write(name, text);
    };
    nrrd("frame.nrrd", "");
    nrrd("moved.nrrd", "space origin: (-10,20,30)\n");
    std::string mha =
        "ObjectType = Image\nNDims = 3\nTransformMatrix = -1 0 0 0 -1 0 0 0 1\nOffset = -10 20 30\n"
        "ElementSpacing = 4 4 4\nDimSize = " +
        sizes + "\nElementType = MET_SHORT\nElementDataFile = LOCAL\n";
    mha.append(bytes.begin(), bytes.end());
    write("moved.mha", mha);

    const glm::dvec3 centre = glm::dvec3(10, -20, 30) + 2.0 * glm::dvec3(kX - 1, kY - 1, kZ - 1);
    auto seen = [&](const std::string& file, glm::dvec3 shift) {
        const glm::dvec3 eye = glm::dvec3(30, -160, 50) + shift, target = glm::dvec3(2, 3, -4) + shift;
        char camera[256];
        std::snprintf(camera, sizeof camera, R"({"eye": [%.17g, %.17g, %.17g], "target": [%.17g, %.17g, %.17g]})",
                      eye.x, eye.y, eye.z, target.x, target.y, target.z);
        return render_frame(R"({"volume": {"file": ")" + file + R"("},
          "transfer_function": {"points": [[0, 0, 0, 0, 0], [200, 1, 0.6, 0.3, 0.8]], "opacity_unit": 8},
          "camera": )" + camera +
                                R"(, "render": {"width": 40, "height": 30},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            40, 30);
    };
    const std::vector<float> want = seen("frame.nrrd", glm::dvec3(0.0));
    ASSERT_FALSE(want.empty());
    EXPECT_EQ(seen("moved.nrrd", centre), want);
    EXPECT_EQ(seen("moved.mha", centre), want);
    EXPECT_NE(seen("moved.nrrd", glm::dvec3(0.0)), want) << "the move shows";
}

TEST_F(Formats, NiftiTwoRendersAsTheSameNiftiOne) {
    // NIfTI-2 (int64 dims, double reals, another layout) of the same voxels, spacing and frame as a
    // NIfTI-1: the same pictures, bit for bit, its 4-D series included.
    const std::vector<std::int16_t> voxels = block();
    volcast::e2e::write_nifti_int16(dir_ / "las1.nii", kX, kY, kZ, 4, voxels, -4.0f);
    volcast::e2e::write_nifti2_int16(dir_ / "las2.nii", kX, kY, kZ, 4, voxels, -4.0);
    const CliResult info = run("info " + (dir_ / "las2.nii").string());
    EXPECT_NE(info.output.find("NIfTI-2, 20x16x12 int16, spacing 4 x 4 x 4"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("orientation LAS"), std::string::npos) << info.output;
    const auto one = front_view("las1.nii");
    ASSERT_FALSE(one.empty());
    EXPECT_EQ(front_view("las2.nii"), one);

    std::vector<std::int16_t> third;
    for (const std::int16_t v : ramp()) third.push_back(std::int16_t(v + 200));
    volcast::e2e::write_nifti2_int16(dir_ / "series2.nii", kX, kY, kZ, 2, ramp(), std::nullopt, 3);
    volcast::e2e::write_nifti_int16(dir_ / "third.nii", kX, kY, kZ, 2, third);
    EXPECT_EQ(render(R"({"file": "series2.nii", "index": 2})"), render(file_volume("third.nii")));

    // Malformed headers are refused at their field, in NIfTI-2's offsets.
    const auto patched = [&](const std::string& name, std::size_t at, const auto value) {
        volcast::e2e::write_nifti2_int16(dir_ / name, kX, kY, kZ, 2, ramp());
        std::fstream f(dir_ / name, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(std::streamoff(at));
        f.write(reinterpret_cast<const char*>(&value), sizeof value);
        return (dir_ / name).string();
    };
    struct Bad {
        std::string file;
        const char* says;
    };
    for (const Bad& bad : {Bad{patched("offset.nii", 168, std::int64_t{352}), "byte 168: vox_offset is 352"},
                           Bad{patched("dim.nii", 24, std::int64_t{-5}), "byte 24: dim[1] is -5"},
                           Bad{patched("huge.nii", 24, std::int64_t{1} << 62), "byte 24: dim[1] is"},
                           Bad{patched("spacing.nii", 112, 0.0), "byte 112: pixdim[1] is 0"},
                           Bad{patched("magic.nii", 8, std::int32_t{0}), "byte 4: magic is"}}) {
        const CliResult r = run("info " + bad.file);
        EXPECT_EQ(r.code, 2) << bad.file << ": " << r.output;
        EXPECT_NE(r.output.find(bad.says), std::string::npos) << bad.file << ": " << r.output;
    }
}

TEST_F(Formats, ANiftiPairRendersAsTheSingleFile) {
    // The .hdr/.img pair (magic "ni1", voxels from vox_offset 0 of the .img) of the LAS block renders as
    // the single .nii does, bit for bit; a missing or short .img is named.
    const std::vector<std::int16_t> voxels = block();
    volcast::e2e::write_nifti_int16(dir_ / "las.nii", kX, kY, kZ, 4, voxels, -4.0f);
    std::ifstream single(dir_ / "las.nii", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(single)), std::istreambuf_iterator<char>());
    std::string header = bytes.substr(0, 352), image = bytes.substr(352);
    std::memcpy(header.data() + 344, "ni1", 4);
    const float zero = 0.0f;
    std::memcpy(header.data() + 108, &zero, 4);  // vox_offset: the voxels start the .img
    write("pair.hdr", header);
    write("pair.img", image);
    EXPECT_NE(run("info " + (dir_ / "pair.hdr").string()).output.find("NIfTI-1, 20x16x12 int16"), std::string::npos);
    const auto one = front_view("las.nii");
    ASSERT_FALSE(one.empty());
    EXPECT_EQ(front_view("pair.hdr"), one);

    write("short.hdr", header);
    write("short.img", image.substr(0, 100));
    const CliResult short_image = run("info " + (dir_ / "short.hdr").string());
    EXPECT_EQ(short_image.code, 2) << short_image.output;
    EXPECT_NE(short_image.output.find("short.img: file is 100 bytes"), std::string::npos) << short_image.output;
    write("alone.hdr", header);
    const CliResult alone = run("info " + (dir_ / "alone.hdr").string());
    EXPECT_EQ(alone.code, 2) << alone.output;
    EXPECT_NE(alone.output.find("alone.img, which does not exist"), std::string::npos) << alone.output;

    // An Analyze 7.5 pair: the same header without a magic, and no orientation (its bytes 252.. are
    // other fields, here the NIfTI's sform, which must not be read): the block in voxel axes, as the
    // NIfTI placed "centred".
    std::memset(header.data() + 344, 0, 4);
    write("analyze.hdr", header);
    write("analyze.img", image);
    const CliResult info = run("info " + (dir_ / "analyze.hdr").string());
    EXPECT_NE(info.output.find("Analyze 7.5, 20x16x12 int16"), std::string::npos) << info.output;
    EXPECT_EQ(front_view("analyze.hdr"), front_view("las.nii", "centred"));
    EXPECT_NE(front_view("analyze.hdr"), one);
}

namespace volcast::e2e {
namespace {

TEST_F(Formats, ARegionAndADownsampleRenderAsTheVolumeTheyMake) {
    // What the scene's region and downsample make of the ramp, written out by the test, renders the same.
    const std::vector<std::int16_t> voxels = ramp();
    write_raw("v.raw", voxels);
    const std::string raw = R"("file": "v.raw", "dims": [20, 16, 12], "type": "int16", "spacing": [1.5, 2, 2.5])";
    std::vector<std::int16_t> cropped;
    for (int k = 1; k < 11; ++k)
        for (int j = 3; j < 13; ++j)
            for (int i = 2; i < 17; ++i) cropped.push_back(voxels[std::size_t(i + kX * (j + kY * k))]);
    write_raw("cropped.raw", cropped);
    const std::vector<float> region = render("{" + raw + R"(, "region": [[2, 3, 1], [17, 13, 11]]})");
    ASSERT_FALSE(region.empty());
    EXPECT_EQ(region,
              render(R"({"file": "cropped.raw", "dims": [15, 10, 10], "type": "int16", "spacing": [1.5, 2, 2.5]})"));

    // 20x16x12 in blocks of 3: 7x6x4, the last blocks along each axis partial (2, 1 and 0 voxels short).
    std::vector<float> means;
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 7; ++i) {
                double sum = 0;
                int n = 0;
                for (int z = 3 * k; z < std::min(kZ, 3 * k + 3); ++z)
                    for (int y = 3 * j; y < std::min(kY, 3 * j + 3); ++y)
                        for (int x = 3 * i; x < std::min(kX, 3 * i + 3); ++x, ++n)
                            sum += voxels[std::size_t(x + kX * (y + kY * z))];
                means.push_back(float(sum / n));
            }
    write_raw("means.raw", means);
    const std::vector<float> downsampled = render("{" + raw + R"(, "downsample": 3})");
    ASSERT_FALSE(downsampled.empty());
    EXPECT_EQ(downsampled,
              render(R"({"file": "means.raw", "dims": [7, 6, 4], "type": "float32", "spacing": [4.5, 6, 7.5]})"));
    EXPECT_NE(downsampled, region);

    // A region past the dims names the key and the dims; an empty one is refused as the scene is read.
    const fs::path past = write("past.json", R"({"volume": {)" + raw + R"(, "region": [[0, 0, 0], [21, 16, 12]]},
      "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "out/p.png"}})");
    CliResult r = run("render -q " + past.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("/volume/region: region [[0, 0, 0], [21, 16, 12]] reaches past the volume's dims 20x16x12"),
              std::string::npos)
        << r.output;
    r = run("render -q " + past.string() + " --set volume.region=[[4,0,0],[4,16,12]]");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("/volume/region/1/0: the region's end must be past its begin"), std::string::npos)
        << r.output;
    EXPECT_TRUE(out_is_empty());
}

TEST_F(Formats, AVolumeLongerThanTheDevicesImagesOnTwoAxesRenders) {
    // 4100 x 4100 x 2 float32 (134 MB): past lavapipe's 4096 texels per 3-D image axis along x and y, well
    // within its memory. It goes to the device in 2 x 2 chunks side by side along z, and renders: blocks of
    // 512 voxels alternate 20 and 220, so seen from above the frame shows both. (Floats: an 8- or 16-bit
    // volume's DVR on a CPU device reads its corner texels from a texel buffer, which no image limit cuts.)
    constexpr std::int64_t n = 4100;
    std::vector<float> voxels(std::size_t(n * n * 2));
    for (std::int64_t k = 0; k < 2; ++k)
        for (std::int64_t j = 0; j < n; ++j)
            for (std::int64_t i = 0; i < n; ++i)
                voxels[std::size_t(i + n * (j + n * k))] = ((i / 512 + j / 512) % 2) ? 220 : 20;
    write_raw("wide.raw", voxels);
    const fs::path scene =
        write("wide.json", R"({"volume": {"file": "wide.raw", "dims": [4100, 4100, 2], "type": "float32"},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [255, 1, 0.8, 0.5, 1]], "opacity_unit": 0.5},
      "camera": {"frame": "auto", "view": "top"}, "render": {"width": 32, "height": 32},
      "output": {"path": "out/f.exr", "pixel_type": "float"}})");
    const CliResult r = run("-v render " + scene.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("in 4 chunks (split along x and y, side by side along z)"), std::string::npos) << r.output;
    const std::vector<float> px = read_rgba(dir_ / "out/f.exr", 32, 32);
    ASSERT_EQ(px.size(), 32u * 32u * 4u);
    float lo = 1.0f, hi = 0.0f;
    for (std::size_t i = 3; i < px.size(); i += 4)
        if (px[i] > 0.0f) lo = std::min(lo, px[i]), hi = std::max(hi, px[i]);
    EXPECT_GT(hi, 2.0f * lo) << "both kinds of block show";
    EXPECT_GT(lo, 0.0f);
}

TEST_F(Formats, AVolumeTheDeviceCannotHoldIsRefusedOnceItsHeaderIsRead) {
    // A gzipped NIfTI whose header claims 16385x16385x63 uint8 voxels (15.8 GiB, within the host's limit;
    // 63 GiB as the device's float32 texture, and longer than any device's 3-D images on two axes) and
    // holds a few: refused before a voxel is read (else its short stream would be the error), naming the
    // file and its dims; where memory is what it lacks, also what would fit.
    write_nifti_int16(dir_ / "huge.nii", 4, 4, 4, 1.0f, std::vector<std::int16_t>(64, 7));
    {
        std::fstream f(dir_ / "huge.nii", std::ios::binary | std::ios::in | std::ios::out);
        const std::int16_t dims[3] = {16385, 16385, 63};
        f.seekp(42);
        f.write(reinterpret_cast<const char*>(dims), sizeof dims);
        const std::int16_t uint8_code[2] = {2, 8};  // datatype, bitpix
        f.seekp(70);
        f.write(reinterpret_cast<const char*>(uint8_code), sizeof uint8_code);
    }
    ASSERT_EQ(std::system(("gzip -f " + (dir_ / "huge.nii").string()).c_str()), 0);
    const fs::path scene = write("huge.json", R"({"volume": {"file": "huge.nii.gz"},
      "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "out/h.png"}})");
    const auto expect_refused_for_size = [](const CliResult& r, const std::string& what) {
        EXPECT_EQ(r.code, 1) << r.output;
        EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
        if (r.output.find("voxels need") != std::string::npos) {
            EXPECT_NE(r.output.find("\"downsample\": "), std::string::npos) << r.output;
            EXPECT_NE(r.output.find("\"region\": [["), std::string::npos) << r.output;
        } else {
            EXPECT_NE(r.output.find("exceed the 3-D image limit on more than one axis"), std::string::npos) << r.output;
        }
    };
    CliResult r = run("render -q " + scene.string());
    expect_refused_for_size(r, "huge.nii.gz: ");
    EXPECT_NE(r.output.find("16385x16385x63"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("file ends"), std::string::npos) << r.output;

    // A generated volume likewise, before it is generated (15 slices: 15 GiB on the host, within its limit).
    r = run("render -q " + scene.string() + " --unset volume.file --set volume.procedural=blobs " +
            "volume.dims=[16385,16385,15]");
    expect_refused_for_size(r, "procedural:blobs: ");
    EXPECT_TRUE(out_is_empty());
}

// Slices of `voxels` (kX x kY x kZ, x fastest) written by OpenImageIO as `type` images, slice k to
// name(k); row 0 of each picture is the largest y.
template <class T>
void write_slices(const std::vector<T>& voxels, OIIO::TypeDesc type, const std::function<fs::path(int)>& name) {
    for (int k = 0; k < kZ; ++k) {
        std::vector<T> picture;
        for (int row = 0; row < kY; ++row)
            for (int i = 0; i < kX; ++i) picture.push_back(voxels[std::size_t(i + kX * (kY - 1 - row + kY * k))]);
        auto out = OIIO::ImageOutput::create(name(k).string());
        ASSERT_TRUE(out) << name(k);
        ASSERT_TRUE(out->open(name(k).string(), OIIO::ImageSpec(kX, kY, 1, type))) << out->geterror();
        ASSERT_TRUE(out->write_image(type, picture.data())) << out->geterror();
        out->close();
    }
}

TEST_F(Formats, ImageStacksRenderAsTheirRawVoxels) {
    // The ramp as 16-bit TIFF slices in a folder, named 1..12 (natural order, not 1, 10, 11, 12, 2 ...), as
    // 8-bit PNGs by a %03d pattern, and as float TIFFs: each renders as the same voxels in a raw file.
    const std::vector<float> reference = raw_reference();
    ASSERT_FALSE(reference.empty());
    fs::create_directories(dir_ / "tif16");
    write_slices(ramp(), OIIO::TypeDesc::INT16,
                 [&](int k) { return dir_ / "tif16" / ("slice" + std::to_string(k + 1) + ".tif"); });
    const std::string spacing = R"(, "spacing": [1.5, 2, 2.5]})";
    EXPECT_EQ(render(R"({"file": "tif16")" + spacing), reference);

    std::vector<std::uint8_t> bytes;
    for (const std::int16_t v : ramp()) bytes.push_back(std::uint8_t((v + 50) * 255 / 299));
    write_raw("bytes.raw", bytes);
    fs::create_directories(dir_ / "png");
    write_slices(bytes, OIIO::TypeDesc::UINT8, [&](int k) {
        char name[32];
        std::snprintf(name, sizeof name, "p_%03d.png", k + 7);  // a pattern may start anywhere
        return dir_ / "png" / name;
    });
    const std::vector<float> from_bytes =
        render(R"({"file": "bytes.raw", "dims": [20, 16, 12], "type": "uint8", "spacing": [1.5, 2, 2.5]})");
    ASSERT_FALSE(from_bytes.empty());
    EXPECT_EQ(render(R"({"file": "png/p_%03d.png")" + spacing), from_bytes);

    std::vector<float> floats;
    for (const std::int16_t v : ramp()) floats.push_back(float(v) * 0.75f);
    write_raw("floats.raw", floats);
    fs::create_directories(dir_ / "float");
    write_slices(floats, OIIO::TypeDesc::FLOAT,
                 [&](int k) { return dir_ / "float" / ("f" + std::to_string(k) + ".tiff"); });
    const std::vector<float> from_floats =
        render(R"({"file": "floats.raw", "dims": [20, 16, 12], "type": "float32", "spacing": [1.5, 2, 2.5]})");
    EXPECT_EQ(render(R"({"file": "float")" + spacing), from_floats);

    const CliResult info = run("info " + (dir_ / "png/p_%03d.png").string());
    EXPECT_NE(info.output.find("image stack, 20x16x12 uint8"), std::string::npos) << info.output;

    // No frame may replace a slice.
    const fs::path scene = write("onto.json", R"({"volume": {"file": "png/p_%03d.png"},
      "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "png/p_009.png"}})");
    const auto before = fs::file_size(dir_ / "png/p_009.png");
    const CliResult onto = run("render -q " + scene.string());
    EXPECT_EQ(onto.code, 2) << onto.output;
    EXPECT_NE(onto.output.find("would overwrite a file the volume reads"), std::string::npos) << onto.output;
    EXPECT_EQ(fs::file_size(dir_ / "png/p_009.png"), before);
    // Nor become one: a new name the pattern matches (p_019.png, the next slice), or a slice-named file in
    // a folder stack (the same folder read as one). A name the stack would pass over (p_19.png, an .exr)
    // is fine.
    const auto render_into = [&](const std::string& volume, const std::string& output) {
        return run("render -q " + write("into.json", R"({"volume": {"file": ")" + volume + R"("},
          "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"},
          "render": {"width": 8, "height": 8}, "output": {"path": ")" +
                                                         output + R"("}})")
                                      .string());
    };
    for (const auto& [volume, output] :
         {std::pair{"png/p_%03d.png", "png/p_019.png"}, std::pair{"png", "png/render.png"}}) {
        const CliResult r = render_into(volume, output);
        EXPECT_EQ(r.code, 2) << output << ": " << r.output;
        EXPECT_NE(r.output.find("would become a slice of the volume"), std::string::npos) << r.output;
        EXPECT_FALSE(fs::exists(dir_ / output)) << output;
    }
    for (const auto& [volume, output] :
         {std::pair{"png", "png/render.exr"}, std::pair{"png/p_%03d.png", "png/p_19.png"}}) {
        const CliResult r = render_into(volume, output);
        EXPECT_EQ(r.code, 0) << output << ": " << r.output;
    }
}

TEST_F(Formats, MalformedImageStacksAreRefusedNamingTheSlice) {
    fs::create_directories(dir_ / "s");
    write_slices(ramp(), OIIO::TypeDesc::INT16, [&](int k) { return dir_ / "s" / ("s" + std::to_string(k) + ".tif"); });
    const auto stack_render = [&](const std::string& file) {
        const fs::path scene = write("stack.json", R"({"volume": {"file": ")" + file + R"("},
          "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "camera": {"frame": "auto"}, "output": {"path": "out/s.png"}})");
        return run("render -q " + scene.string());
    };
    // A gap in a pattern's numbers.
    fs::rename(dir_ / "s/s5.tif", dir_ / "s5.tif");
    expect_refused(stack_render("s/s%d.tif"), "s/s%d.tif", "slice 5 is missing");
    // A slice of another size, named.
    {
        auto out = OIIO::ImageOutput::create("tif");
        const std::vector<std::int16_t> small(4 * 4, 3);
        ASSERT_TRUE(out->open((dir_ / "s/s5.tif").string(), OIIO::ImageSpec(4, 4, 1, OIIO::TypeDesc::INT16)));
        out->write_image(OIIO::TypeDesc::INT16, small.data());
        out->close();
    }
    expect_refused(stack_render("s"), "s5.tif",
                   "slice 5 is 4x4 int16; the stack's first slice (s0.tif) is 20x16 int16");
    // An RGB slice; slices of two kinds in one folder; a folder with none.
    {
        auto out = OIIO::ImageOutput::create("png");
        const std::vector<std::uint8_t> rgb(20 * 16 * 3, 9);
        ASSERT_TRUE(out->open((dir_ / "s/s5.tif").string(), OIIO::ImageSpec(20, 16, 3, OIIO::TypeDesc::UINT8)));
        out->write_image(OIIO::TypeDesc::UINT8, rgb.data());
        out->close();
    }
    expect_refused(stack_render("s"), "s5.tif", "the slice has 3 channels");
    fs::copy_file(dir_ / "s5.tif", dir_ / "s/extra.png");
    expect_refused(stack_render("s"), "/s", "mixes image kinds (1 .png, 12 .tif)");
    fs::create_directories(dir_ / "none");
    expect_refused(stack_render("none"), "/none", "holds no .tif, .tiff or .png file");
    expect_refused(stack_render("none/x_%04d.png"), "x_%04d.png", "no file matches the slice pattern");
    EXPECT_TRUE(out_is_empty());
}

}  // namespace
}  // namespace volcast::e2e
