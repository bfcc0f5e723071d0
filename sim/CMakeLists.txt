# sim/: TrafficSim over libsumo (in process).
add_library(occloop_sim sumo_frames.cc static_map_builder.cc traffic_sim.cc)
target_include_directories(occloop_sim PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_sim PUBLIC occloop_core libsumo::libsumo PRIVATE occloop_warnings)
