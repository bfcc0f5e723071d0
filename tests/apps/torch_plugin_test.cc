// libtorch is a plugin (model/torch_backend.h): a run without a model never
// loads it, and a run with one that cannot load it ends with one line naming
// the plugin's path. OCCLOOP_TORCH_PLUGIN pointed at a file that does not
// exist makes any attempt to load torch fail, so a success proves none was made.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;
using testing::SourceDir;

const std::string kNoPlugin = "/nonexistent/liboccloop_torch.so";

std::string Tmp(const std::string& name) { return ::testing::TempDir() + "/occloop_torch_plugin/" + name; }

int RunWithoutPlugin(const std::string& name, const std::vector<std::string>& args, std::string* log) {
  fs::create_directories(Tmp(""));
  const std::string log_file = Tmp(name + ".log");
  const pid_t pid = testing::StartProcess(OCCLOOP_BIN, args, log_file,
                                          {{"SUMO_HOME", "/usr/share/sumo"}, {"OCCLOOP_TORCH_PLUGIN", kNoPlugin}});
  const int rc = testing::WaitProcess(pid);
  *log = ReadFileToString(log_file);
  return rc;
}

TEST(TorchPlugin, SimOnlyEpisodeAndBatchNeverLoadTorch) {
  fs::remove_all(Tmp(""));
  const std::string scenario = SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml";
  std::string log;
  ASSERT_EQ(RunWithoutPlugin("episode", {"episode", scenario, "--planner", "idm+gate", "--out", Tmp("episode")}, &log),
            0)
      << log;
  EXPECT_TRUE(fs::exists(Tmp("episode/result.json")));
  // A batch: the parent and its two worker processes.
  ASSERT_EQ(RunWithoutPlugin("run",
                             {"run", SourceDir() + "/scenarios/suites/smoke.yaml", "--planner", "idm", "-j", "2",
                              "--out", Tmp("run"), "--cache", Tmp("cache")},
                             &log),
            0)
      << log;
  EXPECT_TRUE(fs::exists(Tmp("run/summary.json")));
  EXPECT_EQ(log.find("torch model backend"), std::string::npos) << log;
}

TEST(TorchPlugin, AModelRunWithoutThePluginNamesItsPath) {
  const std::string scenario = SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml";
  std::string log;
  const int rc = RunWithoutPlugin(
      "model", {"episode", scenario, "--model", "preworld-untrained:" + SourceDir() + "/model/configs/tiny.yaml",
                "--out", Tmp("model"), "--cache", Tmp("cache")},
      &log);
  EXPECT_NE(rc, 0) << log;
  EXPECT_NE(log.find("cannot load the torch model backend " + kNoPlugin), std::string::npos) << log;
  EXPECT_NE(log.find("OCCLOOP_TORCH_PLUGIN"), std::string::npos) << log;
}

}  // namespace
}  // namespace occloop
