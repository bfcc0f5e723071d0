// The bad-input corpus: every file under tests/data/bad/ goes through the
// command that reads it. Each must end the command with exit 2 and exactly
// one error line ("occloop...: ...") that names the file and the key (or the
// place) that is wrong. tests/data/bad/README.md lists the cases.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using testing::SourceDir;

std::string Bad(const std::string& name) { return SourceDir() + "/tests/data/bad/" + name; }
std::string Tmp(const std::string& name) { return ::testing::TempDir() + "/occloop_bad_input/" + name; }

struct Case {
  std::string name;               ///< for messages
  std::vector<std::string> args;  ///< occloop's arguments
  std::string file;               ///< the bad file the error line must name
  std::string key;                ///< the key or place it must name
};

/// Runs occloop; its exit status and the lines of its output that report an error.
int RunOccloop(const Case& c, std::vector<std::string>* error_lines, std::string* all) {
  const std::string log = Tmp(c.name + ".log");
  const pid_t pid = testing::StartProcess(OCCLOOP_BIN, c.args, log, {{"SUMO_HOME", "/usr/share/sumo"}});
  const int rc = testing::WaitProcess(pid);
  *all = ReadFileToString(log);
  std::istringstream in(*all);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("occloop", 0) == 0 || line.find("[error]") != std::string::npos) error_lines->push_back(line);
  }
  return rc;
}

/// A nuScenes tree: the mini tables with one table replaced.
std::string TreeWith(const std::string& name, const std::string& table, const std::string& bad_file) {
  const std::string root = Tmp(name);
  fs::remove_all(root);
  fs::create_directories(root);
  fs::copy(SourceDir() + "/tests/data/nuscenes_mini/v1.0-mini", root + "/v1.0-mini");
  fs::copy_file(bad_file, root + "/v1.0-mini/" + table, fs::copy_options::overwrite_existing);
  return root;
}

