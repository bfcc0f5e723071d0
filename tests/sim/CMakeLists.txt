occloop_add_test(NAME sim_test SOURCES traffic_sim_test.cc sumo_frames_test.cc route_centreline_test.cc LIBS occloop_sim LABELS sim TIMEOUT 120)
