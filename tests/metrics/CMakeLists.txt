occloop_add_test(NAME metrics_test
  SOURCES closed_loop_test.cc
  LIBS occloop_metrics
  TIMEOUT 120)
