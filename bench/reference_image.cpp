// The exact picture of a scene's frame 0 by the CPU reference, for bench/compare-vtk.sh, and the scene's
// volume as float32 data values for a peer renderer to read:
//   volcast_reference_image SCENE OUT.exr [--volume-raw OUT.raw]
// The raw file is x fastest, native byte order; its dims, spacing and centre are the scene's (printed as JSON on
// stdout with the volume's value range, so a script needs no NIfTI reader of its own).
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "output/image_writer.h"
#include "reference_scene.h"
#include "render/scene_volume.h"
#include "scene/parse.h"

using namespace volcast;

int main(int argc, char** argv) {
    if (argc != 3 && !(argc == 5 && std::strcmp(argv[3], "--volume-raw") == 0)) {
        std::fprintf(stderr, "usage: %s SCENE OUT.exr [--volume-raw OUT.raw]\n", argv[0]);
        return 2;
    }
    try {
        const scene::Scene scene = scene::load_scene(argv[1]);
        const volume::Volume volume = render::load_scene_volume(scene);
        if (argc == 5) {
            std::vector<float> values(volume.voxel_count());
            for (std::size_t i = 0; i < values.size(); ++i)
                values[i] = float(volume.scale * volume.stored(i) + volume.offset);
            std::ofstream raw(argv[4], std::ios::binary | std::ios::trunc);
            raw.write(reinterpret_cast<const char*>(values.data()), std::streamsize(values.size() * sizeof(float)));
            if (!raw) throw std::runtime_error(std::string(argv[4]) + ": cannot write");
        }
        const Frame frame = reference::render_scene(scene, volume);
        output::WriteOptions options;
        options.pixel_type = PixelType::float32;
        output::write_image(frame, argv[2], options);
        std::printf(
            "{\"dims\": [%lld, %lld, %lld], \"spacing\": [%.17g, %.17g, %.17g], \"range\": [%.17g, %.17g], "
            "\"centre\": [%.17g, %.17g, %.17g]}\n",
            static_cast<long long>(volume.dims[0]), static_cast<long long>(volume.dims[1]),
            static_cast<long long>(volume.dims[2]), volume.spacing.x, volume.spacing.y, volume.spacing.z,
            volume.min_value, volume.max_value, volume.centre.x, volume.centre.y, volume.centre.z);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "volcast_reference_image: %s\n", e.what());
        return 1;
    }
    return 0;
}
