// `--planner-config FILE` (docs/planner-config.md) through the built occloop:
// a file changes what the gate does in `episode`, in a batch's forked
// workers and in an exec'd `occloop worker`; run.yaml records the full
// effective config and --resume refuses a changed one; a bad file ends the
// command with exit 2 and one line naming the file and the key; `occloop
// planner-config` prints the defaults the documentation lists.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using testing::SourceDir;

std::string Tmp(const std::string& name) { return ::testing::TempDir() + "/occloop_planner_config/" + name; }
std::string Smoke() { return SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml"; }
std::string SmokeSuite() { return SourceDir() + "/scenarios/suites/smoke.yaml"; }

std::string WriteConfig(const std::string& name, const std::string& text) {
  fs::create_directories(Tmp(""));
  const std::string path = Tmp(name);
  std::ofstream(path) << text;
  return path;
}

/// Runs occloop with `args`; its exit status, and its whole output in *log.
int Occloop(const std::string& name, const std::vector<std::string>& args, std::string* log) {
  fs::create_directories(Tmp(""));
  const std::string log_file = Tmp(name + ".log");
  const int rc = testing::WaitProcess(testing::StartProcess(OCCLOOP_BIN, args, log_file, {{"SUMO_HOME", "/usr/share/sumo"}}));
  *log = ReadFileToString(log_file);
  return rc;
}

std::vector<std::string> ErrorLines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("occloop", 0) == 0 || line.find("[error]") != std::string::npos) lines.push_back(line);
  }
  return lines;
}

nlohmann::json Metrics(const std::string& run_dir) { return ReadJsonFile(run_dir + "/result.json")["metrics"]; }

