# PreWorld in libtorch behind the plain WorldModel interface (model/world_model.h).
# Global so that targets linking occloop_model in other folders (apps, bench) see torch.
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(Torch REQUIRED)
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL OFF)

add_library(occloop_model
  config.cc
  world_model.cc
  preworld_net.cc
  losses.cc
  trainer.cc
  threads.cc
  preworld_model.cc)
target_include_directories(occloop_model PUBLIC ${OCCLOOP_ROOT})
# Torch is public: model/ internal headers (preworld_net.h, losses.h) are used by tests/model.
target_link_libraries(occloop_model PUBLIC occloop_core ${TORCH_LIBRARIES} PRIVATE occloop_warnings ${CMAKE_DL_LIBS})
target_include_directories(occloop_model SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
target_precompile_headers(occloop_model PRIVATE <torch/torch.h>)
