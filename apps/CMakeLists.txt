# The occloop CLI. Each subcommand is one apps/cmd_*.cc that registers itself.
file(GLOB OCCLOOP_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
add_executable(occloop main.cc loop_args.cc ${OCCLOOP_CMD_SOURCES})
target_link_libraries(occloop PRIVATE occloop_core CLI11::CLI11 occloop_warnings)
# Libraries the subcommands use; each exists once its folder has code.
target_link_libraries(occloop PRIVATE occloop_openloop occloop_runner occloop_metrics occloop_planner occloop_scenarios
  occloop_sim occloop_render occloop_datasets occloop_model)
# liboccloop_torch.so is loaded at run time when a model is (model/torch_backend.h).
add_dependencies(occloop occloop_torch)
