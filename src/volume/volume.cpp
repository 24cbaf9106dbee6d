// The Volume accessors and the checks every loader shares: sizes before allocation, finiteness and
// value range after loading.
#include "volume/volume.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "core/error.h"
#include "core/volume_options.h"

namespace volcast::volume {
namespace {

template <class T>
T load_at(const std::byte* voxels, std::size_t index) {
    T value;
    std::memcpy(&value, voxels + index * sizeof(T), sizeof(T));  // voxels need not be aligned for T
    return value;
}

std::uint16_t byte_swapped(std::uint16_t v) { return __builtin_bswap16(v); }
std::uint32_t byte_swapped(std::uint32_t v) { return __builtin_bswap32(v); }
std::uint64_t byte_swapped(std::uint64_t v) { return __builtin_bswap64(v); }

template <class U>
void swap_each(std::byte* data, std::size_t n) {
    for (std::size_t e = 0; e < n; ++e) {
        U v;
        std::memcpy(&v, data + e * sizeof(U), sizeof(U));
        v = byte_swapped(v);
        std::memcpy(data + e * sizeof(U), &v, sizeof(U));
    }
}

std::string index_text(const Volume& volume, std::size_t index) {
    const auto nx = static_cast<std::size_t>(volume.dims[0]);
    const auto ny = static_cast<std::size_t>(volume.dims[1]);
    return "(" + std::to_string(index % nx) + ", " + std::to_string(index / nx % ny) + ", " +
           std::to_string(index / (nx * ny)) + "), linear index " + std::to_string(index);
}

}  // namespace

std::size_t Volume::voxel_count() const {
    return static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) * static_cast<std::size_t>(dims[2]);
}

double Volume::stored(std::size_t index) const {
    assert((index + 1) * voxel_size(type) <= voxels.size());
    return with_stored_type(
        type, [&](auto tag) { return static_cast<double>(load_at<decltype(tag)>(voxels.data(), index)); });
}

double Volume::value(std::int64_t i, std::int64_t j, std::int64_t k) const {
    assert(i >= 0 && i < dims[0] && j >= 0 && j < dims[1] && k >= 0 && k < dims[2]);
    if (sparse) return sparse->at(i + sparse->shift[0], j + sparse->shift[1], k + sparse->shift[2]);
    const auto index = static_cast<std::size_t>(i + dims[0] * (j + dims[1] * k));  // x fastest
    return scale * stored(index) + offset;
}

std::string dims_string(std::array<std::int64_t, 3> dims) {
    return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]);
}

std::string number_string(double value) {
    char buffer[32];  // %g needs at most 13: "-1.23457e+308"
    const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 6);
    return ec == std::errc() ? std::string(buffer, end) : std::to_string(value);
}

void check_spacing(glm::dvec3 spacing, const std::string& what) {
    for (int axis = 0; axis < 3; ++axis) {
        if (!(spacing[axis] >= min_spacing && spacing[axis] <= max_spacing)) {  // false for NaN too
            throw VolumeError(what, std::nullopt,
                              std::string("spacing along ") + "xyz"[axis] + " is " + number_string(spacing[axis]) +
                                  "; it must be positive, from " + number_string(min_spacing) + " to " +
                                  number_string(max_spacing) + " (volcast renders in float32)");
        }
    }
}

void check_regular_file(const std::filesystem::path& file, const char* kind) {
    std::error_code ec;
    const auto status = std::filesystem::status(file, ec);
    if (ec || status.type() == std::filesystem::file_type::not_found ||
        status.type() == std::filesystem::file_type::regular)
        return;
    if (status.type() == std::filesystem::file_type::directory)
        throw VolumeError(file.string(), std::nullopt, std::string("is a directory, not a ") + kind + " file");
    throw VolumeError(file.string(), std::nullopt,
                      std::string("is not a regular file (a FIFO, socket or device), not a ") + kind + " file");
}

