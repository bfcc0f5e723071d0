# The two-stage overfit takes ~4 min: COST starts it first under ctest -j.
occloop_add_test(NAME model_train_test SOURCES model_train_test.cc LIBS occloop_fixtures_model occloop_torch occloop_occupancy_metrics
                 TIMEOUT 900 COST 1000)

occloop_add_test(NAME model_core_test SOURCES model_core_test.cc LIBS occloop_fixtures_model occloop_torch)
target_precompile_headers(model_core_test PRIVATE <torch/torch.h>)

# Links only the torch-free library: the plugin loads on the first LoadModel.
occloop_add_test(NAME model_registry_test SOURCES registry_test.cc LIBS occloop_model)
