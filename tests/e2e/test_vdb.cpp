// OpenVDB grids written by OpenVDB's own library in the test, rendered through the CLI against the same
// voxels as a dense raw file: the sparse path (brick atlas, table, constants) must give the dense image.
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/vec3.hpp>

#include "e2e/cli_support.h"

namespace volcast::e2e {
namespace {

class Vdb : public Cli {
protected:
    static void SetUpTestSuite() { openvdb::initialize(); }

    // A fog of two blobs around unaligned, partly negative coordinates, plus one active tile (an 8^3
    // constant the tree holds without a leaf) and inactive voxels of value inside leaves.
    static openvdb::FloatGrid::Ptr fog() {
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        auto acc = grid->getAccessor();
        for (int z = -11; z <= 9; ++z)
            for (int y = 3; y <= 21; ++y)
                for (int x = -5; x <= 26; ++x) {
                    const double a = std::hypot(x - 2.0, y - 10.0, z + 2.0),
                                 b = std::hypot(x - 19.0, y - 15.0, z - 3.0);
                    // Multiples of 1/64 below 16: exact in half floats too.
                    const double v = std::max(0.0, 9.0 - a) + std::max(0.0, 6.0 - b);
                    if (v > 0.0) acc.setValue(openvdb::Coord(x, y, z), float(std::round(v * 64.0) / 64.0));
                }
        acc.setValueOff(openvdb::Coord(2, 10, -2), 3.5f);  // an inactive voxel keeps its value
        grid->tree().addTile(1, openvdb::Coord(24, 0, 8), 2.0f, true);
        grid->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
        return grid;
    }

    // The grid's values over its active bounding box, x fastest, as a raw file of float32.
    template <class GridT>
    fs::path write_dense(const std::string& name, const GridT& grid, std::array<int, 3>& dims) {
        const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
        const openvdb::Coord d = box.dim();
        dims = {d[0], d[1], d[2]};
        std::vector<float> voxels;
        auto acc = grid.getConstAccessor();
        for (int z = box.min()[2]; z <= box.max()[2]; ++z)
            for (int y = box.min()[1]; y <= box.max()[1]; ++y)
                for (int x = box.min()[0]; x <= box.max()[0]; ++x)
                    voxels.push_back(float(acc.getValue(openvdb::Coord(x, y, z))));
        return write_raw(name, voxels);
    }

    void write_vdb(const std::string& name, openvdb::GridPtrVec grids) {
        openvdb::io::File((dir_ / name).string()).write(grids);
    }

    std::vector<float> render(const std::string& volume, const std::string& mode) {
        return render_frame(R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[0, 0, 0, 0, 0], [1.5, 0.2, 0.4, 1, 0.05], [6, 1, 0.6, 0.2, 0.6], [11, 1, 1, 1, 1]], "opacity_unit": 2},
          "camera": {"frame": "auto", "view": "iso"}, "render": {"width": 40, "height": 32, )" +
                                mode + R"(},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            40, 32);
    }
};

double max_difference(const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size() || a.empty()) return INFINITY;
    double worst = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::fabs(double(a[i]) - double(b[i])));
    return worst;
}

std::string raw_volume(const std::string& file, const std::array<int, 3>& d, double spacing) {
    return R"({"file": ")" + file + R"(", "dims": [)" + std::to_string(d[0]) + ", " + std::to_string(d[1]) + ", " +
           std::to_string(d[2]) + R"(], "type": "float32", "spacing": [)" + std::to_string(spacing) + ", " +
           std::to_string(spacing) + ", " + std::to_string(spacing) + "]}";
}

