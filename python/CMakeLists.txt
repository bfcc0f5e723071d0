# The `occloop` Python module (python/README.md): pybind11 + Debian's
# /usr/bin/python3 (the python3 on PATH may be another build without Debian's
# numpy and pytest). Written to build/python/occloop*.so; PYTHONPATH=build/python.
if(NOT DEFINED Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the occloop module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "occloop Python module: not built (needs pybind11-dev and python3-dev; scripts/install-deps.sh)")
  return()
endif()

# Target occloop_python (the CLI is target occloop); the module's name is occloop.
# NO_EXTRAS: no LTO or strip (the link is otherwise ~40 s of serial LTRANS on every runner change).
pybind11_add_module(occloop_python MODULE NO_EXTRAS occloop_module.cc ${OCCLOOP_ROOT}/apps/loop_args.cc)
set_target_properties(occloop_python PROPERTIES
  OUTPUT_NAME occloop
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(occloop_python PRIVATE ${OCCLOOP_ROOT})
target_link_libraries(occloop_python PRIVATE occloop_runner occloop_openloop occloop_metrics occloop_planner
  occloop_model occloop_core CLI11::CLI11 occloop_warnings)
# Exec'd workers (runs with a model) are the CLI, not the interpreter.
target_compile_definitions(occloop_python PRIVATE OCCLOOP_CLI_PATH="$<TARGET_FILE:occloop>")
add_dependencies(occloop_python occloop occloop_torch)

# python/tests (pytest): the module against the CLI; label python.
if(OCCLOOP_BUILD_TESTS)
  add_test(NAME python_api_test
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python_api_test PROPERTIES LABELS python TIMEOUT 180 RESOURCE_LOCK python_api_test
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SUMO_HOME=/usr/share/sumo;OCCLOOP_CLI=$<TARGET_FILE:occloop>")
endif()
