add_library(occloop_datasets nuscenes.cc)
target_include_directories(occloop_datasets PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_datasets PUBLIC occloop_core PRIVATE occloop_warnings)
