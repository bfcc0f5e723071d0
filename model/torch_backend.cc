#include "model/torch_backend.h"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

#include "core/log.h"

#ifndef OCCLOOP_TORCH_PLUGIN_PATH
#error "OCCLOOP_TORCH_PLUGIN_PATH: model/CMakeLists.txt defines where the build writes liboccloop_torch.so"
#endif

namespace occloop::model {

namespace {

std::atomic<const TorchBackend*> g_backend{nullptr};

std::string PluginPath() {
  const char* env = std::getenv(kTorchPluginEnv);
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(OCCLOOP_TORCH_PLUGIN_PATH);
}

const TorchBackend* LoadBackend() {
  const std::string path = PluginPath();
  // RTLD_NODELETE: models made by the plugin may outlive every handle.
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw std::runtime_error("cannot load the torch model backend " + path + ": " + (why ? why : "unknown error") +
                             " (build it with `make build`, or point " + kTorchPluginEnv + " at it)");
  }
  using EntryFn = const TorchBackend* (*)();
  auto entry = reinterpret_cast<EntryFn>(::dlsym(handle, "occloop_torch_backend"));
  if (entry == nullptr) {
    throw std::runtime_error("the torch model backend " + path + " has no occloop_torch_backend(): not an occloop plugin");
  }
  const TorchBackend* backend = entry();
  if (backend == nullptr || backend->abi != kTorchBackendAbi) {
    throw std::runtime_error("the torch model backend " + path + " is of ABI version " +
                             std::to_string(backend ? backend->abi : -1) + ", this occloop needs " +
                             std::to_string(kTorchBackendAbi) + ": rebuild (`make build`)");
  }
  Log().debug("loaded the torch model backend {}", path);
  return backend;
}

}  // namespace

const TorchBackend& Torch() {
  static std::mutex mutex;
  if (const TorchBackend* b = g_backend.load(std::memory_order_acquire)) return *b;
  std::lock_guard<std::mutex> lock(mutex);
  if (const TorchBackend* b = g_backend.load(std::memory_order_relaxed)) return *b;
  const TorchBackend* b = LoadBackend();
  g_backend.store(b, std::memory_order_release);
  return *b;
}

bool TorchBackendLoaded() { return g_backend.load(std::memory_order_acquire) != nullptr; }

// ------------------------------------------------ the public entry points

std::unique_ptr<WorldModel> LoadPreWorldModel(const std::string& ckpt_path, int threads, OccupancySource source,
                                              std::optional<double> free_logit_margin) {
  return Torch().load_preworld(ckpt_path, threads, source, free_logit_margin);
}

std::unique_ptr<WorldModel> MakeUntrainedPreWorldModel(const PreWorldConfig& config, OccupancySource source) {
  return Torch().make_untrained_preworld(config, source);
}

std::unique_ptr<WorldModel> LoadTorchScriptModel(const std::string& path) { return Torch().load_torchscript(path); }

int64_t PreWorldParameterCount(const PreWorldConfig& config) { return Torch().parameter_count(config); }

CheckpointInfo ReadCheckpointInfo(const std::string& ckpt_path) { return Torch().read_checkpoint_info(ckpt_path); }

void RewriteCheckpointConfig(const std::string& in_path, const PreWorldConfig& config, const std::string& out_path) {
  Torch().rewrite_checkpoint_config(in_path, config, out_path);
}

TrainResult Train(const PreWorldConfig& config, const TrainOptions& options, const SampleSource& train,
                  const SampleSource* validation) {
  return Torch().train(config, options, train, validation);
}

void SetIntraOpThreads(int threads) { Torch().set_intra_op_threads(threads); }

int BlasThreads() { return Torch().blas_threads(); }

}  // namespace occloop::model
