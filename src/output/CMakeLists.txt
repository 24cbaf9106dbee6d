add_library(volcast_output STATIC image_reader.cpp image_writer.cpp)
target_link_libraries(volcast_output PUBLIC volcast_core PRIVATE OpenImageIO::OpenImageIO)
