# Kernels compiled to SPIR-V at build time and embedded; a shader error fails the build.
volcast_add_shaders(volcast_kernels INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  SOURCES kernels/dvr.comp kernels/projection.comp kernels/iso.comp)
# The layout header is shared with C++.
add_library(volcast_layout INTERFACE)
target_include_directories(volcast_layout INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(volcast_layout INTERFACE glm::glm)
