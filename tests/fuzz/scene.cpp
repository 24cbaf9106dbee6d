// The scene parser: any bytes as a scene file's text, then the camera path it describes.
#include <algorithm>

#include "fuzz_target.h"
#include "scene/camera_path.h"
#include "scene/parse.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    volcast::fuzz::expect_only_input_errors([&] {
        const volcast::scene::Scene scene =
            volcast::scene::parse_scene(volcast::fuzz::text_of(data, size), "fuzz.json");
        volcast::scene::check_camera_path(scene);
        const std::int64_t frames = volcast::scene::frame_count(scene);
        for (std::int64_t f : {std::int64_t(0), frames / 2, frames - 1}) {
            (void)volcast::scene::camera_at(scene, std::clamp<std::int64_t>(f, 0, frames - 1));
            (void)volcast::scene::settings_at(scene, std::clamp<std::int64_t>(f, 0, frames - 1));
        }
    });
    return 0;
}