std::size_t checked_voxel_count(std::array<std::int64_t, 3> dims, std::size_t voxel_bytes, const std::string& what) {
    for (int axis = 0; axis < 3; ++axis) {
        if (dims[axis] < 1) {
            throw VolumeError(what, std::nullopt,
                              std::string("dims ") + dims_string(dims) +
                                  " are invalid: every dimension must be at least 1 (axis " + "xyz"[axis] + " is " +
                                  std::to_string(dims[axis]) + ")");
        }
    }
    std::uint64_t count = 1;
    std::uint64_t bytes = 0;
    const bool overflow = __builtin_mul_overflow(count, static_cast<std::uint64_t>(dims[0]), &count) ||
                          __builtin_mul_overflow(count, static_cast<std::uint64_t>(dims[1]), &count) ||
                          __builtin_mul_overflow(count, static_cast<std::uint64_t>(dims[2]), &count) ||
                          __builtin_mul_overflow(count, static_cast<std::uint64_t>(voxel_bytes), &bytes);
    if (overflow) {
        throw VolumeError(what, std::nullopt,
                          std::string("dims ") + dims_string(dims) + " of " + std::to_string(voxel_bytes) +
                              "-byte voxels overflow a 64-bit byte count");
    }
    if (bytes > max_volume_bytes || count > std::numeric_limits<std::size_t>::max()) {
        throw VolumeError(what, std::nullopt,
                          std::string("dims ") + dims_string(dims) + " of " + std::to_string(voxel_bytes) +
                              "-byte voxels need " + std::to_string(bytes) + " bytes, more than the limit of " +
                              std::to_string(max_volume_bytes) + " bytes (16 GiB)");
    }
    return static_cast<std::size_t>(count);
}

namespace {

// A sparse volume's range over the voxels it holds within its dims; NaN and infinities are refused.
std::pair<double, double> sparse_range(const Volume& volume) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::uint64_t bad = 0;
    for_each_value(volume, [&](double v, std::uint64_t count) {
        if (!std::isfinite(v)) {
            bad += count;
            return;
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    });
    if (bad > 0)
        throw VolumeError(
            volume.origin, std::nullopt,
            std::to_string(bad) + " of " + std::to_string(volume.voxel_count()) + " voxels are NaN or infinite");
    return {lo, hi};
}

}  // namespace

