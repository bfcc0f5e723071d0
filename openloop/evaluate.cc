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

namespace {

/// `options` checked, with the default occupancy folder.
OpenLoopOptions ResolvedOptions(const OpenLoopOptions& options) {
  OpenLoopOptions o = options;
  if (o.jobs < 1) throw std::invalid_argument("RunOpenLoop: jobs must be >= 1, got " + std::to_string(o.jobs));
  if (o.out_dir.empty()) throw InputError("--out", "", "an output folder is required");
  if (o.occ_dir.empty()) o.occ_dir = o.dataroot + "/gts";
  return o;
}

/// Checks that OUT/ may hold this run (a journal there needs --resume, and
/// --resume needs the same identity in run.json), then writes run.json.
void StartRunFolder(const OpenLoopOptions& o, const json& identity, const std::string& run_path,
                    const std::string& journal_path) {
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
}

/// What the committed samples add up to, in sample order.
struct CommittedScores {
  explicit CommittedScores(const OpenLoopOptions& o) : tables(o.model_name, BaselinesOf(o)) {}
  void Add(const SampleScore& s) {
    tables.Add(s);
    reason_log.Note(s, &result.reason_examples);
  }
  OpenLoopTables tables;
  ReasonLog reason_log;
  OpenLoopRunResult result;
};

/// Resume: replays the journal (in its order, which is sample order) into
/// `scores`, each token once, and cuts the file after its last complete
/// line. Returns the tokens replayed.
std::unordered_set<std::string> ReplayJournal(const std::string& journal_path, CommittedScores* scores) {
  std::unordered_set<std::string> done;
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
    if (done.insert(s.token).second) scores->Add(s);
    good += static_cast<std::streamoff>(line.size()) + 1;
  }
  in.close();
  std::filesystem::resize_file(journal_path, static_cast<uintmax_t>(good));
  return done;
}

/// Threads that evaluate the pending samples, each with its own predictor,
/// claiming slots in order at most 2 x jobs ahead of the commit; the
/// committing thread takes the scores in slot order.
class SamplePipeline {
 public:
  /// All arguments are borrowed and must outlive the pipeline.
  SamplePipeline(const OpenLoopDataset& data, const std::vector<size_t>& pending, const OpenLoopOptions& o,
                 const PredictorFactory& predictors)
      : data_(data), pending_(pending), o_(o), predictors_(predictors), window_(2 * static_cast<size_t>(o.jobs)) {}

  /// Starts min(jobs, pending) threads (none when there is nothing to do).
  void Start() {
    const int nthreads = static_cast<int>(std::min<size_t>(o_.jobs, std::max<size_t>(1, pending_.size())));
    for (int w = 0; w < nthreads && !pending_.empty(); ++w) threads_.emplace_back([this] { Work(); });
  }

  /// Waits for the score of `slot`. False when the pipeline stopped first;
  /// `error` is then why (a predictor that could not be made).
  bool Take(size_t slot, SampleScore* s, std::string* error) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return ready_.count(slot) || stop_; });
    if (!ready_.count(slot)) {
      *error = worker_error_;
      return false;
    }
    *s = std::move(ready_.at(slot));
    ready_.erase(slot);
    return true;
  }

  /// Slots up to `slot` are committed (the window moves on); `stop` stops the workers.
  void Committed(size_t slot, bool stop) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      committed_ = slot + 1;
      if (stop) stop_ = true;
    }
    cv_.notify_all();
  }

  void StopAndJoin() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

 private:
  void Work() {
    std::unique_ptr<SamplePredictor> predictor;
    try {
      predictor = predictors_();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mu_);
      if (worker_error_.empty()) worker_error_ = e.what();
      stop_ = true;
      cv_.notify_all();
      return;
    }
    while (true) {
      size_t slot;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stop_ || next_slot_ >= pending_.size() || next_slot_ < committed_ + window_; });
        if (stop_ || next_slot_ >= pending_.size()) return;
        slot = next_slot_++;
      }
      SampleScore s = EvaluateSample(data_, pending_[slot], predictor.get(), o_);
      {
        std::lock_guard<std::mutex> lock(mu_);
        ready_.emplace(slot, std::move(s));
      }
      cv_.notify_all();
    }
  }

  const OpenLoopDataset& data_;
  const std::vector<size_t>& pending_;
  const OpenLoopOptions& o_;
  const PredictorFactory& predictors_;
  const size_t window_;
  std::mutex mu_;
  std::condition_variable cv_;
  size_t next_slot_ = 0, committed_ = 0;
  bool stop_ = false;
  std::string worker_error_;
  std::map<size_t, SampleScore> ready_;
  std::vector<std::thread> threads_;
};

