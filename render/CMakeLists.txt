find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

add_library(occloop_render
  scene.cc
  rasteriser_osmesa.cc
  image_io.cc
  voxeliser.cc
  contact_sheet.cc)
target_include_directories(occloop_render PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_render
  PUBLIC occloop_core
  PRIVATE PkgConfig::OSMESA ${OpenCV_LIBS} Threads::Threads occloop_warnings)
target_include_directories(occloop_render PRIVATE ${OpenCV_INCLUDE_DIRS})
