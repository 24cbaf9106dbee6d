// OpenVDB (.vdb) through Debian's libopenvdb: one scalar grid, kept sparse. Its leaves (8^3 voxels) become
// the bricks of a SparseBricks over the grid's active bounding box, in the leaves' own alignment; every
// other cell reads as the tree's value there (a tile's, or the background), so inactive space costs one
// table entry per 8^3 and no voxel memory. Float grids (half-float files read as float) and double grids
// (rounded to float32, the renderer's texels); the transform's voxel size is the spacing, its rotation
// the volume's frame and its translation (with the active box's first index) where voxel 0 lies.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "volume/registry.h"
#include "volume/volume.h"

namespace volcast::volume {
namespace {

constexpr std::int64_t kEdge = SparseBricks::kEdge;

bool is_vdb(const FileHead& head) {
    // OpenVDB's magic number 0x56444220 ("VDB "), written as a little-endian int64 at byte 0.
    static constexpr unsigned char kMagic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    return !head.gzip && head.bytes.size() >= 8 && std::memcmp(head.bytes.data(), kMagic, 8) == 0;
}

bool scalar(const std::string& value_type) {
    return value_type == "float" || value_type == "double" || value_type == "half";
}

std::string grid_list(const openvdb::GridPtrVec& grids) {
    std::string out;
    for (const auto& g : grids)
        out += (out.empty() ? "" : ", ") + ("\"" + g->getName() + "\" (" + g->valueType() + ")");
    return out;
}

template <class GridT>
Volume sparse_volume(const GridT& grid, const std::string& what, const ShapeCheck& check) {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) throw VolumeError(what, std::nullopt, "grid \"" + grid.getName() + "\" has no active voxels");
    std::array<std::int64_t, 3> dims{}, shift{}, origin{};
    for (int a = 0; a < 3; ++a) {
        const std::int64_t lo = box.min()[a], hi = box.max()[a];
        dims[std::size_t(a)] = hi - lo + 1;
        origin[std::size_t(a)] = lo & ~(kEdge - 1);  // the leaves' alignment (floor for negative coordinates too)
        shift[std::size_t(a)] = lo - origin[std::size_t(a)];
    }
    const std::size_t cells = sparse_cell_count(dims, shift, what);
    std::array<std::int64_t, 3> grid_cells{};
    for (std::size_t a = 0; a < 3; ++a) grid_cells[a] = (dims[a] + shift[a] + kEdge - 1) / kEdge;
    const auto cell_index = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
        return std::size_t(x + grid_cells[0] * (y + grid_cells[1] * z));
    };
    const auto cell_of = [&](const openvdb::Coord& c, std::array<std::int64_t, 3>& out) {
        for (int a = 0; a < 3; ++a) {
            out[std::size_t(a)] = (std::int64_t(c[a]) - origin[std::size_t(a)]) / kEdge;
            if (std::int64_t(c[a]) < origin[std::size_t(a)] || out[std::size_t(a)] >= grid_cells[std::size_t(a)])
                return false;
        }
        return true;
    };

    // Which cells hold a leaf, and what each of the others reads as.
    std::vector<std::uint8_t> leaf(cells, 0);
    std::vector<float> constant(cells, 0.0f);
    auto accessor = grid.getConstAccessor();
    for (std::int64_t z = 0; z < grid_cells[2]; ++z)
        for (std::int64_t y = 0; y < grid_cells[1]; ++y)
            for (std::int64_t x = 0; x < grid_cells[0]; ++x) {
                const openvdb::Coord at(int(origin[0] + x * kEdge), int(origin[1] + y * kEdge),
                                        int(origin[2] + z * kEdge));
                constant[cell_index(x, y, z)] = float(accessor.getValue(at));
            }
    for (auto it = grid.tree().cbeginLeaf(); it; ++it) {
        std::array<std::int64_t, 3> c{};
        if (cell_of(it->origin(), c)) leaf[cell_index(c[0], c[1], c[2])] = 1;
    }
    SparseBricks sparse = plan_sparse(dims, shift, leaf, std::move(constant), what);
    if (check) check({dims, VoxelType::float32, sparse.brick_count()});

