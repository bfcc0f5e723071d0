# occloop_planner: FCL collision checks, the trajectory tracker, baseline
# planners (constant velocity, IDM), the safety gate and the OMPL fallback.
#
# Debian's omplConfig.cmake lists the boost *.so development symlinks
# (libboost_serialization.so, ...) in OMPL_LIBRARIES, which only the
# libboost-*-dev packages ship; libompl.so records its boost dependencies
# itself, so link the OMPL library alone.
find_library(OCCLOOP_OMPL_LIBRARY NAMES ompl.${OMPL_VERSION} ompl HINTS ${OMPL_LIBRARY_DIRS} REQUIRED)

add_library(occloop_planner
  collision.cc
  tracker.cc
  planner.cc
  idm_planner.cc
  safety_gate.cc
  fallback_planner.cc
  gated_planner.cc
  trajectory_projection.cc
  planner_config.cc)
target_include_directories(occloop_planner PUBLIC ${OCCLOOP_ROOT})
target_include_directories(occloop_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(occloop_planner
  PUBLIC occloop_core Eigen3::Eigen
  PRIVATE fcl ${OCCLOOP_OMPL_LIBRARY} occloop_warnings)
