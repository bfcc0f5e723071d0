# The CI gate of issue 3: the smoke suite driven by `expert` and `idm` must not
# collide more than the committed baselines (tests/data/baselines/smoke/),
# through `occloop check`, and the check must catch a planner that does.
add_executable(regression_check_test regression_check_test.cc)
target_link_libraries(regression_check_test PRIVATE occloop_test_main occloop_core occloop_warnings)
target_compile_definitions(regression_check_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
add_dependencies(regression_check_test occloop)
add_test(NAME regression_check_test COMMAND regression_check_test WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(regression_check_test PROPERTIES TIMEOUT 300 ENVIRONMENT "SUMO_HOME=/usr/share/sumo"
                     LABELS "slow" RESOURCE_LOCK regression_check_test)
