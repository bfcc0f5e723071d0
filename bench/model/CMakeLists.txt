add_executable(bench_model bench_model.cc)
target_link_libraries(bench_model PRIVATE occloop_fixtures_model occloop_torch benchmark::benchmark)
target_compile_definitions(bench_model PRIVATE OCCLOOP_ROOT_DIR="${OCCLOOP_ROOT}")
