# occloop_runner: the episode loop (sim -> perception -> planner -> tracker ->
# metrics), results on disk, batch scheduling over worker processes, sharding,
# resume, merge and the suite summary; `occloop gen`'s expert drives exported
# through datasets/.
add_library(occloop_runner
  episode.cc
  episode_loop.cc
  episode_stepper.cc
  results.cc
  summary.cc
  batch.cc
  worker.cc
  progress.cc
  loop_options.cc
  model_fault.cc
  model_planner.cc
  decision_sensors.cc
  video.cc
  report.cc
  scenario_page.cc
  comparison.cc
  gen_export.cc
  gen_scene.cc)
find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio)
target_include_directories(occloop_runner PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_runner
  PUBLIC occloop_core occloop_scenarios occloop_sim occloop_planner occloop_metrics occloop_render occloop_model
  PRIVATE occloop_datasets ${OpenCV_LIBS} occloop_plot occloop_warnings)
target_include_directories(occloop_runner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(occloop_runner PRIVATE OCCLOOP_VERSION="${PROJECT_VERSION}")
