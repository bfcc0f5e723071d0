# Open-loop evaluation (openloop/): unit tests on hand-computed inputs and
# the hand-written mini tree; end-to-end tests on a small `occloop gen` export
# (made once per build folder and reused, keyed on its parameters).
occloop_add_test(NAME openloop_test
  SOURCES openloop_unit_test.cc openloop_gen_test.cc
  LIBS occloop_openloop occloop_datasets occloop_metrics
  TIMEOUT 300)
add_dependencies(openloop_test occloop)
