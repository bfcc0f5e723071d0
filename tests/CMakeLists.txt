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

foreach(dir core sim scenarios planner metrics render datasets model train runner openloop regression apps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
