# The bad-input corpus (tests/data/bad/) through the commands that read it.
occloop_add_test(NAME apps_bad_input_test SOURCES bad_input_test.cc LIBS occloop_core LABELS bad_input TIMEOUT 300)
add_dependencies(apps_bad_input_test occloop)
target_compile_definitions(apps_bad_input_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
