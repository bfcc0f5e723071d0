// End-to-end batch runs of the built `occloop` binary on the smoke suite:
// closed-loop outcome (constant velocity hits the hard-braking lead, the
// expert does not), determinism across -j, resume after a killed batch, a
// crashing worker, a scenario with a bad file, shards + merge, and the
// episode command.
//
// Test hook: OCCLOOP_TEST_CRASH_RUN=<run id> (runner/worker.h) makes the
// worker abort when it is handed that run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "core/io.h"
#include "runner/results.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

const std::string kSmokeSuite = testing::SmokeSuite();

std::string BaseDir() { return testing::BinaryDir() + "/runner_batch_test"; }
std::string Cache() { return BaseDir() + "/.cache"; }

/// Starts occloop with `args`; stdout+stderr to `log_file` (testing::StartProcess).
pid_t StartOccloop(const std::vector<std::string>& args, const std::string& log_file,
                   const std::vector<std::pair<std::string, std::string>>& env = {}, bool new_group = false) {
  return testing::StartProcess(OCCLOOP_BIN, args, log_file, env, new_group);
}

int Wait(pid_t pid) { return testing::WaitProcess(pid); }

/// Runs occloop to completion; returns its exit code, output in *output.
int RunOccloop(const std::vector<std::string>& args, std::string* output,
               const std::vector<std::pair<std::string, std::string>>& env = {}) {
  static int counter = 0;
  const std::string log = BaseDir() + "/cmd-" + std::to_string(counter++) + ".log";
  const int code = Wait(StartOccloop(args, log, env));
  if (output != nullptr) *output = ReadFileToString(log);
  return code;
}

std::string Slurp(const std::string& path) { return ReadFileToString(path); }

nlohmann::json Summary(const std::string& out) { return ReadJsonFile(out + "/summary.json"); }

std::vector<std::string> RunIds(const std::string& out) {
  std::vector<std::string> ids;
  const nlohmann::json summary = Summary(out);  // (a temporary would dangle in the loop)
  for (const auto& row : summary.at("runs")) ids.push_back(row.at("run_id").get<std::string>());
  return ids;
}

nlohmann::json Result(const std::string& out, const std::string& run_id) {
  return ReadJsonFile(out + "/scenarios/" + run_id + "/result.json");
}

/// The run id of the hard-braking scenario of the smoke suite.
std::string HardBrakingRun(const std::string& out) {
  const nlohmann::json summary = Summary(out);
  for (const auto& row : summary.at("runs")) {
    if (row.at("scenario_type") == "hard_braking") return row.at("run_id");
  }
  ADD_FAILURE() << "the smoke suite has no scenario of type hard_braking";
  return "";
}

class RunnerBatchTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    testing::EmptyDir(BaseDir());
    // -j 2 and -j 1 expert batches, and a constant-velocity batch that takes its
    // expert logs from the cache the first one filled.
    expert_j2_ = BaseDir() + "/expert-j2";
    expert_j1_ = BaseDir() + "/expert-j1";
    cv_ = BaseDir() + "/cv-j2";
    std::string out;
    code_expert_j2_ = RunOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "2", "--out", expert_j2_, "--cache", Cache()}, &out);
    log_expert_j2_ = out;
    code_expert_j1_ = RunOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "1", "--out", expert_j1_, "--cache", Cache()}, &out);
    code_cv_ = RunOccloop({"run", kSmokeSuite, "--planner", "constant-velocity", "-j", "2", "--out", cv_, "--cache", Cache()}, &out);
    log_cv_ = out;
  }

  static inline std::string expert_j2_, expert_j1_, cv_, log_expert_j2_, log_cv_;
  static inline int code_expert_j2_ = -1, code_expert_j1_ = -1, code_cv_ = -1;
};

