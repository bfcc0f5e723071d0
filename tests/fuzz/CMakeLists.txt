# libFuzzer targets over occloop's parsers, built with clang, AddressSanitizer
# and UndefinedBehaviorSanitizer. A project of its own (the main build uses
# GCC): the top-level CMakeLists builds it under build/fuzz and registers a
# short run of each target as a ctest (label "fuzz"); `make fuzz` runs each
# for FUZZ_SECONDS (default 600). README.md says what each target reads.
cmake_minimum_required(VERSION 3.18)
project(occloop_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-O1 -g ${SANITIZE})
add_link_options(${SANITIZE})

# The parsers, instrumented for coverage (their sources, compiled here).
file(GLOB CORE_SOURCES ${ROOT}/core/*.cc)
add_library(fuzz_parsers STATIC
  ${CORE_SOURCES}
  ${ROOT}/scenarios/scenario.cc
  ${ROOT}/datasets/nuscenes.cc
  ${ROOT}/metrics/regression.cc
  ${ROOT}/openloop/prediction.cc
  ${ROOT}/model/checkpoint_file.cc)
target_include_directories(fuzz_parsers PUBLIC ${ROOT})
target_compile_definitions(fuzz_parsers PUBLIC OCCLOOP_SOURCE_DIR="${ROOT}" OCCLOOP_VERSION="fuzz")
target_compile_options(fuzz_parsers PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(fuzz_parsers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog yaml-cpp PkgConfig::LIBZIP)

foreach(target scenario suite nuscenes_tables npz prediction summary checkpoint)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE fuzz_parsers)
endforeach()
