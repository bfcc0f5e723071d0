# The CI gate of issue 3: the smoke suite driven by `expert` and `idm` must not
# collide more than the committed baselines (tests/data/baselines/smoke/),
# through `occloop check`, and the check must catch a planner that does.
occloop_add_cli_test(NAME regression_check_test SOURCES regression_check_test.cc
  PROPERTIES RESOURCE_LOCK regression_check_test)
