add_library(volcast_scene STATIC json_document.cpp parse.cpp camera_path.cpp transfer_curves.cpp framing.cpp presets.cpp)
target_link_libraries(volcast_scene PUBLIC volcast_core PRIVATE nlohmann_json::nlohmann_json)
