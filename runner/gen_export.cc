// The export's plan, its worker pool and the merge of the parts
// (runner/gen_export.h). The drive itself is gen_scene.cc.
#include "runner/gen_export.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <iostream>
#include <stdexcept>

#include "core/io.h"
#include "datasets/nuscenes.h"
#include "datasets/nuscenes_export.h"

namespace occloop {
namespace {

std::string PartDir(const GenExportOptions& options, const SuiteEntry& entry) {
  return options.out_dir + "/.parts/" + entry.run_id();
}

bool PartDone(const GenExportOptions& options, const SuiteEntry& entry) {
  return FileExists(PartDir(options, entry) + "/done");
}

GenSceneReport RunScene(const GenExportOptions& options, const GenExportPlan& plan, size_t entry_index) {
  const SuiteEntry& entry = plan.suite.entries[entry_index];
  GenSceneReport report;
  report.entry_index = entry_index;
  report.entries = plan.suite.entries.size();
  report.run_id = entry.run_id();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    report.keyframes = GenerateScene(options, entry, entry_index);
    report.ok = true;
  } catch (const std::exception& e) {
    report.error = e.what();
  }
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

// The body of worker `worker` of `workers`: its share of plan.pending. Never returns.
[[noreturn]] void ServeGenWorker(const GenExportOptions& options, const GenExportPlan& plan, size_t worker,
                                 size_t workers, const std::function<void(const GenSceneReport&)>& on_scene) {
  int rc = 0;
  for (size_t n = worker; n < plan.pending.size(); n += workers) {
    const GenSceneReport report = RunScene(options, plan, plan.pending[n]);
    if (!report.ok) rc = 1;
    if (on_scene) on_scene(report);
  }
  std::cerr.flush();
  ::_exit(rc);
}

// Forks the workers and waits for them; returns how many failed.
size_t RunWorkers(const GenExportOptions& options, const GenExportPlan& plan,
                  const std::function<void(const GenSceneReport&)>& on_scene) {
  const size_t workers = std::max<size_t>(1, std::min<size_t>(static_cast<size_t>(options.jobs), plan.pending.size()));
  std::vector<pid_t> pids;
  for (size_t w = 0; w < workers && !plan.pending.empty(); ++w) {
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("gen: fork failed");
    if (pid == 0) ServeGenWorker(options, plan, w, workers, on_scene);
    pids.push_back(pid);
  }
  size_t failed = 0;
  for (pid_t pid : pids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) ++failed;
  }
  return failed;
}

NuScenesTables MergeParts(const GenExportOptions& options, const Suite& suite) {
  NuScenesTables all;
  for (const SuiteEntry& e : suite.entries) AppendSceneTables(ReadNuScenes(PartDir(options, e), "tables"), &all);
  return all;
}

size_t NewKeyframes(const GenExportPlan& plan, const NuScenesTables& all) {
  size_t keyframes = 0;
  for (size_t i : plan.pending) {
    for (const NuScene& s : all.scene) {
      if (s.name == plan.suite.entries[i].run_id()) keyframes += s.nbr_samples;
    }
  }
  return keyframes;
}

}  // namespace

void GenExportOptions::Validate() const {
  if (suite_file.empty()) throw std::invalid_argument("GenExportOptions: suite_file is empty");
  if (out_dir.empty()) throw std::invalid_argument("GenExportOptions: out_dir is empty");
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("GenExportOptions: resolution must be positive, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
  if (jobs <= 0) throw std::invalid_argument("GenExportOptions: jobs must be positive, got " + std::to_string(jobs));
  if (!(max_duration_s >= 0.0)) {
    throw std::invalid_argument("GenExportOptions: max_duration_s must be >= 0, got " + std::to_string(max_duration_s));
  }
}

std::string GenExportOptions::CacheDir() const { return cache_dir.empty() ? out_dir + "/.cache" : cache_dir; }

GenExportPlan PlanGenExport(const GenExportOptions& options) {
  options.Validate();
  GenExportPlan plan;
  plan.suite = LoadSuite(options.suite_file);
  MakeDirs(options.out_dir);
  for (size_t i = 0; i < plan.suite.entries.size(); ++i) {
    if (PartDone(options, plan.suite.entries[i])) ++plan.done_before;
    else plan.pending.push_back(i);
  }
  return plan;
}

GenExportResult ExportDataset(const GenExportOptions& options, const GenExportPlan& plan,
                              const std::function<void(const GenSceneReport&)>& on_scene) {
  options.Validate();
  GenExportResult result;
  result.entries = plan.suite.entries.size();
  result.workers_failed = RunWorkers(options, plan, on_scene);
  for (const SuiteEntry& e : plan.suite.entries) result.failed += !PartDone(options, e);
  if (!result.complete()) return result;
  const NuScenesTables all = MergeParts(options, plan.suite);
  result.version = "v1.0-" + plan.suite.name;
  WriteNuScenes(options.out_dir, result.version, all);
  result.scenes = all.scene.size();
  result.keyframes = all.sample.size();
  result.annotations = all.sample_annotation.size();
  result.new_keyframes = NewKeyframes(plan, all);
  return result;
}

}  // namespace occloop
