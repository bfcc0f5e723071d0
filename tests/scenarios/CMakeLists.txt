occloop_add_test(NAME scenarios_test SOURCES scenario_test.cc LIBS occloop_scenarios LABELS scenarios TIMEOUT 180)