TEST_F(Vdb, TheTransformsTranslationPlacesTheGrid) {
    // Voxel size 0.5 and a translation: index (i, j, k) lies at 0.5 (i, j, k) + (7, -3, 12). The active box
    // starts at index (-5, 0, -11) (the tile's inactive neighbours aside), so its centre is that point's
    // world position plus half the span of the voxel centres. Seen from one world camera, the grid is the
    // dense twin (centred) seen from the camera moved by minus that centre.
    auto grid = fog();
    grid->transform().postTranslate(openvdb::Vec3d(7.0, -3.0, 12.0));
    write_vdb("moved.vdb", {grid});
    std::array<int, 3> dims{};
    write_dense("moved.raw", *grid, dims);
    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    const openvdb::Vec3d first = grid->transform().indexToWorld(box.min().asVec3d());
    const glm::dvec3 centre =
        glm::dvec3(first[0], first[1], first[2]) + 0.25 * glm::dvec3(dims[0] - 1, dims[1] - 1, dims[2] - 1);
    auto seen = [&](const std::string& volume, glm::dvec3 shift) {
        const glm::dvec3 eye = glm::dvec3(25, -30, 18) + shift, target = glm::dvec3(1, 0.5, -1) + shift;
        char camera[256];
        std::snprintf(camera, sizeof camera, R"({"eye": [%.17g, %.17g, %.17g], "target": [%.17g, %.17g, %.17g]})",
                      eye.x, eye.y, eye.z, target.x, target.y, target.z);
        return render_frame(R"({"volume": )" + volume + R"(,
          "transfer_function": {"points": [[0, 0, 0, 0, 0], [1.5, 0.2, 0.4, 1, 0.05], [11, 1, 1, 1, 1]], "opacity_unit": 2},
          "camera": )" + camera +
                                R"(, "render": {"width": 40, "height": 32, "mode": "mip"},
          "output": {"path": "out/f.exr", "pixel_type": "float"}})",
                            40, 32);
    };
    const std::vector<float> want = seen(raw_volume("moved.raw", dims, 0.5), glm::dvec3(0.0));
    ASSERT_FALSE(want.empty());
    EXPECT_EQ(seen(R"({"file": "moved.vdb"})", centre), want);
    EXPECT_NE(seen(R"({"file": "moved.vdb"})", glm::dvec3(0.0)), want) << "the move shows";
    EXPECT_EQ(seen(R"({"file": "moved.vdb", "placement": "centred"})", glm::dvec3(0.0)), want);

    const CliResult info = run("info " + (dir_ / "moved.vdb").string());
    char line[160];
    std::snprintf(line, sizeof line, "the box centred at [%g, %g, %g], voxel 0 at [%g, %g, %g]", centre.x, centre.y,
                  centre.z, first[0], first[1], first[2]);
    EXPECT_NE(info.output.find(line), std::string::npos) << info.output;
}

TEST_F(Vdb, AFogRendersAsTheSameVoxelsDense) {
    const auto grid = fog();
    write_vdb("fog.vdb", {grid});
    std::array<int, 3> dims{};
    write_dense("fog.raw", *grid, dims);
    const std::string dense = raw_volume("fog.raw", dims, 0.5);
    const std::string sparse = R"({"file": "fog.vdb"})";
    // The cell walks and the exact reconstruction read the same voxels through the table: bit for bit.
    for (const std::string mode : {R"("mode": "mip")", R"("mode": "iso", "isosurfaces": [{"value": 2.5}])",
                                   R"("mode": "dvr", "reconstruction": "exact")"}) {
        const std::vector<float> want = render(dense, mode);
        ASSERT_FALSE(want.empty());
        EXPECT_EQ(render(sparse, mode), want) << mode;
    }
    // The texture unit's filter in the atlas: its coordinates round differently from the dense image's.
    const std::vector<float> want = render(dense, R"("mode": "dvr")");
    EXPECT_LT(max_difference(render(sparse, R"("mode": "dvr")"), want), 2e-5);
    EXPECT_LT(max_difference(render(sparse, R"("mode": "dvr", "shading": "phong")"),
                             render(dense, R"("mode": "dvr", "shading": "phong")")),
              2e-5);

    const CliResult info = run("info " + (dir_ / "fog.vdb").string());
    EXPECT_EQ(info.code, 0) << info.output;
    const std::string facts = "OpenVDB, " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                              std::to_string(dims[2]) + " float32, spacing 0.5 x 0.5 x 0.5";
    EXPECT_NE(info.output.find(facts), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("grid \"density\": float, fog volume, background 0"), std::string::npos) << info.output;
    EXPECT_NE(info.output.find("kept sparse"), std::string::npos) << info.output;
}

TEST_F(Vdb, ALevelSetKeepsItsInsideAndDoubleAndHalfGridsRenderAsFloat) {
    // The inside of a level set is inactive tiles of -background, not the background: a table of constants.
    const auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(9.0f, {1.3f, -2.0f, 0.4f}, 1.0f, 2.0f);
    sphere->setName("surface");
    write_vdb("sphere.vdb", {sphere});
    std::array<int, 3> dims{};
    write_dense("sphere.raw", *sphere, dims);
    const std::string iso = R"("mode": "iso", "isosurfaces": [{"value": 0}])";
    const std::vector<float> want = render(raw_volume("sphere.raw", dims, 1.0), iso);
    ASSERT_FALSE(want.empty());
    EXPECT_EQ(render(R"({"file": "sphere.vdb"})", iso), want);
    const std::string inside = R"("mode": "mip")";
    EXPECT_EQ(render(R"({"file": "sphere.vdb"})", inside), render(raw_volume("sphere.raw", dims, 1.0), inside));

    // The fog as a double grid, and as a float grid the file stores in half floats: its values are exact
    // in both, so each renders as the float grid does.
    const auto grid = fog();
    write_vdb("float.vdb", {grid});
    auto as_double = openvdb::DoubleGrid::create(0.0);
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue())
            as_double->tree().setValue(it.getCoord(), double(*it));
        else
            as_double->tree().addTile(it.getLevel(), it.getCoord(), double(*it), true);
    }
    as_double->tree().setValueOff(openvdb::Coord(2, 10, -2), 3.5);
    as_double->setTransform(grid->transform().copy());
    write_vdb("double.vdb", {as_double});
    auto half = grid->deepCopy();
    half->setSaveFloatAsHalf(true);
    write_vdb("half.vdb", {half});
    const std::string mode = R"("mode": "dvr", "reconstruction": "exact")";
    const std::vector<float> single = render(R"({"file": "float.vdb"})", mode);
    EXPECT_EQ(render(R"({"file": "double.vdb"})", mode), single);
    EXPECT_EQ(render(R"({"file": "half.vdb"})", mode), single);
}