    // The leaves' voxels (z fastest in OpenVDB's buffer) into their bricks (x fastest); the bricks that
    // only pad footprints hold their cell's constant.
    for (std::size_t c = 0; c < cells; ++c) {
        if (sparse.brick[c] == 0 || leaf[c]) continue;
        const auto first = std::ptrdiff_t(sparse.brick[c] - 1) * kEdge * kEdge * kEdge;
        std::fill_n(sparse.values.begin() + first, kEdge * kEdge * kEdge, sparse.constant[c]);
    }
    for (auto it = grid.tree().cbeginLeaf(); it; ++it) {
        std::array<std::int64_t, 3> c{};
        if (!cell_of(it->origin(), c)) continue;
        const std::uint32_t b = sparse.brick[cell_index(c[0], c[1], c[2])];
        float* out = sparse.values.data() + std::size_t(b - 1) * std::size_t(kEdge * kEdge * kEdge);
        for (std::int64_t x = 0; x < kEdge; ++x)
            for (std::int64_t y = 0; y < kEdge; ++y)
                for (std::int64_t z = 0; z < kEdge; ++z)
                    out[x + kEdge * (y + kEdge * z)] = float(it->getValue(openvdb::Index((x << 6) | (y << 3) | z)));
    }

    Volume volume;
    volume.dims = dims;
    volume.type = VoxelType::float32;
    volume.origin = what;
    const openvdb::math::Transform& transform = grid.transform();
    if (!transform.isLinear())
        throw VolumeError(what, std::nullopt,
                          "grid \"" + grid.getName() + "\" has a non-linear (" + transform.mapType() +
                              ") transform; volcast places grids with linear transforms only");
    const openvdb::Mat3d m = transform.baseMap()->getAffineMap()->getMat4().getMat3();
    glm::dmat3 frame{};
    for (int a = 0; a < 3; ++a) {
        // OpenVDB's matrices act on row vectors: row a is where index axis a goes.
        const glm::dvec3 axis(m(a, 0), m(a, 1), m(a, 2));
        const double length = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
        volume.spacing[a] = length;
        frame[a] = length > 0.0 ? axis / length : axis;
    }
    check_spacing(volume.spacing, what + ": grid \"" + grid.getName() + "\" voxel size");
    // A grid's world is where its transform puts it, as every application that writes one places it: the
    // frame (the identity for most grids) and voxel 0 = the active box's first index, in world units.
    volume.frame = frame;
    const openvdb::Vec3d first = transform.indexToWorld(box.min().asVec3d());
    volume.frame_origin = glm::dvec3(first[0], first[1], first[2]);
    const std::size_t leaves = sparse.leaves, bricks = sparse.brick_count();
    volume.sparse = std::move(sparse);
    finish_volume(volume);
    volume.header_facts = {"grid \"" + grid.getName() + "\": " + grid.valueType() + ", " +
                               openvdb::GridBase::gridClassToString(grid.getGridClass()) + ", background " +
                               number_string(double(grid.background())),
                           std::to_string(grid.activeVoxelCount()) + " active voxels in the bounding box from (" +
                               std::to_string(box.min()[0]) + ", " + std::to_string(box.min()[1]) + ", " +
                               std::to_string(box.min()[2]) + ") to (" + std::to_string(box.max()[0]) + ", " +
                               std::to_string(box.max()[1]) + ", " + std::to_string(box.max()[2]) + ")",
                           "kept sparse: " + std::to_string(leaves) + " leaves of 8^3, " + std::to_string(bricks) +
                               " bricks with those that pad them, of " + std::to_string(cells) + " cells (" +
                               number_string(100.0 * double(bricks) / double(cells)) + "%)"};
    return volume;
}