TEST_F(RunnerBatchTest, ExpertBatchWritesTheDesignLayout) {
  ASSERT_EQ(code_expert_j2_, 0) << log_expert_j2_;
  for (const char* f : {"run.yaml", "summary.json", "summary.csv", "timing.json"}) {
    EXPECT_TRUE(fs::exists(expert_j2_ + "/" + f)) << f;
  }
  const std::vector<std::string> ids = RunIds(expert_j2_);
  ASSERT_EQ(ids.size(), 3u);
  for (const std::string& id : ids) {
    const nlohmann::json r = Result(expert_j2_, id);
    EXPECT_EQ(r.at("status"), "ok") << r.dump();
    EXPECT_EQ(r.at("planner"), "expert");
    EXPECT_TRUE(r.at("metrics").is_object());
    // The expert is its own reference.
    EXPECT_EQ(r.at("metrics").at("progress_ratio"), 1.0) << id;
    for (const char* f : {"steps.jsonl", "timing.json", "expert_log.json"}) {
      EXPECT_TRUE(fs::exists(expert_j2_ + "/scenarios/" + id + "/" + f)) << id << "/" << f;
    }
  }
  // The table printed at the end names every run.
  for (const std::string& id : ids) EXPECT_NE(log_expert_j2_.find(id), std::string::npos) << log_expert_j2_;
  EXPECT_NE(log_expert_j2_.find("runs: 3 ok, 0 failed"), std::string::npos) << log_expert_j2_;
}

TEST_F(RunnerBatchTest, ConstantVelocityHitsTheBrakingLeadAndTheExpertDoesNot) {
  ASSERT_EQ(code_expert_j2_, 0) << log_expert_j2_;
  ASSERT_EQ(code_cv_, 0) << log_cv_;
  const std::string run = HardBrakingRun(expert_j2_);
  const nlohmann::json expert = Result(expert_j2_, run).at("metrics");
  const nlohmann::json cv = Result(cv_, run).at("metrics");
  EXPECT_EQ(expert.at("at_fault_collisions"), 0) << expert.dump();
  EXPECT_GE(cv.at("at_fault_collisions").get<int>(), 1) << cv.dump();
  // The constant-velocity run is scored against the expert's log.
  EXPECT_TRUE(cv.at("ade_m").is_number()) << cv.dump();
  EXPECT_GT(cv.at("decisions").get<int>(), 0);
  const nlohmann::json cv_summary = Summary(cv_);
  EXPECT_EQ(cv_summary.at("planner"), "constant-velocity");
  EXPECT_GT(cv_summary.at("metrics").at("collision_rate").at("mean").get<double>(), 0.0);
  EXPECT_EQ(Summary(expert_j2_).at("metrics").at("collision_rate").at("mean"), 0.0);
}

TEST_F(RunnerBatchTest, SummaryAndResultsAreByteIdenticalForJ1AndJ2) {
  ASSERT_EQ(code_expert_j2_, 0);
  ASSERT_EQ(code_expert_j1_, 0);
  EXPECT_EQ(Slurp(expert_j1_ + "/summary.json"), Slurp(expert_j2_ + "/summary.json"));
  EXPECT_EQ(Slurp(expert_j1_ + "/summary.csv"), Slurp(expert_j2_ + "/summary.csv"));
  for (const std::string& id : RunIds(expert_j2_)) {
    EXPECT_EQ(Slurp(expert_j1_ + "/scenarios/" + id + "/result.json"), Slurp(expert_j2_ + "/scenarios/" + id + "/result.json")) << id;
    EXPECT_EQ(Slurp(expert_j1_ + "/scenarios/" + id + "/expert_log.json"),
              Slurp(expert_j2_ + "/scenarios/" + id + "/expert_log.json")) << id;
  }
}

TEST_F(RunnerBatchTest, KilledBatchResumesToTheSameSummary) {
  ASSERT_EQ(code_expert_j2_, 0);
  const std::string out = BaseDir() + "/resume";
  const pid_t pid = StartOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "2", "--out", out, "--cache", Cache()},
                                 BaseDir() + "/resume-killed.log", {}, /*new_group=*/true);
  // Kill the parent and its workers as soon as the first result is on disk.
  const std::vector<std::string> ids = RunIds(expert_j2_);
  bool any = false;
  for (int i = 0; i < 6000 && !any; ++i) {
    for (const std::string& id : ids) any = any || fs::exists(out + "/scenarios/" + id + "/result.json");
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(any) << "no result appeared within 60 s";
  kill(-pid, SIGKILL);
  EXPECT_EQ(Wait(pid), 128 + SIGKILL);
  EXPECT_FALSE(fs::exists(out + "/summary.json")) << "the batch finished before it was killed";

  std::string log;
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "2", "--out", out, "--cache", Cache(), "--resume"}, &log), 0) << log;
  const nlohmann::json timing = ReadJsonFile(out + "/timing.json");
  EXPECT_GE(timing.at("runs_skipped").get<int>(), 1) << timing.dump();
  EXPECT_EQ(timing.at("runs_skipped").get<int>() + timing.at("runs_executed").get<int>(), 3);
  EXPECT_EQ(Slurp(out + "/summary.json"), Slurp(expert_j2_ + "/summary.json"));

  // A second --resume has nothing left to do and changes nothing.
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "2", "--out", out, "--cache", Cache(), "--resume"}, &log), 0) << log;
  EXPECT_EQ(ReadJsonFile(out + "/timing.json").at("runs_executed"), 0);
  EXPECT_EQ(Slurp(out + "/summary.json"), Slurp(expert_j2_ + "/summary.json"));

  // Resuming into a folder of another planner is refused with the file named.
  EXPECT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "constant-velocity", "--out", out, "--cache", Cache(), "--resume"}, &log), 2);
  EXPECT_NE(log.find(out + "/run.yaml: planner"), std::string::npos) << log;
}

