#include "openloop/evaluate.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <unordered_set>

#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "openloop/dataset.h"
#include "datasets/splits.h"
#include "openloop/tables.h"

namespace occloop::openloop {

namespace {

using nlohmann::json;

/// Reasons every tree has (the end of each scene); logged at info, not warned.
bool ExpectedReason(const std::string& category) {
  return category == "no 6 future keyframes" || category == "no future keyframe";
}

json RunIdentity(const OpenLoopOptions& o, size_t samples) {
  return json{{"format", "occloop.openloop_run/1"}, {"dataroot", o.dataroot}, {"version", o.version},
              {"occ", o.occ_dir},                    {"split", o.split},       {"model", o.model_name},
              {"copy_paste", o.copy_paste},          {"limit", o.limit},       {"samples", samples},
              {"constant_velocity", o.constant_velocity}};
}

Baselines BaselinesOf(const OpenLoopOptions& o) { return Baselines{o.copy_paste, o.constant_velocity}; }

SampleScore EvaluateSample(const OpenLoopDataset& data, size_t i, SamplePredictor* predictor, const OpenLoopOptions& o) {
  try {
    std::optional<SkipReason> failure;
    const SampleGroundTruth gt = data.LoadGroundTruth(i, &failure);
    SamplePrediction pred;
    if (!failure) {
      try {
        predictor->Predict(data, i, gt, &pred, &failure);
      } catch (const std::exception& e) {
        failure = SkipReason{"prediction error", "sample " + data.token(i) + ": " + e.what()};
      }
    }
    if (!failure && !o.dump_dir.empty()) WriteDumpedPrediction(o.dump_dir, data.token(i), pred);
    return ScoreSample(gt, pred, failure, BaselinesOf(o));
  } catch (const std::exception& e) {
    SampleGroundTruth empty;
    empty.token = data.token(i);
    return ScoreSample(empty, SamplePrediction{}, SkipReason{"internal error", "sample " + data.token(i) + ": " + e.what()},
                       BaselinesOf(o));
  }
}

class ReasonLog {
 public:
  void Note(const SampleScore& s, std::map<std::string, std::string>* examples) {
    for (const auto& [metric, r] : s.skipped) {
      examples->emplace(r.category, r.message);
      const int n = ++seen_[r.category];
      if (n > kPerCategory) {
        if (n == kPerCategory + 1 && !ExpectedReason(r.category)) {
          Log().warn("further '{}' problems are counted, not logged", r.category);
        }
        continue;
      }
      if (ExpectedReason(r.category)) Log().debug("{}: left out: {}", metric, r.message);
      else Log().warn("{}: left out: {}", metric, r.message);
    }
  }

 private:
  static constexpr int kPerCategory = 5;
  std::map<std::string, int> seen_;
};

}  // namespace

namespace {
std::string Duration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "--:--";
  const long t = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof(buf), "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof(buf), "%ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

std::string FormatOpenLoopProgress(const OpenLoopProgress& p, int bar_width) {
  const double frac = p.total ? static_cast<double>(p.done) / p.total : 1.0;
  const int filled = static_cast<int>(frac * bar_width);
  const double rate = p.elapsed_s > 0 ? p.done / p.elapsed_s : 0.0;
  const double eta = rate > 0 ? (p.total - p.done) / rate : -1.0;
  char buf[160];
  std::snprintf(buf, sizeof(buf), "] %zu/%zu samples, %.1f samples/s, %s elapsed, ETA %s", p.done, p.total, rate,
                Duration(p.elapsed_s).c_str(), Duration(eta).c_str());
  std::string s = "[" + std::string(filled, '#') + std::string(bar_width - filled, '.') + buf;
  if (p.resumed) s += " (" + std::to_string(p.resumed) + " resumed)";
  return s;
}

std::string FormatSkipSummary(const OpenLoopRunResult& r) {
  std::string s;
  const json& scored = r.tables.at("scored");
  for (const auto& [metric, n] : scored.items()) {
    s += "  " + metric + ": " + std::to_string(n.get<int>()) + " scored";
    for (const auto& [cat, k] : r.tables.at("skipped").at(metric).items()) {
      s += ", " + std::to_string(k.get<int>()) + " left out (" + cat + ")";
    }
    s += "\n";
  }
  for (const auto& [cat, msg] : r.reason_examples) s += "  e.g. " + cat + ": " + msg + "\n";
  return s;
}

OpenLoopRunResult RunOpenLoop(const OpenLoopOptions& options, const PredictorFactory& predictors,
                              const std::function<void(const OpenLoopProgress&)>& progress) {
  OpenLoopOptions o = options;
  if (o.jobs < 1) throw std::invalid_argument("RunOpenLoop: jobs must be >= 1, got " + std::to_string(o.jobs));
  if (o.out_dir.empty()) throw InputError("--out", "", "an output folder is required");
  if (o.occ_dir.empty()) o.occ_dir = o.dataroot + "/gts";
  const std::vector<std::string> scenes = ResolveSplit(o.split, o.version);
  const OpenLoopDataset data(o.dataroot, o.version, o.occ_dir, scenes);
  size_t n = data.size();
  if (o.limit > 0) n = std::min<size_t>(n, static_cast<size_t>(o.limit));

  MakeDirs(o.out_dir);
  if (!o.dump_dir.empty()) MakeDirs(o.dump_dir);
  const std::string run_path = o.out_dir + "/run.json";
  const std::string journal_path = o.out_dir + "/samples.jsonl";
  const json identity = RunIdentity(o, n);
  if (FileExists(journal_path) && !o.resume) {
    throw InputError(journal_path, "", "the folder already holds a run; pass --resume to continue it or choose another --out");
  }
  if (o.resume && FileExists(run_path)) {
    const json before = ReadJsonFile(run_path);
    for (const auto& [key, value] : identity.items()) {
      if (!before.contains(key) || before[key] != value) {
        throw InputError(run_path, key, "--resume: the stored run has " + (before.contains(key) ? before[key].dump() : "nothing") +
                                            ", this command " + value.dump());
      }
    }
  }
  WriteJsonFileAtomic(run_path, identity);

  OpenLoopTables tables(o.model_name, BaselinesOf(o));
  OpenLoopRunResult result;
  ReasonLog reason_log;
  std::unordered_set<std::string> done;
  // Resume: replay the journal (in its order, which is sample order).
  if (o.resume && FileExists(journal_path)) {
    std::ifstream in(journal_path, std::ios::binary);
    std::string line;
    std::streamoff good = 0;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      const bool complete = !in.eof();  // getline hit a newline
      json j;
      try {
        if (!complete) throw std::runtime_error("torn line");
        j = json::parse(line);
      } catch (const std::exception&) {
        Log().warn("{}: line {} is incomplete (an interrupted write); it is dropped and redone", journal_path, line_no);
        break;
      }
      const SampleScore s = SampleScore::FromJson(j, journal_path);
      if (done.insert(s.token).second) {
        tables.Add(s);
        reason_log.Note(s, &result.reason_examples);
      }
      good += static_cast<std::streamoff>(line.size()) + 1;
    }
    in.close();
    std::filesystem::resize_file(journal_path, static_cast<uintmax_t>(good));
    result.resumed = done.size();
  }
  std::vector<size_t> todo;
  for (size_t i = 0; i < n; ++i) {
    if (!done.count(data.token(i))) todo.push_back(i);
  }

