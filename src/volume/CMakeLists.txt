# One loader file per format; each includes only what its format needs.
add_library(volcast_volume STATIC volume.cpp registry.cpp raw_loader.cpp nifti_loader.cpp nrrd_loader.cpp
  metaimage_loader.cpp image_stack_loader.cpp dicom_loader.cpp payload.cpp procedural.cpp reduction.cpp
  statistics.cpp sparse.cpp vdb_loader.cpp)
target_link_libraries(volcast_volume PUBLIC volcast_core PRIVATE ZLIB::ZLIB BZip2::BZip2 OpenImageIO::OpenImageIO gdcmMSFF OpenVDB::openvdb)
target_include_directories(volcast_volume SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
