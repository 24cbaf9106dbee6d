#pragma once
#include <filesystem>
#include <string_view>

#include "scene/scene.h"

namespace volcast::scene {

// Reads, parses and validates a scene file. Relative paths in it resolve against its folder.
// Throws InputError whose message reads "FILE:LINE:COL: /json/pointer: what is wrong".
Scene load_scene(const std::filesystem::path& file);

// The same for text already in memory; `origin` names it in messages and anchors relative paths.
Scene parse_scene(std::string_view text, const std::filesystem::path& origin);

}  // namespace volcast::scene