TEST(BadInput, EveryCaseExitsTwoWithOneLineNamingTheFileAndKey) {
  fs::remove_all(Tmp(""));
  fs::create_directories(Tmp(""));
  const std::string smoke = SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml";
  const std::string baseline = SourceDir() + "/tests/data/baselines/smoke/preworld-small/summary.json";
  const std::string shipped = SourceDir() + "/models/preworld-small/preworld-small.ckpt";
  // A checkpoint cut short: the first 256 KiB of the shipped one.
  const std::string truncated = Tmp("truncated.ckpt");
  {
    const std::string whole = ReadFileToString(SourceDir() + "/models/preworld-small/preworld-small.ckpt");
    std::ofstream(truncated, std::ios::binary) << whole.substr(0, 256 * 1024);
  }
  auto episode = [&](const std::string& scenario) {
    return std::vector<std::string>{"episode", scenario, "--out", Tmp("episode")};
  };
  auto with_model = [&](const std::string& ckpt) {
    return std::vector<std::string>{"episode", smoke, "--model", "preworld:" + ckpt, "--out", Tmp("model")};
  };
  const std::string truncated_tree = TreeWith("tree_truncated", "sample.json", Bad("nuscenes_sample_truncated.json"));
  const std::string bad_token_tree = TreeWith("tree_bad_token", "sample.json", Bad("nuscenes_sample_bad_token.json"));
  auto openloop = [&](const std::string& root) {
    return std::vector<std::string>{"openloop", "--dataroot", root, "--version", "v1.0-mini", "--model", "oracle",
                                    "--split", "all", "--out", root + "/out"};
  };
  auto planner_config = [&](const std::string& file) {
    return std::vector<std::string>{"episode", smoke, "--planner", "idm+gate", "--planner-config", file, "--out",
                                    Tmp("planner_config")};
  };
  const std::vector<Case> cases = {
      {"malformed_yaml", episode(Bad("scenario_malformed.yaml")), "scenario_malformed.yaml", "line 3"},
      {"empty_yaml", episode(Bad("scenario_empty.yaml")), "scenario_empty.yaml", "expected a mapping"},
      {"binary_yaml", episode(Bad("scenario_binary.yaml")), "scenario_binary.yaml", "malformed YAML"},
      {"unknown_key", episode(Bad("scenario_unknown_key.yaml")), "scenario_unknown_key.yaml", "colour"},
      {"negative_duration", episode(Bad("scenario_negative_duration.yaml")), "scenario_negative_duration.yaml", "duration_s"},
      {"endless_duration", episode(Bad("scenario_endless_duration.yaml")), "scenario_endless_duration.yaml", "duration_s"},
      {"nan_speed", episode(Bad("scenario_nan_speed.yaml")), "scenario_nan_speed.yaml", "ego.depart_speed_mps"},
      {"huge_grid", episode(Bad("scenario_huge_grid.yaml")), "scenario_huge_grid.yaml", "network.generate.x_number"},
      {"missing_net", episode(Bad("scenario_missing_net.yaml")), "nowhere.net.xml", "network.file"},
      {"corrupt_net", episode(Bad("scenario_corrupt_net.yaml")), "corrupt.net.xml", "network.file"},
      {"suite_not_a_list", {"run", Bad("suite_not_a_list.yaml"), "--out", Tmp("suite1")}, "suite_not_a_list.yaml", "scenarios"},
      {"suite_missing_scenario", {"run", Bad("suite_missing_scenario.yaml"), "--out", Tmp("suite2")}, "nowhere.yaml",
       "scenarios[0].file"},
      {"corrupt_checkpoint", with_model(Bad("checkpoint_corrupt.ckpt")), "checkpoint_corrupt.ckpt", "not a PreWorld checkpoint"},
      {"truncated_checkpoint", with_model(truncated), "truncated.ckpt", "truncated"},
      {"missing_checkpoint", with_model(Tmp("nowhere.ckpt")), "nowhere.ckpt", "not found"},
      {"truncated_summary", {"check", "--baseline", baseline, "--candidate", Bad("summary_truncated.json")},
       "summary_truncated.json", "malformed JSON"},
      {"summary_wrong_type", {"check", "--baseline", baseline, "--candidate", Bad("summary_wrong_type.json")},
       "summary_wrong_type.json", "metrics.collision_rate.mean"},
      {"truncated_table", openloop(truncated_tree), "sample.json", "malformed JSON"},
      {"bad_token_table", openloop(bad_token_tree), "sample.json", "[0].token"},
      {"planner_config_unknown_key", planner_config(Bad("planner_config_unknown_key.yaml")),
       "planner_config_unknown_key.yaml", "gate.max_jerk: unknown key"},
      {"planner_config_wrong_type", planner_config(Bad("planner_config_wrong_type.yaml")),
       "planner_config_wrong_type.yaml", "gate.max_jerk_mps3: expected a number"},
      {"planner_config_invalid", planner_config(Bad("planner_config_invalid.yaml")), "planner_config_invalid.yaml",
       "gate.max_speed_mps: must be > 0"},
      {"model_spec_bad_option", {"episode", smoke, "--model", "preworld:" + shipped + ",margin=3", "--out", Tmp("spec")},
       "--model", "unknown option 'margin=3'"},
      {"model_spec_bad_margin", {"episode", smoke, "--model", "preworld:" + shipped + ",free_logit_margin=nan", "--out",
                                 Tmp("spec2")},
       "--model", "free_logit_margin=<finite number>, got 'nan'"},
      {"checkpoint_set_weight_key", {"checkpoint", shipped, "--set", "volume.nx=3", "--out", Tmp("set.ckpt")}, "--set",
       "volume.nx: not an inference setting"},
      {"checkpoint_set_bad_value", {"checkpoint", shipped, "--set", "train.threads=0", "--out", Tmp("set2.ckpt")}, "--set",
       "train.threads: expected an integer >= 1"},
      {"checkpoint_corrupt_show", {"checkpoint", Bad("checkpoint_corrupt.ckpt")}, "checkpoint_corrupt.ckpt",
       "not a readable PreWorld checkpoint"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> errors;
    std::string all;
    const int rc = RunOccloop(c, &errors, &all);
    EXPECT_EQ(rc, 2) << c.name << ":\n" << all;
    ASSERT_EQ(errors.size(), 1u) << c.name << ":\n" << all;
    EXPECT_NE(errors[0].find(c.file), std::string::npos) << c.name << ": " << errors[0];
    EXPECT_NE(errors[0].find(c.key), std::string::npos) << c.name << ": " << errors[0];
  }
}

}  // namespace
}  // namespace occloop
