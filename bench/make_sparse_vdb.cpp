// Writes the sparse benchmark grid: a fog of balls scattered through a cube (default 1024^3), filling about
// a given fraction of it (default 2%), and two voxels at opposite corners so that its active bounding box
// is the whole cube. bench/sparse-vdb.sh renders it and reports what it takes on the device.
//   volcast_make_sparse_vdb OUT.vdb [EDGE] [FRACTION]
#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s OUT.vdb [EDGE] [FRACTION]\n", argv[0]);
        return 2;
    }
    const int edge = argc > 2 ? std::atoi(argv[2]) : 1024;
    const double fraction = argc > 3 ? std::atof(argv[3]) : 0.02;
    if (edge < 64 || !(fraction > 0.0 && fraction < 0.5)) {
        std::fprintf(stderr, "EDGE >= 64 and 0 < FRACTION < 0.5\n");
        return 2;
    }
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    auto acc = grid->getAccessor();
    const int radius = std::max(8, edge / 48);
    std::uint64_t state = 0x9e3779b97f4a7c15ull;  // a fixed LCG: the same grid every run
    const auto next = [&](int n) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return int((state >> 33) % std::uint64_t(n));
    };
    const double target = fraction * std::pow(double(edge), 3);
    while (double(grid->activeVoxelCount()) < target) {
        const int cx = radius + next(edge - 2 * radius), cy = radius + next(edge - 2 * radius),
                  cz = radius + next(edge - 2 * radius);
        for (int z = -radius; z <= radius; ++z)
            for (int y = -radius; y <= radius; ++y)
                for (int x = -radius; x <= radius; ++x) {
                    const double d = std::sqrt(double(x * x + y * y + z * z)) / radius;
                    if (d >= 1.0) continue;
                    const openvdb::Coord c(cx + x, cy + y, cz + z);
                    acc.setValue(c, std::max(acc.getValue(c), float(1.0 - d * d)));
                }
    }
    acc.setValue(openvdb::Coord(0, 0, 0), 0.5f);
    acc.setValue(openvdb::Coord(edge - 1, edge - 1, edge - 1), 0.5f);
    openvdb::io::File(argv[1]).write({grid});
    std::printf("%s: %d^3 box, %llu active voxels (%.2f%%), %llu leaves\n", argv[1], edge,
                static_cast<unsigned long long>(grid->activeVoxelCount()),
                100.0 * double(grid->activeVoxelCount()) / std::pow(double(edge), 3),
                static_cast<unsigned long long>(grid->tree().leafCount()));
    return 0;
}