TEST(PlannerConfigCli, ABadFileExitsTwoWithOneLineNamingTheFileAndKey) {
  struct Case {
    std::string name, text, key;
  };
  const std::vector<Case> cases = {
      {"unknown_key.yaml", "gate: {max_jerk: 3}\n", "gate.max_jerk: unknown key"},
      {"wrong_type.yaml", "gate: {max_jerk_mps3: high}\n", "gate.max_jerk_mps3: expected a number, got 'high'"},
      {"invalid.yaml", "fallback: {max_iterations: -5}\n", "fallback.max_iterations: must be >= 0, got -5"},
      {"bad_section.yaml", "tracker: 3\n", "tracker: expected a mapping"},
      {"not_a_mapping.yaml", "- gate\n", "expected a mapping at the top level"},
  };
  for (const Case& c : cases) {
    const std::string file = WriteConfig(c.name, c.text);
    for (const std::string command : {"episode", "run"}) {
      std::vector<std::string> args = {command, command == std::string("run") ? SmokeSuite() : Smoke(),
                                       "--planner", "idm+gate", "--planner-config", file, "--out", Tmp("bad_out")};
      std::string log;
      EXPECT_EQ(Occloop(c.name, args, &log), 2) << command << " " << c.name << ": " << log;
      const std::vector<std::string> lines = ErrorLines(log);
      ASSERT_EQ(lines.size(), 1u) << command << " " << c.name << ": " << log;
      EXPECT_NE(lines[0].find(file + ": " + c.key), std::string::npos) << lines[0];
    }
  }
  std::string log;
  EXPECT_EQ(Occloop("missing", {"episode", Smoke(), "--planner-config", Tmp("none.yaml"), "--out", Tmp("bad_out")}, &log), 2);
  ASSERT_EQ(ErrorLines(log).size(), 1u) << log;
  EXPECT_NE(ErrorLines(log)[0].find(Tmp("none.yaml") + ": cannot open file"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(Tmp("bad_out/result.json")));
}

TEST(PlannerConfigCli, ATinyMaxSpeedMakesTheGateRejectInAnEpisode) {
  const std::string tiny = WriteConfig("tiny.yaml", "gate: {max_speed_mps: 1.0}\n");
  std::string log;
  ASSERT_EQ(Occloop("episode_default", {"episode", Smoke(), "--planner", "idm+gate", "--out", Tmp("ep_default"),
                                         "--cache", Tmp("cache")}, &log), 0) << log;
  ASSERT_EQ(Occloop("episode_tiny", {"episode", Smoke(), "--planner", "idm+gate", "--planner-config", tiny, "--out",
                                      Tmp("ep_tiny"), "--cache", Tmp("cache")}, &log), 0) << log;
  const nlohmann::json d = Metrics(Tmp("ep_default")), t = Metrics(Tmp("ep_tiny"));
  EXPECT_GT(t["gate_rejections"].get<int>(), d["gate_rejections"].get<int>()) << d.dump() << "\n" << t.dump();
  EXPECT_GT(t["gate_rejection_reasons"].value("infeasible", 0), d["gate_rejection_reasons"].value("infeasible", 0));
  // A file that sets every field to its default changes nothing.
  ASSERT_EQ(Occloop("print", {"planner-config"}, &log), 0) << log;
  const std::string all_defaults = WriteConfig("defaults.yaml", log);
  ASSERT_EQ(Occloop("episode_defaults", {"episode", Smoke(), "--planner", "idm+gate", "--planner-config", all_defaults,
                                          "--out", Tmp("ep_defaults"), "--cache", Tmp("cache")}, &log), 0) << log;
  EXPECT_EQ(ReadFileToString(Tmp("ep_defaults/result.json")), ReadFileToString(Tmp("ep_default/result.json")));
}

TEST(PlannerConfigCli, RunYamlRecordsItWorkersUseItAndResumeRefusesAChange) {
  const std::string tiny = WriteConfig("tiny_run.yaml", "gate: {max_speed_mps: 1.0}\n");
  const std::string out = Tmp("batch");
  fs::remove_all(out);
  std::vector<std::string> args = {"run", SmokeSuite(), "--planner", "idm+gate", "-j", "2", "--out", out,
                                   "--cache", Tmp("cache"), "--planner-config", tiny};
  std::string log;
  ASSERT_EQ(Occloop("batch", args, &log), 0) << log;
  const std::string run_yaml = ReadFileToString(out + "/run.yaml");
  EXPECT_NE(run_yaml.find("planner_config:\n  gate:\n    sample_dt_s: 0.1\n"), std::string::npos) << run_yaml;
  EXPECT_NE(run_yaml.find("    max_speed_mps: 1\n"), std::string::npos) << run_yaml;
  EXPECT_NE(run_yaml.find("  fallback:\n    budget_ms: 0\n    max_iterations: 500\n"), std::string::npos) << run_yaml;
  EXPECT_NE(run_yaml.find("  tracker:\n    max_accel_mps2: 3\n"), std::string::npos) << run_yaml;
  const std::string run_dir = out + "/scenarios/smoke_hard_braking_lead-s0";
  EXPECT_GT(Metrics(run_dir)["gate_rejection_reasons"].value("infeasible", 0), 0) << Metrics(run_dir).dump();

  // An exec'd worker (`occloop worker`, as a parent with torch loaded starts
  // them) reads the same file and writes the same bytes.
  const std::string worker_out = Tmp("worker");
  fs::remove_all(worker_out);
  const std::string command = "printf '0\\n' | " + std::string(OCCLOOP_BIN) + " worker --suite " + SmokeSuite() +
                              " --planner idm+gate --out " + worker_out + " --cache " + Tmp("cache") +
                              " --perception oracle --planner-config " + tiny + " > " + Tmp("worker.log") + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << ReadFileToString(Tmp("worker.log"));
  EXPECT_EQ(ReadFileToString(worker_out + "/scenarios/smoke_hard_braking_lead-s0/result.json"),
            ReadFileToString(run_dir + "/result.json"));

  // --resume: the same config resumes; another (here: none) is refused, naming the key.
  ASSERT_EQ(Occloop("resume_same", [&] { auto a = args; a.push_back("--resume"); return a; }(), &log), 0) << log;
  EXPECT_NE(log.find("3 resumed"), std::string::npos) << log;
  std::vector<std::string> no_config(args.begin(), args.end() - 2);
  no_config.push_back("--resume");
  EXPECT_EQ(Occloop("resume_other", no_config, &log), 2) << log;
  ASSERT_EQ(ErrorLines(log).size(), 1u) << log;
  EXPECT_NE(ErrorLines(log)[0].find(out + "/run.yaml: planner_config.gate.max_speed_mps: "), std::string::npos) << log;
}

TEST(PlannerConfigCli, PrintsTheEffectiveConfigAndTheDocsListTheDefaults) {
  std::string defaults;
  ASSERT_EQ(Occloop("print_defaults", {"planner-config"}, &defaults), 0) << defaults;
  EXPECT_EQ(defaults.rfind("gate:\n  sample_dt_s: 0.1\n", 0), 0u) << defaults;
  const std::string docs = ReadFileToString(SourceDir() + "/docs/planner-config.md");
  EXPECT_NE(docs.find("```yaml\n" + defaults + "```\n"), std::string::npos)
      << "docs/planner-config.md must list the defaults as `occloop planner-config` prints them:\n" << defaults;
  const std::string file = WriteConfig("print.yaml", "tracker: {max_speed_mps: 20}\n");
  std::string merged;
  ASSERT_EQ(Occloop("print_file", {"planner-config", file}, &merged), 0) << merged;
  EXPECT_NE(merged.find("tracker:\n  max_accel_mps2: 3\n"), std::string::npos) << merged;
  EXPECT_NE(merged.find("  max_speed_mps: 20\n"), std::string::npos) << merged;
  EXPECT_EQ(Occloop("print_bad", {"planner-config", WriteConfig("pb.yaml", "gate: {x: 1}\n")}, &merged), 2);
}

}  // namespace
}  // namespace occloop