TEST_F(Vdb, GridsAreChosenByNameAndTheWrongOnesAreNamed) {
    auto velocity = openvdb::Vec3SGrid::create();
    velocity->setName("v");
    velocity->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    auto grid = fog();
    auto temperature = grid->deepCopy();
    temperature->setName("temperature");
    temperature->tree().setValue(openvdb::Coord(3, 4, 5), 12.0f);
    write_vdb("many.vdb", {velocity, grid, temperature});
    write_vdb("vectors.vdb", {velocity});

    // The first float grid (OpenVDB lists them by name), or the one named.
    const std::string mode = R"("mode": "mip")";
    write_vdb("density.vdb", {grid});
    write_vdb("temperature.vdb", {temperature});
    EXPECT_EQ(render(R"({"file": "many.vdb"})", mode), render(R"({"file": "density.vdb"})", mode));
    EXPECT_EQ(render(R"({"file": "many.vdb", "grid": "temperature"})", mode),
              render(R"({"file": "temperature.vdb"})", mode));

    expect_volume_refused(R"({"file": "many.vdb", "grid": "temp"})",
                          R"(no grid "temp"; the file holds "density" (float), "temperature" (float), "v" (vec3s))");
    expect_volume_refused(R"({"file": "many.vdb", "grid": "v"})", R"(grid "v" holds vec3s values)");
    expect_volume_refused(R"({"file": "vectors.vdb"})", "vectors.vdb: no float, double or half grid to render");
    expect_volume_refused(R"({"file": "density.vdb", "downsample": 2})", "is not applied to a sparse grid");
    expect_volume_refused(R"({"file": "density.vdb", "dims": [4, 4, 4]})", "\"dims\" is not allowed here");
    auto empty = openvdb::FloatGrid::create(0.0f);
    empty->setName("nothing");
    write_vdb("empty.vdb", {empty});
    expect_volume_refused(R"({"file": "empty.vdb"})", "grid \"nothing\" has no active voxels");

    // Cut short: OpenVDB's reader says what it met, and volcast names the file.
    const auto size = fs::file_size(dir_ / "density.vdb");
    fs::copy_file(dir_ / "density.vdb", dir_ / "short.vdb");
    fs::resize_file(dir_ / "short.vdb", size / 2);
    expect_volume_refused(R"({"file": "short.vdb"})", "short.vdb: not a readable OpenVDB file");
    expect_volume_refused(R"({"file": "absent.vdb"})", "absent.vdb: cannot open: No such file or directory");
}

TEST_F(Vdb, AGridWhoseBoundingBoxWouldNotFitDenseRendersWithItsBricksOnly) {
    // Two balls at opposite corners of a 1024^3 box: dense, 4 GiB of float32 texels, more than lavapipe's
    // heap; sparse, a few hundred bricks and a table of 2 M cells.
    auto grid = openvdb::FloatGrid::create(0.0f);
    auto acc = grid->getAccessor();
    for (const int corner : {0, 964})
        for (int z = 0; z < 60; ++z)
            for (int y = 0; y < 60; ++y)
                for (int x = 0; x < 60; ++x)
                    if (std::hypot(x - 30.0, y - 30.0, z - 30.0) < 29.0)
                        acc.setValue(openvdb::Coord(corner + x, corner + y, corner + z), 8.0f);
    acc.setValue(openvdb::Coord(0, 0, 0), 8.0f);
    acc.setValue(openvdb::Coord(1023, 1023, 1023), 8.0f);
    grid->setName("corners");
    write_vdb("corners.vdb", {grid});
    const fs::path scene = write("big.json", R"({"volume": {"file": "corners.vdb"},
      "transfer_function": {"points": [[0, 0, 0, 0, 0], [8, 1, 1, 1, 1]]},
      "camera": {"frame": "auto", "view": "iso"}, "render": {"width": 64, "height": 64},
      "output": {"path": "out/big.exr", "pixel_type": "float"}})");
    const CliResult r = run("render -v " + scene.string());
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("sparse bricks"), std::string::npos) << r.output;
    const std::vector<float> px = read_rgba(dir_ / "out/big.exr", 64, 64);
    ASSERT_FALSE(px.empty());
    double alpha = 0.0;
    for (std::size_t i = 3; i < px.size(); i += 4) alpha += px[i];
    EXPECT_GT(alpha, 1.0) << "the two blobs are drawn";
    const CliResult info = run("info " + (dir_ / "corners.vdb").string());
    EXPECT_NE(info.output.find("OpenVDB, 1024x1024x1024 float32"), std::string::npos) << info.output;
}

}  // namespace
}  // namespace volcast::e2e
