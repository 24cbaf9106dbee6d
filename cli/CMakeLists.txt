add_executable(volcast main.cpp)
target_link_libraries(volcast PRIVATE volcast_batch volcast_render volcast_scene CLI11::CLI11)
set_target_properties(volcast PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
