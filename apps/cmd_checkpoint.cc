// `occloop checkpoint CKPT`: what a PreWorld checkpoint holds (stage, epoch,
// parameters, whether it can resume training, the embedded config), and
// `--set KEY=VALUE --out NEW` to change the settings no weight depends on
// (model/config.h SetInferenceSetting), as the shipped model's occupancy
// decision margin was chosen on the validation suite (models/preworld-small/
// MODEL_CARD.md):
//
//   occloop checkpoint models/preworld-small/preworld-small.ckpt
//   occloop checkpoint IN.ckpt --set occ_head.free_logit_margin=2 --out OUT.ckpt
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "apps/command_registry.h"
#include "core/error.h"
#include "model/config.h"
#include "model/preworld_model.h"

namespace occloop::apps {
namespace {

struct CheckpointArgs {
  std::string path;
  std::vector<std::string> settings;
  std::string out;
};

void PrintInfo(const std::string& path, const model::CheckpointInfo& info) {
  std::cout << "checkpoint: " << path << "\nstage: " << info.stage << "\nepochs completed: " << info.epoch << "\n";
  if (info.epoch_samples > 0) std::cout << "written within epoch " << info.epoch + 1 << " after " << info.epoch_samples << " samples\n";
  std::cout << "parameters: " << info.parameters << "\noptimizer state: " << (info.has_optimizer ? "yes (can resume training)" : "no")
            << "\nconfig:\n"
            << model::PreWorldConfigToYaml(info.config) << "\n";
}

const CommandRegistrar kRegistrar("checkpoint", [](CLI::App& app, int* exit_code) {
  auto a = std::make_shared<CheckpointArgs>();
  CLI::App* cmd = app.add_subcommand("checkpoint", "Show a PreWorld checkpoint, or change its inference settings");
  cmd->add_option("ckpt", a->path, "checkpoint written by `occloop train`")->required();
  cmd->add_option("--set", a->settings,
                  "KEY=VALUE, repeatable: occ_head.free_logit_margin, render.density_threshold or train.threads");
  cmd->add_option("--out", a->out, "where --set writes the changed checkpoint (may be CKPT itself)");
  cmd->callback([a, exit_code] {
    model::CheckpointInfo info = model::ReadCheckpointInfo(a->path);
    if (a->settings.empty()) {
      if (!a->out.empty()) throw InputError("--out", "", "expected --set KEY=VALUE with --out");
      PrintInfo(a->path, info);
      *exit_code = 0;
      return;
    }
    if (a->out.empty()) throw InputError("--out", "", "expected --out NEW.ckpt with --set");
    for (const std::string& s : a->settings) {
      const size_t eq = s.find('=');
      if (eq == std::string::npos) throw InputError("--set", s, "expected KEY=VALUE");
      model::SetInferenceSetting(&info.config, s.substr(0, eq), s.substr(eq + 1));
    }
    model::RewriteCheckpointConfig(a->path, info.config, a->out);
    std::cout << "wrote " << a->out << " (" << a->settings.size() << " setting" << (a->settings.size() == 1 ? "" : "s")
              << " changed; no optimizer state)\n";
    *exit_code = 0;
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
