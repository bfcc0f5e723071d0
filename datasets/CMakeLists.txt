add_library(occloop_datasets nuscenes.cc sample_source.cc map_mask.cc)
target_include_directories(occloop_datasets PUBLIC ${OCCLOOP_ROOT})
# sample_source.h returns model/trainer.h's plain TrainingSample (model/ never
# includes datasets/, so this adds no cycle); OpenCV decodes the images.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
target_include_directories(occloop_datasets PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(occloop_datasets PUBLIC occloop_core occloop_model PRIVATE ${OpenCV_LIBS} occloop_warnings)