TEST_F(RunnerBatchTest, CrashedWorkerIsRecordedAsFailedAndTheBatchCompletes) {
  ASSERT_EQ(code_cv_, 0) << log_cv_;
  const std::vector<std::string> ids = RunIds(cv_);
  const std::string crash = ids[1];
  const std::string out = BaseDir() + "/crash";
  // A fresh cache: these workers run the expert themselves before each run.
  std::string log;
  const int code = RunOccloop({"run", kSmokeSuite, "--planner", "constant-velocity", "-j", "2", "--out", out, "--cache",
                               BaseDir() + "/crash-cache"},
                              &log, {{"OCCLOOP_TEST_CRASH_RUN", crash}});
  EXPECT_EQ(code, 1) << log;
  const nlohmann::json crashed = Result(out, crash);
  EXPECT_EQ(crashed.at("status"), "failed");
  const std::string error = crashed.at("error");
  EXPECT_NE(error.find("worker process killed by signal " + std::to_string(SIGABRT)), std::string::npos) << error;
  EXPECT_NE(error.find(crash), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  EXPECT_TRUE(crashed.at("metrics").is_null());
  // The other runs finished, with the same bytes as the batch that took its
  // expert logs from the cache.
  for (const std::string& id : ids) {
    if (id == crash) continue;
    EXPECT_EQ(Slurp(out + "/scenarios/" + id + "/result.json"), Slurp(cv_ + "/scenarios/" + id + "/result.json")) << id;
  }
  const nlohmann::json s = Summary(out);
  EXPECT_EQ(s.at("runs_failed"), 1);
  EXPECT_EQ(s.at("runs_ok"), 2);
  ASSERT_EQ(s.at("failed").size(), 1u);
  EXPECT_EQ(s.at("failed")[0].at("run_id"), crash);
  EXPECT_EQ(ReadJsonFile(out + "/timing.json").at("worker_crashes"), 1);

  // --resume re-runs only the failed run (the hook is gone) and heals the batch.
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "constant-velocity", "-j", "2", "--out", out, "--cache",
                        BaseDir() + "/crash-cache", "--resume"},
                       &log), 0) << log;
  EXPECT_EQ(ReadJsonFile(out + "/timing.json").at("runs_executed"), 1);
  EXPECT_EQ(Slurp(out + "/summary.json"), Slurp(cv_ + "/summary.json"));
}

TEST_F(RunnerBatchTest, StuckWorkerIsKilledAfterTheEpisodeTimeout) {
  ASSERT_EQ(code_expert_j2_, 0);
  const std::vector<std::string> ids = RunIds(expert_j2_);
  const std::string out = BaseDir() + "/timeout";
  std::string log;
  const auto t0 = std::chrono::steady_clock::now();
  const int code = RunOccloop({"run", kSmokeSuite, "-j", "2", "--out", out, "--cache", Cache(), "--episode-timeout-s", "5"},
                              &log, {{"OCCLOOP_TEST_HANG_RUN", ids[0]}});
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(code, 1) << log;
  EXPECT_LT(wall_s, 60.0);
  const nlohmann::json hung = Result(out, ids[0]);
  EXPECT_EQ(hung.at("status"), "failed");
  EXPECT_NE(hung.at("error").get<std::string>().find("killed after exceeding the episode timeout of 5 s"), std::string::npos)
      << hung.dump();
  for (size_t i = 1; i < ids.size(); ++i) EXPECT_EQ(Result(out, ids[i]).at("status"), "ok") << ids[i];
}

