add_library(volcast_gpu STATIC device_choice.cpp context.cpp resources.cpp pipeline.cpp)
target_link_libraries(volcast_gpu PUBLIC volcast_core Vulkan::Vulkan)
