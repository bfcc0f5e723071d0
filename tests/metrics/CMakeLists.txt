occloop_add_test(NAME metrics_test
  SOURCES aggregate_test.cc closed_loop_test.cc metric_catalog_test.cc occupancy_test.cc open_loop_test.cc
          regression_test.cc
  LIBS occloop_metrics
  TIMEOUT 120)
