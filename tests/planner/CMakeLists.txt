occloop_add_test(NAME planner_collision_test SOURCES collision_test.cc LIBS occloop_planner TIMEOUT 60)
occloop_add_test(NAME planner_tracker_test SOURCES tracker_test.cc LIBS occloop_planner TIMEOUT 60)
