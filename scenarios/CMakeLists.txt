# scenarios/: scenario + suite YAML loading, network and demand generation.
add_library(occloop_scenarios scenario.cc)
target_include_directories(occloop_scenarios PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_scenarios PUBLIC occloop_sim PRIVATE occloop_warnings)