/// The pids of `parent`'s child processes (Linux /proc).
std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::ifstream in("/proc/" + std::to_string(parent) + "/task/" + std::to_string(parent) + "/children");
  std::vector<pid_t> out;
  for (pid_t p; in >> p;) out.push_back(p);
  return out;
}

TEST_F(RunnerBatchTest, SigkilledWorkerFailsItsRunAndResumeGivesTheUninterruptedBytes) {
  ASSERT_EQ(code_expert_j2_, 0);
  const std::vector<std::string> ids = RunIds(expert_j2_);
  const std::string out = BaseDir() + "/sigkill";
  // The worker handed ids[1] hangs; this test kills it with SIGKILL (as the
  // kernel's OOM killer or an operator would).
  const pid_t pid = StartOccloop({"run", kSmokeSuite, "-j", "2", "--out", out, "--cache", Cache()},
                                 BaseDir() + "/sigkill.log", {{"OCCLOOP_TEST_HANG_RUN", ids[1]}});
  bool killed = false;
  for (int i = 0; i < 600 && !killed; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    for (pid_t child : ChildrenOf(pid)) {
      std::ifstream log(out + "/logs/worker-0.log"), log1(out + "/logs/worker-1.log");
      const std::string text = std::string(std::istreambuf_iterator<char>(log), {}) +
                               std::string(std::istreambuf_iterator<char>(log1), {});
      const std::string mark = "worker " + std::to_string(child) + ": OCCLOOP_TEST_HANG_RUN is set to " + ids[1];
      if (text.find(mark) != std::string::npos) {
        kill(child, SIGKILL);
        killed = true;
      }
    }
  }
  ASSERT_TRUE(killed) << Slurp(BaseDir() + "/sigkill.log");
  EXPECT_EQ(Wait(pid), 1);
  const nlohmann::json r = Result(out, ids[1]);
  EXPECT_EQ(r.at("status"), "failed");
  EXPECT_NE(r.at("error").get<std::string>().find("killed by signal " + std::to_string(SIGKILL)), std::string::npos) << r.dump();
  std::string log;
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "-j", "2", "--out", out, "--cache", Cache(), "--resume"}, &log), 0) << log;
  EXPECT_EQ(Slurp(out + "/summary.json"), Slurp(expert_j2_ + "/summary.json"));
  for (const std::string& id : ids) {
    EXPECT_EQ(Slurp(out + "/scenarios/" + id + "/result.json"), Slurp(expert_j2_ + "/scenarios/" + id + "/result.json")) << id;
  }
}

TEST_F(RunnerBatchTest, SumoFailingMidEpisodeFailsThatRunWithSumosReasonAndTheBatchGoesOn) {
  ASSERT_EQ(code_expert_j2_, 0);
  const std::vector<std::string> ids = RunIds(expert_j2_);
  const std::string out = BaseDir() + "/sumo-fault";
  std::string log;
  // SUMO raises an error at t = 3 s of the hard-braking scenario (traffic_sim.h).
  const int code = RunOccloop({"run", kSmokeSuite, "--planner", "idm", "-j", "2", "--out", out, "--cache", Cache()}, &log,
                              {{"OCCLOOP_TEST_SUMO_FAULT", "hard_braking_lead.yaml:3"}});
  EXPECT_EQ(code, 1) << log;
  const nlohmann::json s = Summary(out);
  EXPECT_EQ(s.at("runs_ok"), 2) << s.dump(2);
  ASSERT_EQ(s.at("failed").size(), 1u);
  const std::string error = s.at("failed")[0].at("error");
  EXPECT_NE(error.find("hard_braking_lead.yaml: SUMO error at t=3.000 s: Vehicle 'occloop_test_fault_no_such_vehicle' is not known"),
            std::string::npos)
      << error;
}

/// Runs occloop under a file-size limit of `bytes` (util-linux prlimit sets
/// RLIMIT_FSIZE): writes beyond it fail as on a full disk.
int RunOccloopWithFileSizeLimit(long bytes, std::vector<std::string> args, std::string* output) {
  static int counter = 0;
  const std::string log = BaseDir() + "/fsize-" + std::to_string(counter++) + ".log";
  args.insert(args.begin(), {"--fsize=" + std::to_string(bytes), OCCLOOP_BIN});
  const int code = Wait(testing::StartProcess("/usr/bin/prlimit", args, log));
  *output = ReadFileToString(log);
  return code;
}

