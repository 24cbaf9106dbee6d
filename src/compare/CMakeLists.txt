# Image comparison (volcast compare, volcast test): images in, metrics out. Knows nothing of scenes or Vulkan.
add_library(volcast_compare STATIC image_compare.cpp)
target_link_libraries(volcast_compare PUBLIC volcast_core PRIVATE OpenImageIO::OpenImageIO)
