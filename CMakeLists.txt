cmake_minimum_required(VERSION 3.25)
project(volcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)   # for clang-tidy (scripts/style.sh tidy)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# -Wno-restrict: GCC 12 false positive inside std::string (GCC bug 105329); clang (the fuzz build) has none.
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)

option(VOLCAST_BUILD_TESTS "Build the tests" ON)
option(VOLCAST_BUILD_BENCH "Build the benchmarks" ON)
option(VOLCAST_GPU_TESTS "Build the GPU and hard-case tests (the sanitizer build, which runs neither, leaves them out)" ON)
option(VOLCAST_FUZZ "Link the fuzz targets with libFuzzer (scripts/build.sh --sanitize; clang with -fsanitize=fuzzer-no-link)" OFF)

find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
find_package(glm REQUIRED)
find_package(OpenImageIO REQUIRED)
# DICOM series: GDCM reads every transfer syntax (JPEG, JPEG 2000, RLE) scanners write.
find_package(GDCM REQUIRED)
# OpenVDB: Debian ships its find module beside the library, not on CMake's default path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
# Debian 12's OpenImageIO config names /usr/include/opencv4 as an include folder although we need none of
# OpenCV; drop the folders that do not exist rather than install OpenCV's headers.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_existing)
foreach(_dir IN LISTS _oiio_includes)
  if(EXISTS "${_dir}")
    list(APPEND _oiio_existing "${_dir}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_existing}")
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(BZip2 REQUIRED)  # NRRD's bzip2 encoding

include(cmake/Shaders.cmake)

# The rooms, in the order of their one-way doors: core <- scene, volume, gpu <- render <- cli; output <- core.
add_subdirectory(src/core)
add_subdirectory(src/scene)
add_subdirectory(src/volume)
add_subdirectory(src/gpu)
add_subdirectory(glsl)
add_subdirectory(src/render)
add_subdirectory(src/output)
add_subdirectory(src/batch)
add_subdirectory(src/compare)
add_subdirectory(cli)

if(VOLCAST_FUZZ AND NOT VOLCAST_BUILD_TESTS)
  add_subdirectory(tests/fuzz)   # with the tests, tests/ adds it
endif()
if(VOLCAST_BUILD_TESTS OR VOLCAST_BUILD_BENCH)
  add_subdirectory(bench/support)
endif()
if(VOLCAST_BUILD_TESTS)
  # Found here, not in tests/, so its imported targets are visible to the system-file list below.
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VOLCAST_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()

# Every file taken from the system, for scripts/check-deps.sh (run by the tests).
include(cmake/SystemFiles.cmake)
volcast_write_system_files()
