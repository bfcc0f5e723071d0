occloop_add_test(NAME datasets_test
  SOURCES npz_test.cc nuscenes_test.cc nuscenes_export_test.cc
  LIBS occloop_datasets occloop_core)
# The gen round trip drives the occloop binary and replays the drive in-process.
occloop_add_test(NAME datasets_gen_test
  SOURCES gen_test.cc
  LIBS occloop_datasets occloop_render occloop_sim occloop_scenarios
  TIMEOUT 300)
add_dependencies(datasets_gen_test occloop)
# NuScenesSampleSource reads a smoke-suite export generated (and cached in the
# build folder) by the occloop binary.
occloop_add_test(NAME datasets_sample_source_test
  SOURCES sample_source_test.cc
  LIBS occloop_datasets occloop_core
  TIMEOUT 300)
add_dependencies(datasets_sample_source_test occloop)
