// `occloop train --config CFG --stage pretrain|finetune --data DIR --out CKPT
//  [--init CKPT] [--scenes N | --split FILE] [--epochs N] [--resume] [--seed S]
//  [--val DIR] [--val-scenes N] [--threads N]`: two-stage PreWorld training
// (model/trainer.h Train) on a nuScenes/Occ3D tree written by `occloop gen`
// (datasets/sample_source.h, streamed sample by sample).
//
// pretrain reads only the 2D labels (depth, semantics, RGB of the current,
// history and future keyframes); finetune reads only the 3D labels
// (labels.npz) and the ego trajectories. A checkpoint is written after every
// epoch; --resume continues from --out. Progress lines (loss terms, samples/s,
// ETA) go to the log (stderr); one summary line per epoch goes to stdout,
// with the validation occupancy and forecasting mIoU when --val is given.
// Bad config, data or checkpoint: one line on stderr, exit 2.
#include <iostream>
#include <memory>
#include <string>

#include "apps/command_registry.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "datasets/sample_source.h"
#include "model/config.h"
#include "model/trainer.h"

namespace occloop::apps {
namespace {

struct TrainArgs {
  std::string config, stage, data, out, init, split, val;
  int scenes = -1, val_scenes = -1, epochs = -1, threads = 0;
  double checkpoint_every_s = 600.0, time_limit_s = 0.0;
  int64_t seed = -1;
  bool resume = false;
};

std::string Fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

int RunTrain(const TrainArgs& args) {
  model::PreWorldConfig config = model::LoadPreWorldConfig(args.config);
  if (args.seed >= 0) config.train.seed = static_cast<int>(args.seed);
  const model::TrainStage stage = model::ParseTrainStage(args.stage);
  const bool pretrain = stage == model::TrainStage::kPretrain;

  NuScenesSampleOptions so;
  so.image_width = config.image_width;
  so.image_height = config.image_height;
  so.history_frames = pretrain ? std::max(config.history_frames, config.render.neighbor_frames) : config.history_frames;
  so.future_frames = kHorizonWaypoints;
  so.labels_2d = pretrain;
  so.occupancy = !pretrain;
  so.max_scenes = args.scenes;
  if (!args.split.empty()) so.scenes = ReadSceneList(args.split);
  const NuScenesSampleSource train(args.data, so);
  if (train.size() == 0) {
    throw InputError(args.data, "samples", "no usable keyframe for " + args.stage + " (" +
                                               std::to_string(train.num_skipped()) + " skipped)");
  }
  std::unique_ptr<NuScenesSampleSource> val;
  if (!args.val.empty()) {
    NuScenesSampleOptions vo = so;
    vo.history_frames = config.history_frames;
    vo.labels_2d = false;
    vo.occupancy = true;
    vo.scenes.clear();
    vo.max_scenes = args.val_scenes;
    val = std::make_unique<NuScenesSampleSource>(args.val, vo);
  }
  std::cout << "train " << args.stage << ": config " << config.name << " (" << config.image_width << "x"
            << config.image_height << "), " << train.size() << " samples from " << train.num_scenes() << " scenes of "
            << args.data << " (" << train.num_skipped() << " skipped)";
  if (val) std::cout << ", validation " << val->size() << " samples from " << val->num_scenes() << " scenes";
  std::cout << ", seed " << config.train.seed << std::endl;

  model::TrainOptions opt;
  opt.stage = stage;
  opt.out_path = args.out;
  opt.init_path = args.init;
  opt.resume = args.resume;
  opt.epochs = args.epochs;
  opt.threads = args.threads;
  opt.checkpoint_every_s = args.checkpoint_every_s;
  opt.time_limit_s = args.time_limit_s;
  opt.on_epoch = [](const model::EpochStats& e) {
    std::cout << "epoch " << e.epoch << ": steps " << e.forecast_steps << " loss " << Fixed(e.loss);
    for (const auto& [k, v] : e.terms) std::cout << " " << k << " " << Fixed(v);
    std::cout << ", " << Fixed(e.samples_per_s, 2) << " samples/s";
    if (e.val_miou || e.val_forecast_miou) {
      std::cout << ", val mIoU " << (e.val_miou ? Fixed(*e.val_miou) : std::string("-")) << ", forecast mIoU "
                << (e.val_forecast_miou ? Fixed(*e.val_forecast_miou) : std::string("-"));
    } else {
      std::cout << ", no validation set";
    }
    std::cout << std::endl;
  };
  const model::TrainResult r = model::Train(config, opt, train, val.get());
  std::cout << args.out << ": " << args.stage << ", " << r.epochs.size() << " epochs run, " << r.parameters
            << " parameters" << std::endl;
  if (r.stopped_by_time_limit) {
    std::cout << args.out << ": time limit reached in epoch " << r.stopped_epoch << " after " << r.stopped_samples
              << " of " << r.stopped_epoch_size << " samples; run again with --resume to continue" << std::endl;
  }
  return 0;
}

const CommandRegistrar kRegistrar("train", [](CLI::App& app, int* exit_code) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand("train", "Train PreWorld (pretrain on 2D labels, finetune on 3D labels) on a dataset tree");
  cmd->add_option("--config", args->config, "Model config YAML (model/configs/*.yaml)")->required();
  cmd->add_option("--stage", args->stage, "pretrain or finetune")->required()->check(CLI::IsMember({"pretrain", "finetune"}));
  cmd->add_option("--data", args->data, "Training tree (occloop gen --out)")->required();
  cmd->add_option("--out", args->out, "Checkpoint written after every epoch")->required();
  cmd->add_option("--init", args->init, "Initial weights (finetune: the pretrain checkpoint)");
  auto* scenes = cmd->add_option("--scenes", args->scenes, "Use the first N scenes of the tree")->check(CLI::PositiveNumber);
  cmd->add_option("--split", args->split, "File of scene names to use, one per line")->excludes(scenes);
  cmd->add_option("--epochs", args->epochs, "Total epochs of the stage (default: the config's)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", args->resume, "Continue from --out when it exists (also from a mid-epoch checkpoint)");
  cmd->add_option("--checkpoint-every", args->checkpoint_every_s,
                  "Also write --out within an epoch every this many seconds (0: at epochs' ends only)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--time-limit", args->time_limit_s,
                  "Stop with a checkpoint after this many seconds of training (0: none); --resume continues")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", args->seed, "Override the config's train.seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--val", args->val, "Validation tree (occupancy mIoU per epoch)");
  cmd->add_option("--val-scenes", args->val_scenes, "Use the first N scenes of the validation tree")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->threads, "Intra-op threads (default: the config's train.threads)")->check(CLI::NonNegativeNumber);
  cmd->callback([&app, args, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    try {
      *exit_code = RunTrain(*args);
    } catch (const InputError& e) {
      std::cerr << "occloop train: " << e.what() << "\n";
      *exit_code = 2;
    }
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