void finish_volume(Volume& volume, std::optional<double> nan) {
    const std::size_t count = volume.voxel_count();
    if (volume.sparse) {
        if (volume.scale != 1.0 || volume.offset != 0.0 || volume.type != VoxelType::float32 || nan)
            throw std::logic_error(volume.origin + ": a sparse volume holds float32 data values");
    } else if (volume.voxels.size() != count * voxel_size(volume.type)) {
        // A loader bug, not bad input: the array does not match the dims it claims.
        throw std::logic_error(volume.origin + ": voxel array is " + std::to_string(volume.voxels.size()) +
                               " bytes for dims " + dims_string(volume.dims) + " of " +
                               std::string(to_string(volume.type)));
    }
    if (count == 0) {
        volume.min_value = volume.max_value = 0.0;
        return;
    }
    // Range over the stored numbers in their own type; the (affine) scaling is applied to the ends.
    double lo = 0.0;
    double hi = 0.0;
    if (volume.sparse)
        std::tie(lo, hi) = sparse_range(volume);
    else
        with_stored_type(volume.type, [&](auto tag) {
            using T = decltype(tag);
            const std::byte* data = volume.voxels.data();
            T stored_lo = std::numeric_limits<T>::max();
            T stored_hi = std::numeric_limits<T>::lowest();
            std::size_t bad = 0;
            std::size_t first_bad = 0;
            std::size_t nans = 0;
            for (std::size_t index = 0; index < count; ++index) {
                T v = load_at<T>(data, index);
                if constexpr (std::is_floating_point_v<T>) {
                    if (nan && std::isnan(v)) {
                        if (keeps_nan(nan)) {  // "transparent": kept for mark_nan_cells, outside the range
                            ++nans;
                            continue;
                        }
                        v = static_cast<T>((*nan - volume.offset) / volume.scale);
                        std::memcpy(volume.voxels.data() + index * sizeof(T), &v, sizeof(T));
                        ++nans;
                    }
                    if (!std::isfinite(v)) {
                        if (bad++ == 0) first_bad = index;
                        continue;
                    }
                }
                stored_lo = v < stored_lo ? v : stored_lo;
                stored_hi = v > stored_hi ? v : stored_hi;
            }
            if (bad > 0) {
                throw VolumeError(volume.origin, std::nullopt,
                                  std::to_string(bad) + " of " + std::to_string(count) +
                                      " voxels are NaN or infinite; the first is at " + index_text(volume, first_bad) +
                                      (nan ? ""
                                           : " (\"nan\" in the scene's volume: a value replaces NaN voxels, "
                                             "\"transparent\" shows nothing where they are)"));
            }
            if (nans > 0 && nans == count)
                throw VolumeError(volume.origin, std::nullopt,
                                  keeps_nan(nan) ? "every voxel is NaN: a transparent volume has nothing to show"
                                                 : "every voxel is NaN: \"nan\" would make the volume one constant");
            lo = static_cast<double>(stored_lo);
            hi = static_cast<double>(stored_hi);
        });
    double a = volume.scale * lo + volume.offset;
    double b = volume.scale * hi + volume.offset;
    if (a > b) std::swap(a, b);  // a negative scale reverses the range
    if (!std::isfinite(a) || !std::isfinite(b)) {
        throw VolumeError(volume.origin, std::nullopt,
                          std::string("scaling the stored range [") + number_string(lo) + ", " + number_string(hi) +
                              "] by " + number_string(volume.scale) + " plus " + number_string(volume.offset) +
                              " gives values that are not finite");
    }
    // The renderer maps values to transfer-function entries in float32, so the ends and the range must
    // stay far from float32's limit (3.4e38); b - a is inf, and so rejected, if it overflows a double.
    // float32(1e30), 1.0000000150e30, is the limit as float32 data can state it: it passes.
    const auto over = [](double v) { return v > max_abs_value && float(v) > float(max_abs_value); };
    if (over(std::fabs(a)) || over(std::fabs(b)) || over(b - a)) {
        // Six digits, unless they would print a value past the limit as the limit itself.
        auto exact = [](double value) {
            std::string six = number_string(value);
            if (six != number_string(max_abs_value) && six != number_string(-max_abs_value)) return six;
            char buffer[32];
            const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
            return ec == std::errc() ? std::string(buffer, end) : six;
        };
        const bool scaled = volume.scale != 1.0 || volume.offset != 0.0;
        const std::string scaling = " (stored " + exact(lo) + " .. " + exact(hi) + " scaled by " + exact(volume.scale) +
                                    " plus " + exact(volume.offset) + ")";
        throw VolumeError(volume.origin, std::nullopt,
                          std::string("values span ") + exact(a) + " .. " + exact(b) + (scaled ? scaling : "") +
                              "; volcast renders in float32 and needs |values| <= " + exact(max_abs_value) +
                              " and max - min <= " + exact(max_abs_value));
    }
    // Floats go to the GPU as float32 stored numbers relative to their minimum, scaled there: a tiny
    // scale can bring huge stored numbers into range above while their differences still overflow.
    const bool floating = volume.type == VoxelType::float32 || volume.type == VoxelType::float64;
    if (floating && over(hi - lo)) {
        throw VolumeError(
            volume.origin, std::nullopt,
            std::string("stored values span ") + number_string(lo) + " .. " + number_string(hi) + " (scaled to " +
                number_string(a) + " .. " + number_string(b) +
                "); volcast uploads them as float32 and needs max - min <= " + number_string(max_abs_value));
    }
    volume.min_value = a;
    volume.max_value = b;
}

void to_host_byte_order(std::span<std::byte> bytes, std::size_t width, Endian stored_as) {
    const Endian host = std::endian::native == std::endian::little ? Endian::little : Endian::big;
    if (stored_as == host || width <= 1) return;
    assert(bytes.size() % width == 0);
    std::byte* data = bytes.data();
    const std::size_t n = bytes.size() / width;
    // The widths voxels come in get a byte-swap instruction; anything else the generic loop.
    switch (width) {
        case 2:
            return swap_each<std::uint16_t>(data, n);
        case 4:
            return swap_each<std::uint32_t>(data, n);
        case 8:
            return swap_each<std::uint64_t>(data, n);
        default:
            for (std::size_t e = 0; e < n; ++e) {
                std::byte* element = data + e * width;
                for (std::size_t lo = 0, hi = width - 1; lo < hi; ++lo, --hi) {
                    std::swap(element[lo], element[hi]);
                }
            }
    }
}

