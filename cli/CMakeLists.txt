add_executable(volcast main.cpp compare_command.cpp histogram_plot.cpp test_command.cpp reference_docs.cpp)
target_link_libraries(volcast PRIVATE volcast_batch volcast_render volcast_scene volcast_volume volcast_compare CLI11::CLI11
  nlohmann_json::nlohmann_json)
set_target_properties(volcast PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The man page and the bash completion come from the binary's own option definitions.
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/volcast.1 ${PROJECT_BINARY_DIR}/volcast.bash
  COMMAND volcast man > ${PROJECT_BINARY_DIR}/volcast.1
  COMMAND volcast completion bash > ${PROJECT_BINARY_DIR}/volcast.bash
  DEPENDS volcast VERBATIM)
add_custom_target(volcast_reference_docs ALL DEPENDS ${PROJECT_BINARY_DIR}/volcast.1 ${PROJECT_BINARY_DIR}/volcast.bash)
include(GNUInstallDirs)
install(TARGETS volcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_BINARY_DIR}/volcast.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${PROJECT_BINARY_DIR}/volcast.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME volcast)
