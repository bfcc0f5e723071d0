occloop_add_test(NAME datasets_test
  SOURCES npz_test.cc nuscenes_test.cc
  LIBS occloop_datasets occloop_core)