TEST(RunnerFaultTest, FullDiskDuringResultWritesIsOneClearErrorAndNoTruncatedResult) {
  const std::string base = testing::EmptyDir(BaseDir() + "/disk-full");
  const std::string scenario = testing::SmokeScenario("hard_braking_lead");
  std::string log;
  // Warm the cache without a limit, so only the result writes meet it.
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "idm", "--out", base + "/warm", "--cache", base + "/cache"}, &log), 0)
      << log;
  // 4000 bytes per file: steps.jsonl (about 9 kB) cannot be written (prlimit sets RLIMIT_FSIZE).
  const int code = RunOccloopWithFileSizeLimit(
      4000, {"episode", scenario, "--planner", "idm", "--out", base + "/episode", "--cache", base + "/cache"}, &log);
  EXPECT_EQ(code, 1) << log;
  EXPECT_NE(log.find("cannot write " + base + "/episode/steps.jsonl"), std::string::npos) << log;
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(base + "/episode/result.json"));
  // A batch: every result.json on disk is whole (written atomically), and the
  // runs that could not be written are failures naming the file.
  EXPECT_EQ(RunOccloopWithFileSizeLimit(
                4000, {"run", kSmokeSuite, "--planner", "idm", "-j", "2", "--out", base + "/batch", "--cache", base + "/cache"},
                &log),
            1)
      << log;
  EXPECT_NE(log.find("File too large"), std::string::npos) << log;
  for (const auto& e : fs::directory_iterator(base + "/batch/scenarios")) {
    const std::string result = e.path().string() + "/result.json";
    if (!fs::exists(result)) continue;
    EXPECT_NO_THROW(ReadResult(e.path().string())) << result;
  }
}

TEST(RunnerFaultTest, DamagedCacheEntriesAreRegeneratedNotTrusted) {
  const std::string base = testing::EmptyDir(BaseDir() + "/damaged-cache");
  const std::string scenario = testing::SmokeScenario("hard_braking_lead");
  std::string log;
  ASSERT_EQ(RunOccloop({"episode", scenario, "--planner", "idm", "--out", base + "/first", "--cache", base + "/cache"}, &log),
            0)
      << log;
  // Damage one entry of each kind: the network, a demand file, the expert log
  // (still valid JSON, with a different number in it).
  std::vector<std::string> damaged;
  for (const char* sub : {"nets", "demand", "expert"}) {
    for (const auto& e : fs::recursive_directory_iterator(base + "/cache/" + std::string(sub))) {
      const std::string p = e.path().string();
      if (!e.is_regular_file() || p.find(".fnv1a") != std::string::npos) continue;
      if (std::string(sub) == "demand" && e.path().filename() != "random.rou.xml") continue;
      std::string text = Slurp(p);
      if (std::string(sub) == "expert") {
        const size_t digit = text.find_first_of("123456789");
        ASSERT_NE(digit, std::string::npos);
        text[digit] = text[digit] == '9' ? '8' : static_cast<char>(text[digit] + 1);
      } else {
        text = text.substr(0, text.size() / 2);
      }
      std::ofstream(p) << text;
      damaged.push_back(p);
      break;
    }
  }
  ASSERT_EQ(damaged.size(), 3u);
  ASSERT_EQ(RunOccloop({"episode", scenario, "--planner", "idm", "--out", base + "/second", "--cache", base + "/cache"}, &log),
            0)
      << log;
  EXPECT_NE(log.find("cached network"), std::string::npos) << log;
  EXPECT_NE(log.find("cached demand"), std::string::npos) << log;
  EXPECT_NE(log.find("cached expert log"), std::string::npos) << log;
  EXPECT_EQ(Slurp(base + "/second/result.json"), Slurp(base + "/first/result.json"));
  EXPECT_FALSE(ReadJsonFile(base + "/second/timing.json").at("expert_log_cached").get<bool>());
}

