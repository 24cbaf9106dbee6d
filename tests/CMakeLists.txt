include(GoogleTest)

# Unit tests: no GPU needed.
add_executable(volcast_unit_tests
  unit/test_json_document.cpp unit/test_scene_parse.cpp unit/test_volume.cpp unit/test_device_choice.cpp
  unit/test_classification.cpp unit/test_layout.cpp unit/test_image_writer.cpp unit/test_frame_pattern.cpp unit/test_camera_path.cpp unit/test_compare.cpp
  unit/test_occupancy.cpp unit/test_errors.cpp unit/test_framing.cpp unit/test_schema.cpp unit/test_footprint.cpp)
target_link_libraries(volcast_unit_tests PRIVATE volcast_scene volcast_volume volcast_render volcast_output volcast_compare
  volcast_kernels volcast_layout OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json ZLIB::ZLIB GTest::gtest_main)
target_include_directories(volcast_unit_tests PRIVATE ${PROJECT_SOURCE_DIR})   # cli/errors.h
target_compile_definitions(volcast_unit_tests PRIVATE VOLCAST_SOURCE="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(volcast_unit_tests DISCOVERY_TIMEOUT 60)

# The independent CPU reference renderer: written from the contract, shares no math with glsl/.
add_library(volcast_reference STATIC reference/reference.cpp)
target_include_directories(volcast_reference PUBLIC reference)
target_link_libraries(volcast_reference PUBLIC volcast_scene volcast_volume)
# A whole scene's frame 0 (the goldens' judge, bench/compare-vtk.sh's yardstick): the TF's colours at
# isovalues come from the renderer's own TF evaluation, hence a library of its own.
add_library(volcast_reference_scene STATIC reference/reference_scene.cpp)
target_link_libraries(volcast_reference_scene PUBLIC volcast_reference PRIVATE volcast_render)
add_executable(volcast_reference_tests reference/test_reference.cpp)
target_link_libraries(volcast_reference_tests PRIVATE volcast_reference GTest::gtest_main)
gtest_discover_tests(volcast_reference_tests DISCOVERY_TIMEOUT 60)

if(VOLCAST_GPU_TESTS)
# GPU tests: lavapipe or a real GPU, always under the validation layer.
add_executable(volcast_gpu_tests gpu/test_dvr.cpp gpu/test_head.cpp gpu/test_projection.cpp gpu/test_iso.cpp
  gpu/test_frames_in_flight.cpp gpu/test_empty_space.cpp gpu/test_exact_values.cpp gpu/test_lighting.cpp
  gpu/test_preintegration.cpp gpu/test_clipping.cpp gpu/test_jitter.cpp
  gpu/test_transfer_2d.cpp gpu/test_step_search.cpp gpu/test_split_volume.cpp gpu/test_footprint.cpp
  gpu/test_placement.cpp gpu/test_nan_cells.cpp gpu/test_adaptive_steps.cpp)
target_link_libraries(volcast_gpu_tests PRIVATE volcast_render volcast_reference volcast_reference_scene
  volcast_bench_support GTest::gtest_main)
gtest_discover_tests(volcast_gpu_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gpu)

# The hard-case suite: valid inputs at the edges of float and of the contract, held to the reference.
add_executable(volcast_hard_tests hard/test_hard_cases.cpp)
target_include_directories(volcast_hard_tests PRIVATE gpu)
target_link_libraries(volcast_hard_tests PRIVATE volcast_render volcast_reference volcast_scene GTest::gtest_main)
gtest_discover_tests(volcast_hard_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "gpu;hard")
endif()

# Fuzz targets, replayed over their seed corpora and past findings (scripts/fuzz.sh fuzzes them).
add_subdirectory(fuzz)

# Failure injection for the end-to-end tests: fsync failing with ENOSPC after N calls (LD_PRELOAD).
add_library(volcast_fail_fsync MODULE failure/fail_fsync.cpp)
target_link_libraries(volcast_fail_fsync PRIVATE ${CMAKE_DL_LIBS})

# End-to-end: the real CLI on real scene files (this build's, or the one VOLCAST_TEST_CLI names).
add_executable(volcast_e2e_tests e2e/test_cli.cpp e2e/test_one_line.cpp e2e/test_formats.cpp e2e/test_dicom.cpp
  e2e/test_vdb.cpp e2e/test_nibabel.cpp)
target_include_directories(volcast_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(volcast_e2e_tests SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
# GDCM writes the DICOM series the tests read (an independent writer, as a scanner's export is).
# and OpenVDB the grids (the format's own library).
target_link_libraries(volcast_e2e_tests PRIVATE OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json ZLIB::ZLIB gdcmMSFF
  OpenVDB::openvdb GTest::gtest_main)
target_compile_definitions(volcast_e2e_tests PRIVATE VOLCAST_BUILT_CLI="$<TARGET_FILE:volcast>"
  VOLCAST_SCENES="${PROJECT_SOURCE_DIR}/scenes" VOLCAST_SOURCE="${PROJECT_SOURCE_DIR}"
  VOLCAST_FAIL_FSYNC="$<TARGET_FILE:volcast_fail_fsync>")
add_dependencies(volcast_e2e_tests volcast volcast_fail_fsync)
gtest_discover_tests(volcast_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS e2e)

# The code follows .clang-format and is clean under .clang-tidy.
add_test(NAME style.ClangFormat COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/style.sh format)
add_test(NAME style.ClangTidy COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/style.sh tidy ${PROJECT_BINARY_DIR})

# The install list (scripts/debian-packages.txt) holds every package the build and the tests need.
add_test(NAME deps.InstallListIsComplete
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deps/test_check_deps.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
# The two longest single tests (about 190 s and 50 s on one core) start first: a clean clone has no
# timings for ctest to order by, and declared last they ran alone at the end, the other core idle.
set_tests_properties(style.ClangTidy PROPERTIES COST 1000)
set_tests_properties(deps.InstallListIsComplete PROPERTIES COST 500)

# Our goldens (tests/golden): each blessed image checked against the CPU reference, then the renderer
# held to the goldens by `volcast test`, as users' CI would run it.
add_executable(volcast_golden_tests golden/test_goldens.cpp)
target_compile_definitions(volcast_golden_tests PRIVATE VOLCAST_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/golden")
target_link_libraries(volcast_golden_tests PRIVATE volcast_render volcast_reference volcast_reference_scene volcast_compare volcast_scene
  GTest::gtest_main)
gtest_discover_tests(volcast_golden_tests DISCOVERY_TIMEOUT 60)
add_test(NAME golden.volcast_test
  COMMAND volcast test ${CMAKE_CURRENT_SOURCE_DIR}/golden --junit ${CMAKE_CURRENT_BINARY_DIR}/golden-report.xml -j 2)
set_tests_properties(golden.volcast_test PROPERTIES LABELS gpu)

# cmake --install puts the binary, the man page and the bash completion where a system looks for them.
add_test(NAME install.BinaryManPageAndCompletion
  COMMAND bash -c "set -e; p=$(mktemp -d); trap 'rm -rf $p' EXIT; \
    cmake --install '${PROJECT_BINARY_DIR}' --prefix $p >/dev/null; \
    $p/bin/volcast --version; grep -q '^.TH VOLCAST 1' $p/share/man/man1/volcast.1; \
    grep -q 'preset' $p/share/man/man1/volcast.1; \
    source $p/share/bash-completion/completions/volcast; \
    COMP_WORDS=(volcast sce); COMP_CWORD=1; _volcast; [[ \"\${COMPREPLY[*]}\" == scene ]]; \
    COMP_WORDS=(volcast render --vi); COMP_CWORD=2; _volcast; [[ \"\${COMPREPLY[*]}\" == --view ]]")
