occloop_add_test(NAME runner_unit_test SOURCES runner_unit_test.cc LIBS occloop_runner TIMEOUT 60)

# runner/gen_export.h on the smoke suite (1 s per scene at 176x64), in-process
# and with forked workers; no occloop binary.
occloop_add_test(NAME runner_gen_export_test SOURCES gen_export_test.cc LIBS occloop_runner occloop_datasets TIMEOUT 300)

# Runs the built `occloop` binary on scenarios/suites/smoke.yaml (batches,
# workers, crashes, resume, shards). One ctest entry for the whole binary (not
# one per test case) so the batch outputs its cases share are computed once.
# Test hook used: OCCLOOP_TEST_CRASH_RUN (runner/worker.h) makes a worker
# abort when it is handed that run id.
occloop_add_cli_test(NAME runner_batch_test SOURCES runner_batch_test.cc LIBS occloop_runner TIMEOUT 400)
target_compile_definitions(runner_batch_test PRIVATE RUNNER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# Closed-loop runs with a world model (untrained tiny PreWorld from
# model/configs/tiny.yaml) and with oracle-occupancy, through the built
# `occloop` binary. Test hook used: OCCLOOP_TEST_MODEL_FAULT
# (runner/model_fault.h) makes the model fail at chosen decisions.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
occloop_add_cli_test(NAME runner_loop_test SOURCES runner_loop_test.cc LIBS ${OpenCV_LIBS} TIMEOUT 400)
target_include_directories(runner_loop_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# report.html, scenario pages, `occloop report` comparisons and `occloop check`'s
# comparison page, through the built `occloop` binary on the smoke suite.
occloop_add_cli_test(NAME report_test SOURCES report_test.cc)

# The report and a scenario page in headless Chromium (label "browser";
# skipped, and reported as skipped, where Chromium is not installed).
occloop_add_cli_test(NAME report_browser_test SOURCES report_browser_test.cc LIBS ${OpenCV_LIBS} LABELS browser slow
  PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
target_include_directories(report_browser_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# runner/episode_stepper.h in-process on the shortest smoke scenario: a
# constant-velocity proposal from outside equals RunEpisode's constant-velocity(+gate).
occloop_add_test(NAME runner_stepper_test SOURCES runner_stepper_test.cc LIBS occloop_runner TIMEOUT 120)
