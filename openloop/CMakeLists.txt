# occloop_openloop: open-loop evaluation of a world model on a nuScenes/Occ3D
# tree (occloop openloop) and scoring of prediction folders (occloop score).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)

add_library(occloop_openloop
  dataset.cc
  prediction.cc
  predictor.cc
  tables.cc
  evaluate.cc)
target_include_directories(occloop_openloop PUBLIC ${OCCLOOP_ROOT})
target_include_directories(occloop_openloop PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(occloop_openloop
  PUBLIC occloop_core occloop_datasets occloop_metrics occloop_model
  PRIVATE ${OpenCV_LIBS} Threads::Threads occloop_warnings)
