# GLSL -> SPIR-V at build time (glslangValidator with a depfile, so edits to included files rebuild),
# then each .spv is embedded in a generated .cpp as a uint32_t array. No SPIR-V is ever committed.
set(VOLCAST_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/embed_spirv.cmake)

function(volcast_add_shaders target)
  cmake_parse_arguments(ARG "" "INCLUDE_DIR" "SOURCES" ${ARGN})
  set(generated)
  set(table_entries "")
  foreach(src IN LISTS ARG_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    get_filename_component(src_path ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    set(spv ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv)
    set(dep ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv.d)
    set(cpp ${CMAKE_CURRENT_BINARY_DIR}/${name}_spv.cpp)
    add_custom_command(
      OUTPUT ${spv}
      COMMAND ${Vulkan_GLSLANG_VALIDATOR_EXECUTABLE} --target-env vulkan1.1 -I${ARG_INCLUDE_DIR}
              --depfile ${dep} -o ${spv} ${src_path}
      MAIN_DEPENDENCY ${src_path}
      DEPFILE ${dep}
      COMMENT "GLSL -> SPIR-V: ${src}"
      VERBATIM)
    add_custom_command(
      OUTPUT ${cpp}
      COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -DOUT=${cpp} -DNAME=${name} -P ${VOLCAST_EMBED_SCRIPT}
      DEPENDS ${spv} ${VOLCAST_EMBED_SCRIPT}
      VERBATIM)
    list(APPEND generated ${cpp})
  endforeach()
  add_library(${target} STATIC ${generated})
endfunction()
