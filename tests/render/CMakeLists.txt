occloop_add_test(NAME render_test
  SOURCES scene_test.cc rasteriser_test.cc voxeliser_test.cc
  LIBS occloop_render)
