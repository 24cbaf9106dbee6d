add_library(volcast_batch STATIC render_job.cpp output_guard.cpp quick_scene.cpp scene_checks.cpp)
target_link_libraries(volcast_batch PUBLIC volcast_render volcast_output PRIVATE nlohmann_json::nlohmann_json)
