// `occloop train --config CFG --stage pretrain|finetune --data DIR --out CKPT
//  [--init CKPT] [--scenes N | --split FILE] [--epochs N] [--resume] [--seed S]
//  [--val DIR] [--val-scenes N] [--threads N] [--accumulate N] [--nproc N]
//  [--dist-timeout S]`: two-stage PreWorld training (model/trainer.h Train)
// on a nuScenes/Occ3D tree written by `occloop gen`
// (datasets/sample_source.h, streamed sample by sample).
//
// Data-parallel (model/README.md "Data-parallel training"): launched as
// torchrun launches (MASTER_ADDR, MASTER_PORT, RANK, WORLD_SIZE; under srun
// SLURM_PROCID / SLURM_NTASKS stand for the last two), each process is one
// rank; with --nproc N this process starts N ranks of itself on localhost and
// waits for them. Rank 0 alone prints and writes the checkpoint. A rank that
// dies or stops answering ends the job: one error line, non-zero exit, within
// --dist-timeout seconds.
//
// pretrain reads only the 2D labels (depth, semantics, RGB of the current,
// history and future keyframes); finetune reads only the 3D labels
// (labels.npz) and the ego trajectories. A checkpoint is written after every
// epoch; --resume continues from --out. Progress lines (loss terms, samples/s,
// ETA) go to the log (stderr); one summary line per epoch goes to stdout,
// with the validation occupancy and forecasting mIoU when --val is given.
// Bad config, data or checkpoint: one line on stderr, exit 2.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/command_registry.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "datasets/sample_source.h"
#include "model/config.h"
#include "model/distributed.h"
#include "model/trainer.h"

namespace occloop::apps {
namespace {

struct TrainArgs {
  std::string config, stage, data, split, val;
  int scenes = -1, val_scenes = -1, nproc = 0;
  double dist_timeout_s = 60.0;
  int64_t seed = -1;
  /// The trainer's options the command line sets as they are (--out, --init,
  /// --resume, --epochs, --threads, --checkpoint-every, --time-limit,
  /// --accumulate), their defaults TrainOptions'; RunTrain adds the stage,
  /// the ranks and the per-epoch line.
  model::TrainOptions train;
};

std::string Fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// ---- --nproc: ranks on this machine ----

/// A TCP port free on the loopback interface now (the kernel's choice).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(std::string("--nproc: socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof(a);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) throw std::runtime_error(std::string("--nproc: no free port: ") + std::strerror(err));
  return ntohs(a.sin_port);
}

/// This process's command line without --nproc.
std::vector<std::string> ArgsWithoutNproc() {
  const std::string raw = ReadFileToString("/proc/self/cmdline");
  std::vector<std::string> args;
  for (size_t i = 0; i < raw.size();) {
    const size_t end = raw.find('\0', i);
    args.push_back(raw.substr(i, end - i));
    i = end == std::string::npos ? raw.size() : end + 1;
  }
  std::vector<std::string> out;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--nproc") {
      ++i;
    } else if (args[i].rfind("--nproc=", 0) != 0) {
      out.push_back(args[i]);
    }
  }
  return out;
}

/// Starts n ranks of this command on localhost and waits for them. The first
/// that fails stops the others; a rank killed by a signal is one line here
/// (a rank that exits with an error has printed its own).
int LaunchRanks(int n) {
  const std::string port = std::to_string(FreePort());
  const std::vector<std::string> args = ArgsWithoutNproc();
  std::vector<pid_t> pids(static_cast<size_t>(n), -1);
  for (int r = 0; r < n; ++r) {
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error(std::string("--nproc: fork: ") + std::strerror(errno));
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", port.c_str(), 1);
      ::setenv("WORLD_SIZE", std::to_string(n).c_str(), 1);
      ::setenv("RANK", std::to_string(r).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv("/proc/self/exe", argv.data());
      std::fprintf(stderr, "occloop train: --nproc: exec: %s\n", std::strerror(errno));
      ::_exit(127);
    }
    pids[static_cast<size_t>(r)] = pid;
  }
  int rc = 0, left = n;
  while (left > 0) {
    int status = 0;
    const pid_t p = ::waitpid(-1, &status, 0);
    if (p < 0 && errno == EINTR) continue;
    if (p < 0) break;
    const auto it = std::find(pids.begin(), pids.end(), p);
    if (it == pids.end()) continue;
    *it = -1;
    --left;
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (ok || rc != 0) continue;
    rc = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
    if (WIFSIGNALED(status)) {
      std::cerr << "occloop train: rank " << (it - pids.begin()) << " of " << n << " (pid " << p
                << ") was killed by signal " << WTERMSIG(status) << " (" << ::strsignal(WTERMSIG(status))
                << "); the job is stopped\n";
    }
    for (const pid_t q : pids)
      if (q > 0) {
        ::kill(q, SIGTERM);
        ::kill(q, SIGCONT);  // a stopped rank handles SIGTERM once continued
      }
  }
  return rc;
}

