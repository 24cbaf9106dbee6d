// --set: each line of the input is one PATH=VALUE override, applied to a valid scene.
#include <string>
#include <vector>

#include "fuzz_target.h"
#include "scene/parse.h"

namespace {

constexpr std::string_view kScene = R"({
  "version": 1,
  "volume": {"procedural": "sphere", "dims": [16, 16, 16]},
  "transfer_function": {"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 0.5]]},
  "camera": {"eye": [0, -40, 10], "target": [0, 0, 0], "up": [0, 0, 1]},
  "render": {"width": 32, "height": 32},
  "output": {"path": "out.exr"}
})";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    volcast::fuzz::expect_only_input_errors([&] {
        std::vector<volcast::scene::Override> overrides;
        const std::string_view text = volcast::fuzz::text_of(data, size);
        std::size_t start = 0;
        while (start <= text.size() && overrides.size() < 16) {
            const std::size_t end = std::min(text.find('\n', start), text.size());
            overrides.push_back(volcast::scene::parse_override(text.substr(start, end - start)));
            start = end + 1;
        }
        (void)volcast::scene::parse_scene(kScene, "base.json", overrides);
    });
    return 0;
}
