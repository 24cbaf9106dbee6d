volcast_add_shaders(volcast_bench_kernels INCLUDE_DIR ${PROJECT_SOURCE_DIR}/glsl
  SOURCES ${PROJECT_SOURCE_DIR}/glsl/bench/plain_march.comp ${PROJECT_SOURCE_DIR}/glsl/bench/floor.comp)
add_executable(volcast_bench bench_frames.cpp)
target_compile_definitions(volcast_bench PRIVATE VOLCAST_SCENES="${PROJECT_SOURCE_DIR}/scenes")
target_link_libraries(volcast_bench PRIVATE volcast_render volcast_scene volcast_bench_kernels volcast_bench_support
  benchmark::benchmark)