std::string axis_codes(const glm::dmat3& frame) {
    static constexpr char kPositive[] = "RAS", kNegative[] = "LPI";
    std::string codes;
    for (int a = 0; a < 3; ++a) {
        const glm::dvec3 d = frame[a];
        int w = 0;
        for (int c = 1; c < 3; ++c)
            if (std::abs(d[c]) > std::abs(d[w])) w = c;
        codes += d[w] >= 0 ? kPositive[w] : kNegative[w];
    }
    return codes;
}

namespace {

// For each world axis w: the voxel axis that runs along it, whether it runs backwards, and how oblique the
// frame is. Axes are matched in order of how clearly they point somewhere, so two never claim one.
struct AxisMatch {
    std::array<int, 3> source{-1, -1, -1};
    std::array<bool, 3> flip{};
    double oblique_degrees = 0.0;
};
AxisMatch match_axes(const glm::dmat3& frame) {
    AxisMatch m;
    std::array<bool, 3> taken{};
    double worst = 1.0;  // the smallest |cosine| between a voxel axis and its world axis
    for (int round = 0; round < 3; ++round) {
        int best_a = 0, best_w = 0;
        double best = -1.0;
        for (int a = 0; a < 3; ++a) {
            if (taken[std::size_t(a)]) continue;
            for (int w = 0; w < 3; ++w)
                if (m.source[std::size_t(w)] < 0 && std::abs(frame[a][w]) > best)
                    best = std::abs(frame[a][w]), best_a = a, best_w = w;
        }
        taken[std::size_t(best_a)] = true;
        m.source[std::size_t(best_w)] = best_a;
        m.flip[std::size_t(best_w)] = frame[best_a][best_w] < 0;
        worst = std::min(worst, best / glm::length(frame[best_a]));
    }
    m.oblique_degrees = std::acos(std::clamp(worst, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
    return m;
}

// The orthonormal matrix nearest `m` (its polar factor), by Newton's iteration m <- (m + m^-T) / 2: a
// frame with a shear keeps its rotation. m is near a rotation here (the frame matched to its nearest
// axes), so a few turns reach double precision.
glm::dmat3 nearest_rotation(glm::dmat3 m) {
    for (int turn = 0; turn < 12; ++turn) {
        const glm::dmat3 next = 0.5 * (m + glm::transpose(glm::inverse(m)));
        double change = 0.0;
        for (int c = 0; c < 3; ++c) change = std::max(change, glm::length(next[c] - m[c]));
        m = next;
        if (change < 1e-15) break;
    }
    return m;
}

}  // namespace

Reorientation describe_frame(const glm::dmat3& frame) { return {axis_codes(frame), match_axes(frame).oblique_degrees}; }

void mark_nan_cells(Volume& volume) {
    if (volume.sparse || (volume.type != VoxelType::float32 && volume.type != VoxelType::float64)) return;
    with_stored_type(volume.type, [&](auto tag) {
        using T = decltype(tag);
        if constexpr (std::is_floating_point_v<T>) {
            const std::size_t count = volume.voxel_count();
            auto* stored = reinterpret_cast<T*>(volume.voxels.data());
            // The stored number of the lowest data value (the highest stored one under a negative scale).
            T lowest = std::numeric_limits<T>::max(), highest = std::numeric_limits<T>::lowest();
            std::size_t nans = 0;
            for (std::size_t index = 0; index < count; ++index) {
                if (std::isnan(stored[index])) {
                    ++nans;
                } else {
                    lowest = std::min(lowest, stored[index]);
                    highest = std::max(highest, stored[index]);
                }
            }
            if (nans == 0) return;
            const T fill = volume.scale < 0.0 ? highest : lowest;
            NanCells cells;
            cells.grid = {volume.dims[0] + 1, volume.dims[1] + 1, volume.dims[2] + 1};
            cells.bits.assign((std::size_t(cells.grid[0] * cells.grid[1] * cells.grid[2]) + 31) / 32, 0u);
            cells.nan_voxels = nans;
            const std::int64_t nx = volume.dims[0], ny = volume.dims[1];
            for (std::size_t index = 0; index < count; ++index) {
                if (!std::isnan(stored[index])) continue;
                stored[index] = fill;
                const auto i = std::int64_t(index % std::size_t(nx)),
                           j = std::int64_t(index / std::size_t(nx) % std::size_t(ny)),
                           k = std::int64_t(index / std::size_t(nx * ny));
                // Voxel v is a corner of cells v - 1 and v along each axis: bits at v and v + 1.
                for (std::int64_t z = k; z <= k + 1; ++z)
                    for (std::int64_t y = j; y <= j + 1; ++y)
                        for (std::int64_t x = i; x <= i + 1; ++x) {
                            const auto bit = std::size_t(x + cells.grid[0] * (y + cells.grid[1] * z));
                            cells.bits[bit >> 5] |= 1u << (bit & 31u);
                        }
            }
            volume.nan_cells = std::move(cells);
        }
    });
}

glm::dvec3 file_box_centre(const Volume& volume) {
    if (!volume.frame || !volume.frame_origin) return glm::dvec3(0.0);
    glm::dvec3 centre = *volume.frame_origin;
    for (int a = 0; a < 3; ++a)
        centre += (*volume.frame)[a] * (volume.spacing[a] * 0.5 * double(volume.dims[std::size_t(a)] - 1));
    return centre;
}

Reorientation reorient_to_frame(Volume& volume) {
    if (!volume.frame) return {};
    Reorientation out = describe_frame(*volume.frame);
    const AxisMatch m = match_axes(*volume.frame);
    const std::array<int, 3>& source = m.source;
    const std::array<bool, 3>& flip = m.flip;
    const bool identity = source == std::array<int, 3>{0, 1, 2} && !flip[0] && !flip[1] && !flip[2];
    // New voxel axis w is old axis source[w], reversed where flipped: its world direction is that column.
    glm::dmat3 turn;
    for (int w = 0; w < 3; ++w)
        turn[w] = glm::normalize((*volume.frame)[source[std::size_t(w)]]) * (flip[std::size_t(w)] ? -1.0 : 1.0);
    volume.rotation = out.oblique_degrees > 0.0 ? nearest_rotation(turn) : glm::dmat3(1.0);
    volume.frame.reset();  // the voxels are in world axes now (or were already), but for `rotation`
    if (identity) return out;
    if (volume.sparse)
        throw VolumeError(volume.origin, std::nullopt,
                          "its transform turns the voxel axes (" + out.codes +
                              "), which volcast does not apply to a sparse volume; \"placement\": \"centred\" "
                              "renders it in its own index axes");

    const std::array<std::int64_t, 3> old_dims = volume.dims;
    std::array<std::int64_t, 3> dims{};
    glm::dvec3 spacing{};
    for (std::size_t w = 0; w < 3; ++w) {
        dims[w] = old_dims[std::size_t(source[w])];
        spacing[int(w)] = volume.spacing[source[w]];
    }
    const std::size_t width = voxel_size(volume.type);
    std::vector<std::byte> voxels(volume.voxels.size());
    // The old stride of each new axis, and where along it a flipped axis starts.
    std::array<std::int64_t, 3> old_stride{1, old_dims[0], old_dims[0] * old_dims[1]};
    std::array<std::int64_t, 3> stride{}, start{};
    for (std::size_t w = 0; w < 3; ++w) {
        stride[w] = old_stride[std::size_t(source[w])] * (flip[w] ? -1 : 1);
        start[w] = flip[w] ? (dims[w] - 1) * old_stride[std::size_t(source[w])] : 0;
    }
    std::size_t to = 0;
    for (std::int64_t k = 0; k < dims[2]; ++k)
        for (std::int64_t j = 0; j < dims[1]; ++j) {
            std::int64_t from = start[0] + start[1] + start[2] + j * stride[1] + k * stride[2];
            for (std::int64_t i = 0; i < dims[0]; ++i, from += stride[0], to += width)
                std::memcpy(voxels.data() + to, volume.voxels.data() + std::size_t(from) * width, width);
        }
    volume.voxels = std::move(voxels);
    volume.dims = dims;
    volume.spacing = spacing;
    return out;
}

}  // namespace volcast::volume
