add_library(volcast_render STATIC classification.cpp gpu_volume.cpp kernel_catalogue.cpp march_params.cpp occupancy.cpp preintegration.cpp renderer.cpp step_search.cpp
  scene_volume.cpp)
target_link_libraries(volcast_render PUBLIC volcast_scene volcast_volume volcast_gpu volcast_layout
                      PRIVATE volcast_kernels)
