#pragma once
// The scene format as a JSON Schema (draft 2020-12), for editors: `volcast schema > scene.schema.json` and
// `"$schema": "scene.schema.json"` in a scene give completion and checks while typing. It states keys,
// types, enums and ranges; the parser stays the judge of everything else (docs/scene-format.md).
#include <string_view>

namespace volcast::scene {

std::string_view scene_schema();

}  // namespace volcast::scene
