# occloop_metrics: every metric in docs/metrics.md (closed loop, open-loop planning,
# occupancy mIoU/IoU, RayIoU, 4D forecasting), suite aggregation with bootstrap
# confidence intervals, and the regression check behind `occloop check`.
# Pure code over core types; FCL collision checks come from occloop_planner.
# The occupancy confusion matrix on its own (core types only): also the
# training's validation score in the torch plugin (model/trainer.cc).
add_library(occloop_occupancy_metrics STATIC occupancy.cc)
target_include_directories(occloop_occupancy_metrics PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_occupancy_metrics PUBLIC occloop_core nlohmann_json::nlohmann_json PRIVATE occloop_warnings)

add_library(occloop_metrics
  aggregate.cc
  closed_loop.cc
  metric_catalog.cc
  open_loop.cc
  ray_iou.cc
  regression.cc)
target_include_directories(occloop_metrics PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_metrics
  PUBLIC occloop_core occloop_occupancy_metrics occloop_planner nlohmann_json::nlohmann_json
  PRIVATE occloop_warnings)