int RunTrain(const TrainArgs& args) {
  model::PreWorldConfig config = model::LoadPreWorldConfig(args.config);
  if (args.seed >= 0) config.train.seed = static_cast<int>(args.seed);
  const model::TrainStage stage = model::ParseTrainStage(args.stage);
  const model::DistributedOptions dist = model::DistributedOptionsFromEnv(args.dist_timeout_s);
  const bool rank0 = dist.rank == 0;
  if (!rank0) SetLogLevel("warn");  // rank 0 logs the run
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
  if (rank0) std::cout << "train " << args.stage << ": config " << config.name << " (" << config.image_width << "x"
            << config.image_height << "), " << train.size() << " samples from " << train.num_scenes() << " scenes of "
            << args.data << " (" << train.num_skipped() << " skipped)";
  if (rank0 && val) std::cout << ", validation " << val->size() << " samples from " << val->num_scenes() << " scenes";
  if (rank0 && dist.enabled()) std::cout << ", " << dist.world_size << " ranks";
  if (rank0) std::cout << ", seed " << config.train.seed << std::endl;

  model::TrainOptions opt = args.train;
  opt.stage = stage;
  opt.distributed = dist;
  opt.on_epoch = [rank0](const model::EpochStats& e) {
    if (!rank0) return;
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
  if (!rank0) return 0;
  std::cout << opt.out_path << ": " << args.stage << ", " << r.epochs.size() << " epochs run, " << r.parameters
            << " parameters" << std::endl;
  if (r.stopped_by_time_limit) {
    std::cout << opt.out_path << ": time limit reached in epoch " << r.stopped_epoch << " after " << r.stopped_samples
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
  cmd->add_option("--out", args->train.out_path, "Checkpoint written after every epoch")->required();
  cmd->add_option("--init", args->train.init_path, "Initial weights (finetune: the pretrain checkpoint)");
  auto* scenes = cmd->add_option("--scenes", args->scenes, "Use the first N scenes of the tree")->check(CLI::PositiveNumber);
  cmd->add_option("--split", args->split, "File of scene names to use, one per line")->excludes(scenes);
  cmd->add_option("--epochs", args->train.epochs, "Total epochs of the stage (default: the config's)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", args->train.resume, "Continue from --out when it exists (also from a mid-epoch checkpoint)");
  cmd->add_option("--checkpoint-every", args->train.checkpoint_every_s,
                  "Also write --out within an epoch every this many seconds (0: at epochs' ends only)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--time-limit", args->train.time_limit_s,
                  "Stop with a checkpoint after this many seconds of training (0: none); --resume continues")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", args->seed, "Override the config's train.seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--val", args->val, "Validation tree (occupancy mIoU per epoch)");
  cmd->add_option("--val-scenes", args->val_scenes, "Use the first N scenes of the validation tree")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->train.threads, "Intra-op threads (default: the config's train.threads)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--accumulate", args->train.accumulate,
                  "Batches of train.batch_size per optimiser step (per rank), their gradients averaged")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--nproc", args->nproc, "Data-parallel: start N ranks of this command on this machine")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--dist-timeout", args->dist_timeout_s,
                  "Data-parallel: seconds a rank waits for the others before the job fails")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([&app, args, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    try {
      *exit_code = args->nproc > 1 ? LaunchRanks(args->nproc) : RunTrain(*args);
    } catch (const InputError& e) {
      std::cerr << "occloop train: " << e.what() << "\n";
      *exit_code = 2;
    }
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
