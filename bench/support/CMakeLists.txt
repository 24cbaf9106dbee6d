# What the benchmarks and the GPU tests measure the kernels against; not part of the program.
add_library(volcast_bench_support STATIC dense_samples.cpp)
target_include_directories(volcast_bench_support PUBLIC ${PROJECT_SOURCE_DIR}/bench)
target_link_libraries(volcast_bench_support PUBLIC volcast_scene PRIVATE volcast_render)
