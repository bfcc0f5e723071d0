cmake_minimum_required(VERSION 3.25)
project(occloop VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(OCCLOOP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OCCLOOP_BUILD_BENCH "Build the Google Benchmark programs" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
# Debian's libzip CMake config references /usr/bin/zipcmp, which libzip-dev
# does not ship; pkg-config is reliable.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# libsumo (Debian's sumo package ships libsumocpp.so and headers in /usr/include/libsumo).
find_library(SUMOCPP_LIBRARY NAMES sumocpp REQUIRED)
find_path(SUMO_INCLUDE_DIR NAMES libsumo/libsumo.h REQUIRED)
add_library(libsumo::libsumo UNKNOWN IMPORTED)
set_target_properties(libsumo::libsumo PROPERTIES
  IMPORTED_LOCATION "${SUMOCPP_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${SUMO_INCLUDE_DIR}")

# Warnings are errors in our own code only (OCCLOOP_WERROR=OFF to build with a
# compiler that warns about something new).
option(OCCLOOP_WERROR "Treat warnings in occloop's own code as errors" ON)
add_library(occloop_warnings INTERFACE)
target_compile_options(occloop_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter $<$<BOOL:${OCCLOOP_WERROR}>:-Werror>)

# Every folder includes as "folder/header.h" from the repository root.
set(OCCLOOP_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(scenarios)
add_subdirectory(planner)
add_subdirectory(metrics)
add_subdirectory(render)
add_subdirectory(model)
add_subdirectory(datasets)
add_subdirectory(openloop)
add_subdirectory(plot)
add_subdirectory(runner)
add_subdirectory(apps)
add_subdirectory(fixtures)  # scenes for tests and benchmarks (nothing in the product links it)

if(OCCLOOP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(OCCLOOP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
# The Python module (after tests/: its pytest suite registers with ctest).
add_subdirectory(python)
