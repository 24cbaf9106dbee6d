# The JSON Schema is kept as JSON (src/scene/scene.schema.json) and embedded as a string.
file(READ scene.schema.json VOLCAST_SCENE_SCHEMA)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS scene.schema.json)
configure_file(schema.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/schema.cpp @ONLY)
add_library(volcast_scene STATIC json_document.cpp parse.cpp camera_path.cpp transfer_curves.cpp framing.cpp presets.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/schema.cpp)
target_link_libraries(volcast_scene PUBLIC volcast_core PRIVATE nlohmann_json::nlohmann_json)
