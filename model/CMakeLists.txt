# model/ is two libraries (model/torch_backend.h):
#   occloop_model  torch-free: the WorldModel interface, the model-spec
#                  registry, configs, training samples, checkpoint sniffing,
#                  and the entry points that forward to the plugin;
#   occloop_torch  liboccloop_torch.so, everything that needs libtorch,
#                  loaded with dlopen on first use (tests of the network link
#                  it directly).
add_library(occloop_model SHARED
  config.cc
  world_model.cc
  training_data.cc
  checkpoint_file.cc
  registry.cc
  distributed.cc
  torch_backend.cc)
target_include_directories(occloop_model PUBLIC ${OCCLOOP_ROOT})
target_link_libraries(occloop_model PUBLIC occloop_core PRIVATE occloop_warnings ${CMAKE_DL_LIBS})

# Global so that targets linking occloop_torch in other folders (tests, bench) see torch.
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(Torch REQUIRED)
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL OFF)

add_library(occloop_torch SHARED
  preworld_net.cc
  losses.cc
  trainer.cc
  data_parallel.cc
  threads.cc
  preworld_model.cc
  torch_plugin.cc)
# Torch is public: the internal headers (preworld_net.h, losses.h) are used by tests/model and bench/model.
target_link_libraries(occloop_torch PUBLIC occloop_model ${TORCH_LIBRARIES}
  PRIVATE occloop_occupancy_metrics occloop_warnings ${CMAKE_DL_LIBS})
target_include_directories(occloop_torch SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
target_precompile_headers(occloop_torch PRIVATE <torch/torch.h>)

target_compile_definitions(occloop_model PRIVATE OCCLOOP_TORCH_PLUGIN_PATH="$<TARGET_FILE:occloop_torch>")
# The plugin keeps its copy of the occupancy metrics to itself.
target_link_options(occloop_torch PRIVATE "LINKER:--exclude-libs,liboccloop_occupancy_metrics.a")