// Opens `file` and reads the grid the options choose: by name, else the first float or double grid.
openvdb::GridBase::Ptr read_chosen_grid(const std::string& what, const VolumeOptions& options) {
    openvdb::io::File in(what);
    in.open(false);  // everything read now: no file handle outlives the load
    const openvdb::GridPtrVecPtr grids = in.readAllGridMetadata();
    openvdb::GridBase::ConstPtr chosen;
    if (options.grid) {
        for (const auto& g : *grids)
            if (g->getName() == *options.grid) chosen = g;
        if (!chosen)
            throw OptionError(OptionError::Kind::invalid, "grid",
                              what + ": no grid \"" + *options.grid + "\"; the file holds " +
                                  (grids->empty() ? std::string("no grids") : grid_list(*grids)));
        if (!scalar(chosen->valueType()))
            throw OptionError(OptionError::Kind::invalid, "grid",
                              what + ": grid \"" + *options.grid + "\" holds " + chosen->valueType() +
                                  " values; volcast renders float, double or half grids");
    } else {
        for (const auto& g : *grids)
            if (!chosen && scalar(g->valueType())) chosen = g;
        if (!chosen)
            throw VolumeError(what, std::nullopt,
                              "no float, double or half grid to render; the file holds " +
                                  (grids->empty() ? std::string("no grids") : grid_list(*grids)));
    }
    openvdb::GridBase::Ptr grid = in.readGrid(chosen->getName());
    in.close();
    return grid;
}

// A malformed file can claim gigabytes that the reader then allocates and clears (fuzzing found one that
// took 20 s of page faults), or send it round a topology for minutes: the child may take what such a
// file could need, not the machine. A grid in memory is a few times its file (compressed leaves; tiles
// stay tiles), so 32 times the file and 512 MiB more leave real files room (RLIMIT_DATA counts from
// what the process maps already); OpenVDB reads well over 100 MB/s here, so 2 s of CPU and a second per
// 16 MiB of file do too.
std::uint64_t child_cpu_seconds(std::uintmax_t file_bytes) { return 2 + file_bytes / (std::uint64_t{16} << 20); }

void limit_child(const std::string& what) {
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(what, ec);
    std::uint64_t mapped = 0;
    if (std::FILE* status = std::fopen("/proc/self/status", "r")) {
        char line[256];
        while (std::fgets(line, sizeof line, status))
            if (std::strncmp(line, "VmData:", 7) == 0) mapped = std::strtoull(line + 7, nullptr, 10) * 1024;
        std::fclose(status);
    }
    const std::uint64_t budget = (std::uint64_t{512} << 20) + 32 * std::uint64_t(ec ? 0 : size);
    const rlimit memory{mapped + budget, mapped + budget};
    ::setrlimit(RLIMIT_DATA, &memory);
    const rlimit cpu{child_cpu_seconds(ec ? 0 : size), child_cpu_seconds(ec ? 0 : size) + 1};
    ::setrlimit(RLIMIT_CPU, &cpu);
}

