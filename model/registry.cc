#include "model/registry.h"

#include <stdexcept>

#include "core/error.h"
#include "core/io.h"
#include "core/number_text.h"
#include "model/checkpoint_file.h"
#include "model/config.h"
#include "model/preworld_model.h"

namespace occloop::model {

namespace {

/// Splits ",key=value" options off out->arg (the path keeps everything
/// before the first comma).
void ParsePreWorldOptions(const std::string& spec, ModelSpec* out) {
  const size_t comma = out->arg.find(',');
  if (comma == std::string::npos) return;
  std::string rest = out->arg.substr(comma + 1);
  out->arg.resize(comma);
  const std::string expected = std::string("expected ") + kFreeLogitMarginOption + "=<finite number>";
  while (!rest.empty()) {
    const size_t next = rest.find(',');
    const std::string option = rest.substr(0, next);
    rest = next == std::string::npos ? "" : rest.substr(next + 1);
    const size_t eq = option.find('=');
    if (eq == std::string::npos || option.substr(0, eq) != kFreeLogitMarginOption) {
      throw InputError("--model", spec, "unknown option '" + option + "' (" + expected + ")");
    }
    const std::string text = option.substr(eq + 1);
    const std::optional<double> value = ParseFiniteNumber(text);
    if (!value) throw InputError("--model", spec, expected + ", got '" + text + "'");
    out->free_logit_margin = *value;
  }
}

}  // namespace


ModelSpec ParseModelSpec(const std::string& spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos || colon + 1 >= spec.size()) {
    throw InputError("--model", spec, std::string("expected ") + kModelSpecHelp);
  }
  const std::string kind = spec.substr(0, colon);
  ModelSpec out;
  out.arg = spec.substr(colon + 1);
  if (kind == "preworld" || kind == "preworld-untrained") {
    out.kind = kind == "preworld" ? ModelKind::kPreWorld : ModelKind::kPreWorldUntrained;
    ParsePreWorldOptions(spec, &out);
  } else if (kind == "torchscript") {
    out.kind = ModelKind::kTorchScript;
  } else if (kind == "copy-paste") {
    out.kind = ModelKind::kCopyPaste;
    ParseModelSpec(out.arg);  // a bad inner spec fails here, before anything loads
  } else {
    throw InputError("--model", spec, "unknown model kind '" + kind + "' (expected " + kModelSpecHelp + ")");
  }
  return out;
}

std::unique_ptr<WorldModel> LoadModel(const std::string& spec, int threads) {
  if (threads < 0) throw std::invalid_argument("LoadModel: threads must be >= 0, got " + std::to_string(threads));
  const ModelSpec s = ParseModelSpec(spec);
  switch (s.kind) {
    case ModelKind::kPreWorld:
      return LoadPreWorldModel(s.arg, threads, OccupancySource::kAuto, s.free_logit_margin);
    case ModelKind::kPreWorldUntrained: {
      PreWorldConfig config = LoadPreWorldConfig(s.arg);
      if (threads > 0) config.train.threads = threads;
      if (s.free_logit_margin) config.occ_head.free_logit_margin = *s.free_logit_margin;
      return MakeUntrainedPreWorldModel(config);
    }
    case ModelKind::kTorchScript:
      return LoadTorchScriptModel(s.arg);
    case ModelKind::kCopyPaste:
      return MakeCopyPasteModel(LoadModel(s.arg, threads));
  }
  throw std::logic_error("LoadModel: unhandled model kind");
}

std::optional<ImageSize> ModelInputSize(const std::string& spec) {
  const ModelSpec s = ParseModelSpec(spec);
  switch (s.kind) {
    case ModelKind::kCopyPaste:
      return ModelInputSize(s.arg);
    case ModelKind::kPreWorldUntrained: {
      const PreWorldConfig config = LoadPreWorldConfig(s.arg);
      return ImageSize{config.image_width, config.image_height};
    }
    case ModelKind::kPreWorld: {
      if (!FileExists(s.arg)) throw InputError(s.arg, "", "checkpoint file not found");
      const CheckpointImageSize size = ReadCheckpointImageSize(ReadFileToString(s.arg), s.arg);
      return ImageSize{size.width, size.height};
    }
    case ModelKind::kTorchScript:
      return std::nullopt;
  }
  throw std::logic_error("ModelInputSize: unhandled model kind");
}

}  // namespace occloop::model
