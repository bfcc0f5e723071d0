occloop_add_test(NAME scenarios_test SOURCES scenario_test.cc LIBS occloop_scenarios LABELS scenarios TIMEOUT 180)
occloop_add_test(NAME imported_net_test SOURCES imported_net_test.cc LIBS occloop_scenarios occloop_sim occloop_metrics occloop_render LABELS scenarios TIMEOUT 180)
