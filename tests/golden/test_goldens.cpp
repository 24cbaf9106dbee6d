// Our own golden images (tests/golden) are checked against the CPU reference, so that a golden can never
// encode a bug: each case's ref/ image, blessed with `volcast test --update`, must agree with the exact
// answer of the scene contract within the bound the mode's quadrature allows. `volcast test tests/golden`
// (run by ctest too) then holds the GPU to the goldens themselves, on every commit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "compare/image_compare.h"
#include "reference.h"
#include "reference_scene.h"
#include "render/classification.h"
#include "render/scene_volume.h"
#include "scene/parse.h"

using namespace volcast;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> golden_cases() {
    std::vector<fs::path> cases;
    for (const auto& entry : fs::directory_iterator(VOLCAST_GOLDEN))
        if (entry.is_directory() && fs::exists(entry.path() / "scene.json")) cases.push_back(entry.path());
    std::sort(cases.begin(), cases.end());
    return cases;
}

}  // namespace

TEST(Goldens, EveryReferenceImageAgreesWithTheCpuReference) {
    const std::vector<fs::path> cases = golden_cases();
    ASSERT_GE(cases.size(), 5u) << "tests/golden should hold a case per mode";
    for (const fs::path& folder : cases) {
        const scene::Scene scene = scene::load_scene(folder / "scene.json");
        const volume::Volume volume = render::load_scene_volume(scene);
        const fs::path ref = folder / "ref" / fs::path(scene.output.pattern.name(0)).filename();
        ASSERT_TRUE(fs::exists(ref)) << ref << ": bless it with volcast test --update";
        const compare::Image golden = compare::read_image(ref);
        const Frame exact = reference::render_scene(scene, volume);
        ASSERT_EQ(golden.width, int(exact.width));
        ASSERT_EQ(golden.height, int(exact.height));
        const auto channel = [&](const char* name) {
            const auto it = std::find(golden.channels.begin(), golden.channels.end(), name);
            return int(it - golden.channels.begin());
        };
        const int rgba[4] = {channel("R"), channel("G"), channel("B"), channel("A")};
        double sum = 0, max = 0;
        std::size_t nonfinite = 0;
        for (std::size_t i = 0; i < exact.rgba.size(); ++i)
            for (int c = 0; c < 4; ++c) {
                const double d =
                    double(golden.pixels[i * golden.channels.size() + std::size_t(rgba[c])]) - double(exact.rgba[i][c]);
                if (!std::isfinite(d)) {
                    ++nonfinite;
                    continue;
                }
                sum += d * d;
                max = std::max(max, std::abs(d));
            }
        const double rmse = std::sqrt(sum / double(4 * exact.rgba.size()));
        // A march at the goldens' steps stays below 1e-3 RMSE on these scenes; the exact modes (mip,
        // minip) are float rounding; iso may flip a silhouette pixel or two.
        const bool exact_mode = scene.render.mode == scene::Mode::mip || scene.render.mode == scene::Mode::minip;
        std::printf("[ figures ] golden %s against the reference: RMSE %.3g, max %.3g\n", folder.filename().c_str(),
                    rmse, max);
        EXPECT_EQ(nonfinite, 0u) << folder;
        EXPECT_LE(rmse, exact_mode ? 1e-5 : 2e-3) << folder;
        if (exact_mode) {
            EXPECT_LE(max, 1e-4) << folder;
        }
    }
}