TEST_F(RunnerBatchTest, ShardsMergeToTheUnshardedSummary) {
  ASSERT_EQ(code_expert_j2_, 0);
  const std::string s0 = BaseDir() + "/shard0", s1 = BaseDir() + "/shard1", merged = BaseDir() + "/merged";
  std::string log;
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--shard", "0/2", "--out", s0, "--cache", Cache()}, &log), 0) << log;
  ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--shard", "1/2", "--out", s1, "--cache", Cache()}, &log), 0) << log;
  // Entries 0 and 2 in shard 0/2, entry 1 in shard 1/2.
  const std::vector<std::string> ids = RunIds(expert_j2_);
  EXPECT_EQ(RunIds(s0), (std::vector<std::string>{ids[0], ids[2]}));
  EXPECT_EQ(RunIds(s1), (std::vector<std::string>{ids[1]}));
  ASSERT_EQ(RunOccloop({"merge", s0, s1, "--out", merged}, &log), 0) << log;
  EXPECT_EQ(Slurp(merged + "/summary.json"), Slurp(expert_j2_ + "/summary.json"));
  EXPECT_EQ(Slurp(merged + "/summary.csv"), Slurp(expert_j2_ + "/summary.csv"));
  for (const std::string& id : ids) EXPECT_TRUE(fs::exists(merged + "/scenarios/" + id + "/steps.jsonl")) << id;
  // One shard alone is incomplete: merge says so and exits 1.
  EXPECT_EQ(RunOccloop({"merge", s0, "--out", BaseDir() + "/merged-partial"}, &log), 1);
  EXPECT_NE(log.find("1 suite entries have no result"), std::string::npos) << log;
}

TEST_F(RunnerBatchTest, EpisodeCommandMatchesTheBatchRun) {
  ASSERT_EQ(code_cv_, 0);
  const std::string run = HardBrakingRun(cv_);
  const nlohmann::json batch = Result(cv_, run);
  // The scenario file as the suite resolved it (run.yaml lists it).
  std::string path;
  const std::optional<RunConfig> config = ReadRunConfig(cv_);
  ASSERT_TRUE(config.has_value());
  for (const RunConfig::Run& r : config->runs)
    if (r.run_id == run) path = r.scenario_file;
  ASSERT_FALSE(path.empty());
  const std::string out = BaseDir() + "/episode";
  std::string log;
  ASSERT_EQ(RunOccloop({"episode", path, "--seed", std::to_string(batch.at("seed").get<uint64_t>()), "--planner",
                        "constant-velocity", "--out", out, "--cache", Cache()},
                       &log), 0) << log;
  const nlohmann::json lone = ReadJsonFile(out + "/result.json");
  EXPECT_EQ(lone.at("index"), -1);
  EXPECT_EQ(lone.at("run_id"), run);
  EXPECT_EQ(lone.at("metrics"), batch.at("metrics"));
  // One line per decision (2 Hz) in steps.jsonl.
  const std::string steps = Slurp(out + "/steps.jsonl");
  EXPECT_EQ(static_cast<int>(std::count(steps.begin(), steps.end(), '\n')), lone.at("metrics").at("decisions").get<int>());
}

TEST(RunnerBatchInputTest, ScenarioWithABadFileIsRecordedAsFailedWithItsName) {
  fs::create_directories(BaseDir());
  const std::string out = BaseDir() + "/bad-file";
  std::string log;
  const int code = RunOccloop({"run", RUNNER_TEST_DATA_DIR "/bad_file_suite.yaml", "-j", "2", "--out", out, "--cache", Cache()}, &log);
  EXPECT_EQ(code, 1) << log;
  const nlohmann::json s = Summary(out);
  EXPECT_EQ(s.at("runs_ok"), 1) << s.dump(2);
  ASSERT_EQ(s.at("failed").size(), 1u) << s.dump(2);
  const std::string error = s.at("failed")[0].at("error");
  EXPECT_NE(error.find("broken.net.xml"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

TEST(RunnerBatchInputTest, UnknownPlannerAndBadShardExitWithUsageErrors) {
  fs::create_directories(BaseDir());
  std::string log;
  EXPECT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "nope", "--out", BaseDir() + "/nope"}, &log), 2);
  EXPECT_NE(log.find("unknown planner \"nope\""), std::string::npos) << log;
  EXPECT_NE(log.find("constant-velocity"), std::string::npos) << log;
  EXPECT_EQ(RunOccloop({"run", kSmokeSuite, "--shard", "2/2", "--out", BaseDir() + "/nope"}, &log), 2);
  EXPECT_NE(log.find("\"2/2\""), std::string::npos) << log;
}

}  // namespace
}  // namespace occloop
