volcast_add_shaders(volcast_bench_kernels INCLUDE_DIR ${PROJECT_SOURCE_DIR}/glsl
  SOURCES ${PROJECT_SOURCE_DIR}/glsl/bench/plain_march.comp ${PROJECT_SOURCE_DIR}/glsl/bench/floor.comp)
add_executable(volcast_bench bench_frames.cpp)
target_compile_definitions(volcast_bench PRIVATE VOLCAST_SCENES="${PROJECT_SOURCE_DIR}/scenes")
target_link_libraries(volcast_bench PRIVATE volcast_render volcast_scene volcast_bench_kernels volcast_bench_support
  benchmark::benchmark)

# Speed against error (bench/speed-error.sh): volcast's ways of marching against the CPU reference, which
# the tests build. Its quick mode runs with the tests so that it never rots.
if(TARGET volcast_reference)
  add_executable(volcast_speed_error speed_error.cpp)
  target_link_libraries(volcast_speed_error PRIVATE volcast_render volcast_reference)
  add_test(NAME bench.speed_error.quick COMMAND volcast_speed_error --quick)
  set_tests_properties(bench.speed_error.quick PROPERTIES LABELS gpu)
  # The VTK comparison in its smoke-test form, so it never rots: VTK from PyPI (the script's own venv, made
  # on first use, about 30 s), one tiny scene, one setting each.
  add_test(NAME bench.compare_vtk.quick
           COMMAND bash ${PROJECT_SOURCE_DIR}/bench/compare-vtk.sh --quick --out ${PROJECT_BINARY_DIR}/compare-vtk-quick
                   --volcast $<TARGET_FILE:volcast> --tool $<TARGET_FILE:volcast_reference_image>)
  set_tests_properties(bench.compare_vtk.quick PROPERTIES LABELS "gpu;bench" COST 400)
  # bench/compare-vtk.sh's yardstick: the exact picture of a scene, and its volume for VTK to read.
  add_executable(volcast_reference_image reference_image.cpp)
  target_link_libraries(volcast_reference_image PRIVATE volcast_reference_scene volcast_render volcast_output
                        volcast_scene)
endif()

# The sparse grid bench/sparse-vdb.sh renders: written by OpenVDB itself.
add_executable(volcast_make_sparse_vdb make_sparse_vdb.cpp)
target_link_libraries(volcast_make_sparse_vdb PRIVATE OpenVDB::openvdb)
