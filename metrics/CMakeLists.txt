# occloop_metrics: every metric in docs/metrics.md (closed loop, open-loop planning,
# occupancy mIoU/IoU, RayIoU, 4D forecasting), suite aggregation with bootstrap
# confidence intervals, and the regression check behind `occloop check`.
# Pure code over core types; FCL collision checks come from occloop_planner.
add_library(occloop_metrics
  aggregate.cc
  closed_loop.cc
  occupancy.cc
  open_loop.cc
  ray_iou.cc
  regression.cc)
target_include_directories(occloop_metrics PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_metrics
  PUBLIC occloop_core occloop_planner nlohmann_json::nlohmann_json
  PRIVATE occloop_warnings)
