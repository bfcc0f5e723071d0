add_executable(bench_model bench_model.cc ${OCCLOOP_ROOT}/tests/model/synthetic_scene.cc)
target_link_libraries(bench_model PRIVATE occloop_torch benchmark::benchmark)
target_compile_definitions(bench_model PRIVATE OCCLOOP_ROOT_DIR="${OCCLOOP_ROOT}")
