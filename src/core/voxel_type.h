#pragma once
// The vocabulary of voxel storage, shared by the scene (which names a raw layout) and the loaders.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace volcast {

enum class VoxelType : std::uint8_t { uint8, int8, uint16, int16, uint32, int32, float32, float64 };
enum class Endian : std::uint8_t { little, big };

constexpr std::size_t voxel_size(VoxelType type) {
    switch (type) {
        case VoxelType::uint8:
        case VoxelType::int8:
            return 1;
        case VoxelType::uint16:
        case VoxelType::int16:
            return 2;
        case VoxelType::uint32:
        case VoxelType::int32:
        case VoxelType::float32:
            return 4;
        case VoxelType::float64:
            return 8;
    }
    return 0;
}

constexpr std::string_view to_string(VoxelType type) {
    switch (type) {
        case VoxelType::uint8:
            return "uint8";
        case VoxelType::int8:
            return "int8";
        case VoxelType::uint16:
            return "uint16";
        case VoxelType::int16:
            return "int16";
        case VoxelType::uint32:
            return "uint32";
        case VoxelType::int32:
            return "int32";
        case VoxelType::float32:
            return "float32";
        case VoxelType::float64:
            return "float64";
    }
    return "?";
}

constexpr std::optional<VoxelType> voxel_type_from_string(std::string_view name) {
    for (VoxelType t : {VoxelType::uint8, VoxelType::int8, VoxelType::uint16, VoxelType::int16, VoxelType::uint32,
                        VoxelType::int32, VoxelType::float32, VoxelType::float64}) {
        if (to_string(t) == name) return t;
    }
    return std::nullopt;
}

}  // namespace volcast
