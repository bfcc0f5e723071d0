# `occloop train` end to end on a smoke-suite export (tests/train/gen_tree.h).
occloop_add_test(NAME train_cli_test
  SOURCES train_cli_test.cc
  LIBS occloop_core
  TIMEOUT 300)
add_dependencies(train_cli_test occloop)
