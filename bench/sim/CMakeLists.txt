# SUMO step-rate benchmark and the expert suite check.
add_executable(bench_sim bench_sim.cc)
target_link_libraries(bench_sim PRIVATE occloop_sim benchmark::benchmark occloop_warnings)
target_compile_definitions(bench_sim PRIVATE OCCLOOP_BENCH_DATA_DIR="${CMAKE_BINARY_DIR}/bench_sim_data")

# Runs SUMO's expert over every scenario of a suite and prints per-scenario
# duration, wall time, traffic around the ego and SUMO warnings.
add_executable(sim_suite_check suite_check.cc)
target_link_libraries(sim_suite_check PRIVATE occloop_scenarios occloop_warnings)