/// Takes the `count` scores of `pipeline` in sample order: each is appended
/// to the journal (flushed) and added to `scores`, then `progress` is told.
/// Returns the error that stopped it, "" when every sample was committed.
std::string CommitInOrder(SamplePipeline* pipeline, size_t count, std::FILE* journal, const std::string& journal_path,
                          CommittedScores* scores, const std::function<void(const OpenLoopProgress&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  for (size_t slot = 0; slot < count; ++slot) {
    SampleScore s;
    if (!pipeline->Take(slot, &s, &error)) break;
    const std::string line = s.ToJson().dump() + "\n";
    if (std::fwrite(line.data(), 1, line.size(), journal) != line.size() || std::fflush(journal) != 0) {
      error = "cannot write " + journal_path;
    }
    scores->Add(s);
    pipeline->Committed(slot, !error.empty());
    if (!error.empty()) break;
    if (progress) {
      OpenLoopProgress p;
      p.done = slot + 1;
      p.total = count;
      p.resumed = scores->result.resumed;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress(p);
    }
  }
  return error;
}

}  // namespace

OpenLoopRunResult RunOpenLoop(const OpenLoopOptions& options, const PredictorFactory& predictors,
                              const std::function<void(const OpenLoopProgress&)>& progress) {
  const OpenLoopOptions o = ResolvedOptions(options);
  const std::vector<std::string> scenes = ResolveSplit(o.split, o.version);
  const OpenLoopDataset data(o.dataroot, o.version, o.occ_dir, scenes);
  size_t n = data.size();
  if (o.limit > 0) n = std::min<size_t>(n, static_cast<size_t>(o.limit));

  MakeDirs(o.out_dir);
  if (!o.dump_dir.empty()) MakeDirs(o.dump_dir);
  const std::string run_path = o.out_dir + "/run.json";
  const std::string journal_path = o.out_dir + "/samples.jsonl";
  StartRunFolder(o, RunIdentity(o, n), run_path, journal_path);

  CommittedScores scores(o);
  std::unordered_set<std::string> done;
  if (o.resume && FileExists(journal_path)) {
    done = ReplayJournal(journal_path, &scores);
    scores.result.resumed = done.size();
  }
  std::vector<size_t> pending;
  for (size_t i = 0; i < n; ++i) {
    if (!done.count(data.token(i))) pending.push_back(i);
  }

  std::FILE* journal = std::fopen(journal_path.c_str(), "ab");
  if (!journal) throw std::runtime_error("cannot open " + journal_path + " for appending");
  SamplePipeline pipeline(data, pending, o, predictors);
  pipeline.Start();
  const std::string error = CommitInOrder(&pipeline, pending.size(), journal, journal_path, &scores, progress);
  pipeline.StopAndJoin();
  ::fsync(::fileno(journal));
  std::fclose(journal);
  if (!error.empty()) throw std::runtime_error("openloop: " + error);

  OpenLoopRunResult result = std::move(scores.result);
  result.tables = scores.tables.ToJson();
  result.markdown = scores.tables.ToMarkdown();
  result.samples = static_cast<size_t>(scores.tables.samples());
  WriteJsonFileAtomic(o.out_dir + "/tables.json", result.tables);
  WriteFileAtomic(o.out_dir + "/tables.md", result.markdown);
  return result;
}

}  // namespace occloop::openloop
