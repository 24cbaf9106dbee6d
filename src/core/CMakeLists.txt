add_library(volcast_core STATIC log.cpp hash.cpp frame_pattern.cpp suggest.cpp)
target_include_directories(volcast_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(volcast_core PUBLIC glm::glm)
target_compile_definitions(volcast_core PUBLIC VOLCAST_VERSION="${PROJECT_VERSION}")
