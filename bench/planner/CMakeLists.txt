# Planner benchmarks: safety-gate check per trajectory, height-map build per
# 200x200x16 grid, fallback planning time distribution on a blocked lane.
add_executable(bench_planner bench_planner.cc)
target_link_libraries(bench_planner PRIVATE occloop_planner occloop_fixtures benchmark::benchmark occloop_warnings)
