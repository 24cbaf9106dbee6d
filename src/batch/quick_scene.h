#pragma once
// The one-line render (volcast render FILE, volcast scene FILE): the scene a volume file gets when the
// user writes none. It is composed as scene JSON and then parsed like any scene, so that the scene
// `volcast scene` prints is, by construction, the one the one-line render uses.
#include <filesystem>
#include <optional>
#include <string>

#include "scene/scene.h"
#include "volume/volume.h"

namespace volcast::batch {

struct QuickRequest {
    std::filesystem::path volume_file;  // as the user named it; the scene holds it absolute
    std::filesystem::path output;       // as given (relative to the current folder); empty: <stem>.png
    scene::Mode mode = scene::Mode::dvr;
    std::optional<std::string> preset;  // dvr and iso; absent: ct-bone for values in Hounsfield's range, else generic
    scene::View view = scene::View::iso;
};

// The preset a volume gets when none is asked for: CT-like values (min <= -500, max >= 300: air and bone
// in Hounsfield units) get ct-bone; anything else generic.
std::string default_preset(const volume::Volume& volume);

// The scene JSON (pretty-printed) for `request`, `volume` being its loaded file: dvr and iso get the
// preset's points over the volume's values, its shading and (iso) its isovalue; mip, minip and average a
// gray colormap over [min, max]; the camera is framed automatically from the view; a black background,
// 512x512, the rest the scene defaults.
std::string compose_scene(const QuickRequest& request, const volume::Volume& volume);

// The default output name for a volume file: its stem without .nii/.gz and the like, + ".png".
std::filesystem::path default_output(const std::filesystem::path& volume_file);

}  // namespace volcast::batch
