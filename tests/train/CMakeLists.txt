# `occloop train` end to end on a smoke-suite export (tests/train/gen_tree.h).
occloop_add_test(NAME train_cli_test
  SOURCES train_cli_test.cc
  LIBS occloop_core
  TIMEOUT 300)
add_dependencies(train_cli_test occloop)
# Data-parallel `occloop train` (2 ranks on this machine, Gloo): weights against
# one process accumulating the same batches, resume, a stopped and a killed rank.
occloop_add_test(NAME train_distributed_test
  SOURCES train_distributed_test.cc
  LIBS occloop_core occloop_torch
  TIMEOUT 300)
add_dependencies(train_distributed_test occloop)
