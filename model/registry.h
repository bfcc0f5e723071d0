// Model specs: the one place that knows which world models exist and how a
// spec string names one. Every command that takes --model asks it
// (`run`, `episode`, `worker`, `openloop`), and their help texts print
// kModelSpecHelp.
//
//   preworld:CKPT               a checkpoint written by `occloop train`
//   preworld:CKPT,free_logit_margin=M
//                               the same with the occupancy decision margin M
//                               (logits; model/config.h OccHeadConfig) in
//                               place of the checkpoint's; also after
//                               preworld-untrained:CONFIG
//   preworld-untrained:CONFIG   PreWorld freshly initialised from a config YAML
//                               (model/configs/*.yaml) with torch seed
//                               train.seed: deterministic weights, for tests
//                               and latency benchmarks
//   torchscript:PATH            an external TorchScript module (model/README.md)
//   copy-paste:<spec>           the Copy&Paste baseline around <spec>
//
// Parsing and the input size need no torch; loading a model loads the torch
// backend (model/torch_backend.h).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "model/world_model.h"

namespace occloop::model {

inline constexpr const char* kModelSpecHelp =
    "preworld:CKPT[,free_logit_margin=M], preworld-untrained:CONFIG[,free_logit_margin=M], torchscript:PATH or "
    "copy-paste:<spec>";

/// The one option a PreWorld spec takes after its path.
inline constexpr const char* kFreeLogitMarginOption = "free_logit_margin";


enum class ModelKind { kPreWorld, kPreWorldUntrained, kTorchScript, kCopyPaste };

struct ModelSpec {
  ModelKind kind = ModelKind::kPreWorld;
  std::string arg;  ///< the checkpoint, config or module path; the inner spec for copy-paste
  std::optional<double> free_logit_margin;  ///< preworld kinds: ",free_logit_margin=M"
};

/// @throws InputError (key "--model") naming the spec and the known kinds.
ModelSpec ParseModelSpec(const std::string& spec);

/// Loads the model a spec names. `threads` > 0 fixes torch's intra-op
/// threads (so results do not depend on -j); 0 keeps the config's
/// train.threads.
/// @throws InputError for a bad spec or a file that cannot be loaded.
std::unique_ptr<WorldModel> LoadModel(const std::string& spec, int threads = 0);

struct ImageSize {
  int width = 0, height = 0;
};

/// The per-camera image size the model takes, read without loading it: the
/// config's image_width x image_height (a checkpoint's embedded config for
/// preworld), the inner model's for copy-paste; nullopt for torchscript,
/// which takes any size.
/// @throws InputError for a bad spec, a missing file or a checkpoint without a
///   readable embedded config.
std::optional<ImageSize> ModelInputSize(const std::string& spec);

}  // namespace occloop::model
