// The entry point of liboccloop_torch.so (model/torch_backend.h).
#include "model/torch_backend.h"

extern "C" const occloop::model::TorchBackend* occloop_torch_backend() {
  namespace impl = occloop::model::impl;
  static const occloop::model::TorchBackend backend{
      occloop::model::kTorchBackendAbi,
      &impl::LoadPreWorldModel,
      &impl::MakeUntrainedPreWorldModel,
      &impl::LoadTorchScriptModel,
      &impl::PreWorldParameterCount,
      &impl::ReadCheckpointInfo,
      &impl::RewriteCheckpointConfig,
      &impl::Train,
      &impl::SetIntraOpThreads,
      &impl::BlasThreads};
  return &backend;
}