  std::FILE* journal = std::fopen(journal_path.c_str(), "ab");
  if (!journal) throw std::runtime_error("cannot open " + journal_path + " for appending");

  // Workers claim slots in order, at most `window` ahead of the commit.
  const size_t window = 2 * static_cast<size_t>(o.jobs);
  std::mutex mu;
  std::condition_variable cv;
  size_t next_slot = 0, committed = 0;
  bool stop = false;
  std::string worker_error;
  std::map<size_t, SampleScore> ready;
  auto worker = [&]() {
    std::unique_ptr<SamplePredictor> predictor;
    try {
      predictor = predictors();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mu);
      if (worker_error.empty()) worker_error = e.what();
      stop = true;
      cv.notify_all();
      return;
    }
    while (true) {
      size_t slot;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || next_slot >= todo.size() || next_slot < committed + window; });
        if (stop || next_slot >= todo.size()) return;
        slot = next_slot++;
      }
      SampleScore s = EvaluateSample(data, todo[slot], predictor.get(), o);
      {
        std::lock_guard<std::mutex> lock(mu);
        ready.emplace(slot, std::move(s));
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  const int nthreads = static_cast<int>(std::min<size_t>(o.jobs, std::max<size_t>(1, todo.size())));
  for (int w = 0; w < nthreads && !todo.empty(); ++w) threads.emplace_back(worker);

  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  for (size_t slot = 0; slot < todo.size(); ++slot) {
    SampleScore s;
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait(lock, [&] { return ready.count(slot) || stop; });
      if (!ready.count(slot)) {
        error = worker_error;
        break;
      }
      s = std::move(ready.at(slot));
      ready.erase(slot);
    }
    const std::string line = s.ToJson().dump() + "\n";
    if (std::fwrite(line.data(), 1, line.size(), journal) != line.size() || std::fflush(journal) != 0) {
      error = "cannot write " + journal_path;
    }
    tables.Add(s);
    reason_log.Note(s, &result.reason_examples);
    {
      std::lock_guard<std::mutex> lock(mu);
      committed = slot + 1;
      if (!error.empty()) stop = true;
    }
    cv.notify_all();
    if (!error.empty()) break;
    if (progress) {
      OpenLoopProgress p;
      p.done = slot + 1;
      p.total = todo.size();
      p.resumed = result.resumed;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress(p);
    }
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    stop = true;
  }
  cv.notify_all();
  for (std::thread& t : threads) t.join();
  ::fsync(::fileno(journal));
  std::fclose(journal);
  if (!error.empty()) throw std::runtime_error("openloop: " + error);

  result.tables = tables.ToJson();
  result.markdown = tables.ToMarkdown();
  result.samples = static_cast<size_t>(tables.samples());
  WriteJsonFileAtomic(o.out_dir + "/tables.json", result.tables);
  WriteFileAtomic(o.out_dir + "/tables.md", result.markdown);
  return result;
}

}  // namespace occloop::openloop
