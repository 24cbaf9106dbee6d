#pragma once
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/error.h"
#include "scene/scene.h"

namespace volcast::scene {

// A value replacing one in the scene before validation: `--set render.width=256`.
struct Override {
    std::string path;     // dotted (render.width, transfer_function.points.2) or a JSON pointer (/render/width)
    std::string value;    // JSON text; anything that is not JSON is taken as a string
    bool remove = false;  // --unset PATH: the key goes, and with it what the scene said there
};

// The override --unset PATH makes.
Override parse_unset(std::string_view path);

// Parses "PATH=VALUE" as given to --set; throws InputError naming the text when there is no '='.
Override parse_override(std::string_view text);

// Reads, parses and validates a scene file. Relative paths in it resolve against its folder.
// Throws InputError whose message reads "FILE:LINE:COL: /json/pointer: what is wrong"; an error in an
// overridden value names the override ("--set render.width=0: /render/width: ...").
Scene load_scene(const std::filesystem::path& file, std::span<const Override> overrides = {});

// The same for text already in memory; `origin` names it in messages and anchors relative paths.
Scene parse_scene(std::string_view text, const std::filesystem::path& origin, std::span<const Override> overrides = {});

// The error to throw about the scene's value at `pointer` (or the key naming it), placed at its line and
// column as the parser places its own. For stages after parsing that find a value wrong.
SceneError scene_error(const Scene& scene, std::string_view pointer, std::string reason, bool at_key = false);

}  // namespace volcast::scene
