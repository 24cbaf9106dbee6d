#pragma once
// A rendered frame: W x H linear, premultiplied RGBA, row 0 at the top, plus named AOV planes.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <glm/vec4.hpp>

namespace volcast {

struct Frame {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::vector<glm::vec4> rgba;                     // width * height, row-major, premultiplied
    std::map<std::string, std::vector<float>> aovs;  // extra float planes (e.g. "Z", "T")

    const glm::vec4& at(std::uint32_t x, std::uint32_t y) const { return rgba[std::size_t(y) * width + x]; }
};

}  // namespace volcast