// OpenVDB's reader is not hardened against malformed files: fuzzing found at once that it leaks the
// nodes it was reading when it throws, and a reader that trusts sizes may do worse. So the file is first
// read in a child process, which reports how it went through a pipe (a byte of kind, then the message),
// and only a file the child read whole is read here: the parent never takes OpenVDB's failure paths.
void check_vdb_reads(const std::string& what, const VolumeOptions& options) {
    int fds[2];
    if (::pipe(fds) != 0) throw VolumeError(what, std::nullopt, "cannot start the OpenVDB check (pipe failed)");
    const pid_t child = ::fork();
    if (child < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        throw VolumeError(what, std::nullopt, "cannot start the OpenVDB check (fork failed)");
    }
    if (child == 0) {
        ::close(fds[0]);
        // The child dies of what OpenVDB does, not of handlers its parent installed (a fuzzer's).
        for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGXCPU}) ::signal(sig, SIG_DFL);
        limit_child(what);
        std::string report = "0";
        try {
            read_chosen_grid(what, options);
        } catch (const OptionError& e) {
            report = "G" + std::string(e.what());
        } catch (const VolumeError& e) {
            report = "V" + e.reason;
        } catch (const std::bad_alloc&) {
            report = "Vnot a readable OpenVDB file (it asks for more memory than there is)";
        } catch (const std::exception& e) {
            // OpenVDB's own exceptions, and the standard ones its stream code lets through.
            report = "Vnot a readable OpenVDB file (" + std::string(e.what()) + ")";
        }
        const ssize_t written = ::write(fds[1], report.data(), report.size());
        ::_exit(written == ssize_t(report.size()) && report == "0" ? 0 : 1);
    }
    ::close(fds[1]);
    // The CPU limit stops a child that computes; one that waits (on a lock a thread of the parent held
    // when it forked) is stopped by the clock: twice its CPU budget and 5 s more.
    std::error_code size_error;
    const auto budget = std::chrono::seconds(2 * child_cpu_seconds(std::filesystem::file_size(what, size_error)) + 5);
    const auto deadline = std::chrono::steady_clock::now() + budget;
    std::string report;
    bool stuck = false;
    char buffer[4096];
    for (;;) {
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        pollfd ready{fds[0], POLLIN, 0};
        const int polled = ::poll(&ready, 1, int(std::max<std::int64_t>(left.count(), 0)));
        if (polled < 0 && errno == EINTR) continue;
        if (polled <= 0) {
            stuck = polled == 0;
            break;
        }
        const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        report.append(buffer, std::size_t(n));
    }
    ::close(fds[0]);
    if (stuck) ::kill(child, SIGKILL);
    int status = 0;
    while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {}
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && report == "0") return;
    if (stuck)
        throw VolumeError(what, std::nullopt,
                          "OpenVDB's reader did not finish with it in " + std::to_string(budget.count()) +
                              " s; a malformed file, or one too large to read here");
    if (WIFSIGNALED(status) && (WTERMSIG(status) == SIGXCPU || WTERMSIG(status) == SIGKILL)) {
        std::error_code ec;
        throw VolumeError(what, std::nullopt,
                          "a malformed OpenVDB file: its reader ran past " +
                              std::to_string(child_cpu_seconds(std::filesystem::file_size(what, ec))) +
                              " s of CPU (or its memory limit) on it");
    }
    if (WIFSIGNALED(status))
        throw VolumeError(what, std::nullopt,
                          "a malformed OpenVDB file (OpenVDB's reader stopped on it with signal " +
                              std::to_string(WTERMSIG(status)) + ")");
    if (!report.empty() && report[0] == 'G') throw OptionError(OptionError::Kind::invalid, "grid", report.substr(1));
    throw VolumeError(what, std::nullopt,
                      report.size() > 1 ? report.substr(1) : std::string("not a readable OpenVDB file"));
}

Volume load_vdb(const std::filesystem::path& file, const VolumeOptions& options, const ShapeCheck& check) {
    const std::string what = file.string();
    check_regular_file(file, "OpenVDB");
    if (std::FILE* f = std::fopen(file.c_str(), "rb"))
        std::fclose(f);
    else
        throw VolumeError(what, std::nullopt, "cannot open: " + std::generic_category().message(errno));
    static std::once_flag initialized;
    std::call_once(initialized, [] { openvdb::initialize(); });
    check_vdb_reads(what, options);
    const openvdb::GridBase::Ptr grid = read_chosen_grid(what, options);
    if (const auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) return sparse_volume(*f, what, check);
    if (const auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid)) return sparse_volume(*d, what, check);
    throw VolumeError(what, std::nullopt,
                      "grid \"" + grid->getName() + "\" is of type " + grid->type() +
                          ", which volcast does not read (float and double trees of the standard configuration)");
}

}  // namespace

extern const FileFormat vdb_format{
    .name = "OpenVDB",
    .extensions = {".vdb"},
    .recognised_by = "OpenVDB magic (0x56444220 at byte 0)",
    .sniff = is_vdb,
    .options = {"grid"},
    .why_no_options = "dims, spacing and values come from the grid, kept sparse",
    .load = load_vdb,
};

}  // namespace volcast::volume
