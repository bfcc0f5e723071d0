# The bad-input corpus (tests/data/bad/) through the commands that read it.
occloop_add_test(NAME apps_bad_input_test SOURCES bad_input_test.cc LIBS occloop_core LABELS bad_input TIMEOUT 300)
add_dependencies(apps_bad_input_test occloop)
target_compile_definitions(apps_bad_input_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")

# Sim-only runs never load the torch plugin; a model run without it fails naming it.
occloop_add_test(NAME apps_torch_plugin_test SOURCES torch_plugin_test.cc LIBS occloop_core TIMEOUT 300)
add_dependencies(apps_torch_plugin_test occloop)
target_compile_definitions(apps_torch_plugin_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")

# --planner-config (docs/planner-config.md) through the built occloop: the
# file reaches episode, forked and exec'd workers and run.yaml; resume
# refuses a changed one; bad files exit 2 with one line naming file and key.
occloop_add_test(NAME apps_planner_config_test SOURCES planner_config_cli_test.cc LIBS occloop_core TIMEOUT 300)
add_dependencies(apps_planner_config_test occloop)
target_compile_definitions(apps_planner_config_test PRIVATE OCCLOOP_BIN="$<TARGET_FILE:occloop>")
