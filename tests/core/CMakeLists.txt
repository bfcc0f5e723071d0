occloop_add_test(NAME core_test
  SOURCES geometry_test.cc yaml_util_test.cc yaml_archive_test.cc io_test.cc number_text_test.cc occ3d_test.cc
  LIBS occloop_core)
