occloop_add_test(NAME runner_unit_test SOURCES runner_unit_test.cc LIBS occloop_runner TIMEOUT 60)

# runner/gen_export.h on the smoke suite (1 s per scene at 176x64), in-process
# and with forked workers; no occloop binary.
occloop_add_test(NAME runner_gen_export_test SOURCES gen_export_test.cc LIBS occloop_runner occloop_datasets TIMEOUT 300)

# Runs the built `occloop` binary on scenarios/suites/smoke.yaml (batches,
# workers, crashes, resume, shards). One ctest entry for the whole binary (not
# one per test case) so the batch outputs its cases share are computed once.
# Test hook used: OCCLOOP_TEST_CRASH_RUN (runner/worker.h) makes a worker
# abort when it is handed that run id.
add_executable(runner_batch_test runner_batch_test.cc)
target_link_libraries(runner_batch_test PRIVATE occloop_test_main occloop_runner occloop_warnings)
target_compile_definitions(runner_batch_test PRIVATE
  OCCLOOP_BIN="$<TARGET_FILE:occloop>"
  RUNNER_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(runner_batch_test occloop)
add_test(NAME runner_batch_test COMMAND runner_batch_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(runner_batch_test PROPERTIES TIMEOUT 400 ENVIRONMENT "SUMO_HOME=/usr/share/sumo" LABELS "slow")

# Closed-loop runs with a world model (untrained tiny PreWorld from
# model/configs/tiny.yaml) and with oracle-occupancy, through the built
# `occloop` binary. Test hook used: OCCLOOP_TEST_MODEL_FAULT
# (runner/model_fault.h) makes the model fail at chosen decisions.
find_package(OpenCV REQUIRED COMPONENTS core videoio)
add_executable(runner_loop_test runner_loop_test.cc)
target_link_libraries(runner_loop_test PRIVATE occloop_test_main occloop_core ${OpenCV_LIBS} occloop_warnings)
target_include_directories(runner_loop_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(runner_loop_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
add_dependencies(runner_loop_test occloop)
add_test(NAME runner_loop_test COMMAND runner_loop_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(runner_loop_test PROPERTIES TIMEOUT 400 ENVIRONMENT "SUMO_HOME=/usr/share/sumo" LABELS "slow")

# report.html, scenario pages, `occloop report` comparisons and `occloop check`'s
# comparison page, through the built `occloop` binary on the smoke suite.
add_executable(report_test report_test.cc)
target_link_libraries(report_test PRIVATE occloop_test_main occloop_core occloop_warnings)
target_compile_definitions(report_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
add_dependencies(report_test occloop)
add_test(NAME report_test COMMAND report_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(report_test PROPERTIES TIMEOUT 300 ENVIRONMENT "SUMO_HOME=/usr/share/sumo" LABELS "slow")

# The report and a scenario page in headless Chromium (label "browser";
# skipped, and reported as skipped, where Chromium is not installed).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(report_browser_test report_browser_test.cc)
target_link_libraries(report_browser_test PRIVATE occloop_test_main occloop_core ${OpenCV_LIBS} occloop_warnings)
target_include_directories(report_browser_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(report_browser_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
add_dependencies(report_browser_test occloop)
add_test(NAME report_browser_test COMMAND report_browser_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(report_browser_test PROPERTIES TIMEOUT 300 ENVIRONMENT "SUMO_HOME=/usr/share/sumo"
  LABELS "browser;slow" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
