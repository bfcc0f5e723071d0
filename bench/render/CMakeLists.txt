add_executable(bench_render render_bench.cc)
target_include_directories(bench_render PRIVATE ${OCCLOOP_ROOT})
target_link_libraries(bench_render PRIVATE occloop_render benchmark::benchmark occloop_warnings)
