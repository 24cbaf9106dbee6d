add_executable(volcast main.cpp compare_command.cpp histogram_plot.cpp test_command.cpp)
target_link_libraries(volcast PRIVATE volcast_batch volcast_render volcast_scene volcast_volume volcast_compare CLI11::CLI11
  nlohmann_json::nlohmann_json)
set_target_properties(volcast PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
