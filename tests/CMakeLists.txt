# GoogleTest suites mirroring the source folders. Each sub-folder adds its
# tests with occloop_add_test().
include(GoogleTest)

add_library(occloop_test_main STATIC test_main.cc)
target_include_directories(occloop_test_main PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_test_main PUBLIC GTest::gtest GTest::gmock occloop_core)
target_compile_definitions(occloop_test_main PUBLIC
  OCCLOOP_SOURCE_DIR="${OCCLOOP_ROOT}"
  OCCLOOP_TEST_DATA_DIR="${OCCLOOP_ROOT}/tests/data"
  OCCLOOP_BINARY_DIR="${CMAKE_BINARY_DIR}")

# occloop_add_test(NAME name SOURCES a.cc ... LIBS lib ... [LABELS l ...] [TIMEOUT s] [COST c])
# COST (ctest's scheduling weight) makes `ctest -j` start a long binary first,
# even on a clean clone without ctest's recorded timings.
function(occloop_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT;COST" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE occloop_test_main ${T_LIBS} occloop_warnings)
  # The torch plugin is loaded at run time (model/torch_backend.h): build it first.
  add_dependencies(${T_NAME} occloop_torch)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  # gtest_discover_tests runs every TEST as its own process; the lock keeps
  # the tests of one binary from running at the same time, so fixtures they
  # share on disk (generated networks, batch outputs) are never raced.
  set(props TIMEOUT ${T_TIMEOUT} ENVIRONMENT "SUMO_HOME=/usr/share/sumo" RESOURCE_LOCK ${T_NAME})
  if(T_LABELS)
    list(APPEND props LABELS "${T_LABELS}")
  endif()
  if(T_COST)
    list(APPEND props COST ${T_COST})
  endif()
  gtest_discover_tests(${T_NAME}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    PROPERTIES ${props}
    DISCOVERY_TIMEOUT 60)
endfunction()

# occloop_add_cli_test(NAME name SOURCES a.cc ... [LIBS lib ...] [LABELS l ...] [TIMEOUT s] [PROPERTIES ...])
# A test binary that runs the built `occloop` (OCCLOOP_BIN) and registers as
# ONE ctest entry, so the batch outputs its cases share are computed once.
function(occloop_add_cli_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;PROPERTIES" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE occloop_test_main occloop_core ${T_LIBS} occloop_warnings)
  target_compile_definitions(${T_NAME} PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
  add_dependencies(${T_NAME} occloop)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS slow)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} ENVIRONMENT "SUMO_HOME=/usr/share/sumo"
    LABELS "${T_LABELS}" ${T_PROPERTIES})
endfunction()

foreach(dir core sim scenarios planner metrics render datasets model train plot runner openloop regression apps)
  add_subdirectory(${dir})
endforeach()

# No function body over 120 lines outside tests (scripts/function-lengths.py).
find_program(OCCLOOP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME function_lengths
  COMMAND ${OCCLOOP_PYTHON3} ${OCCLOOP_ROOT}/scripts/function-lengths.py --limit 120
          apps bench core datasets fixtures metrics model openloop planner plot python render runner scenarios sim
  WORKING_DIRECTORY ${OCCLOOP_ROOT})

# scripts/slurm-array.sh against a real single-node Slurm the test starts
# itself (tests/slurm/slurm_array_test.sh: a 4-task array over the default
# suite, one task requeued mid-way, the merge as a dependent job, cmp against
# an unsharded run). Label "slurm"; skipped, and reported as skipped, where
# it cannot start munged, slurmctld and slurmd (not root, packages missing).
find_program(OCCLOOP_BASH NAMES bash PATHS /bin /usr/bin NO_DEFAULT_PATH)
add_test(NAME slurm_array_test
  COMMAND ${OCCLOOP_BASH} ${OCCLOOP_ROOT}/tests/slurm/slurm_array_test.sh
          $<TARGET_FILE:occloop> ${OCCLOOP_ROOT} ${CMAKE_BINARY_DIR}/slurm_array_test
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(slurm_array_test PROPERTIES LABELS "slurm" TIMEOUT 420 SKIP_RETURN_CODE 77
  ENVIRONMENT "SUMO_HOME=/usr/share/sumo" RESOURCE_LOCK slurm_array_test)

# scripts/reproduce.sh --check: the closed-loop planners without a model
# (idm, idm+gate, constant-velocity, constant-velocity+gate, expert) rerun on
# scenarios/suites/default-3seeds.yaml, every number equal to docs/results.json.
add_test(NAME reproduce_check
  COMMAND ${OCCLOOP_BASH} ${OCCLOOP_ROOT}/scripts/reproduce.sh --check
  WORKING_DIRECTORY ${OCCLOOP_ROOT})
set_tests_properties(reproduce_check PROPERTIES TIMEOUT 300
  ENVIRONMENT "SUMO_HOME=/usr/share/sumo;BUILD_DIR=${CMAKE_BINARY_DIR};REPRO=${CMAKE_BINARY_DIR}/reproduce_check")

# scripts/results.py: the committed extracts of finished evaluations and the
# tables made from them (tests/scripts/results_test.py, pytest).
add_test(NAME results_test
  COMMAND ${OCCLOOP_PYTHON3} -m pytest -q -p no:cacheprovider ${OCCLOOP_ROOT}/tests/scripts/results_test.py
  WORKING_DIRECTORY ${OCCLOOP_ROOT})
set_tests_properties(results_test PROPERTIES TIMEOUT 60)

# Fuzzing (tests/fuzz, a clang project of its own): ctest builds it under
# build/fuzz, then runs each target for 15 s over its committed corpus (new
# inputs go to a scratch folder, never into the corpus). Label "fuzz".
# `make fuzz` runs each target for FUZZ_SECONDS (600) and merges what it
# found into the corpus.
find_program(OCCLOOP_CLANGXX clang++)
if(OCCLOOP_CLANGXX)
  set(fuzz_build ${CMAKE_BINARY_DIR}/fuzz)
  add_test(NAME fuzz_build
    COMMAND sh -c "${CMAKE_COMMAND} -S ${OCCLOOP_ROOT}/tests/fuzz -B ${fuzz_build} -G Ninja -DCMAKE_CXX_COMPILER=${OCCLOOP_CLANGXX} -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null && ${CMAKE_COMMAND} --build ${fuzz_build}")
  set_tests_properties(fuzz_build PROPERTIES FIXTURES_SETUP fuzz_targets LABELS fuzz TIMEOUT 900 COST 1000)
  foreach(target scenario suite nuscenes_tables npz prediction summary checkpoint)
    add_test(NAME fuzz_${target}
      COMMAND sh -c "rm -rf ${fuzz_build}/scratch/${target} && mkdir -p ${fuzz_build}/scratch/${target} && ${fuzz_build}/fuzz_${target} -max_total_time=15 -timeout=10 -rss_limit_mb=2048 -artifact_prefix=${fuzz_build}/ ${fuzz_build}/scratch/${target} ${OCCLOOP_ROOT}/tests/fuzz/corpus/${target}")
    set_tests_properties(fuzz_${target} PROPERTIES FIXTURES_REQUIRED fuzz_targets LABELS fuzz TIMEOUT 120)
  endforeach()
else()
  message(STATUS "clang++ not found: the fuzz tests (label fuzz) are not registered")
endif()
