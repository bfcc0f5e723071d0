// runner/episode_stepper.h: an episode stepped from outside with the
// proposal handed in is the same run as a C++ planner proposing the same
// trajectories. A constant-velocity proposal (ConstantVelocityTrajectory of
// the observed ego state) through the stepper ("model+gate" / "model") gives
// RunEpisode's "constant-velocity+gate" / "constant-velocity" result metrics,
// timeline.json and steps.jsonl (timings and sensor timings aside); the
// observation is what a model sees; misuse is an exception, not a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/io.h"
#include "runner/episode.h"
#include "runner/episode_stepper.h"
#include "scenarios/scenario.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

const std::string kScenario = testing::SmokeScenario("hard_braking_lead");

std::string BaseDir() { return testing::BinaryDir() + "/runner_stepper_test"; }
std::string Cache() { return BaseDir() + "/.cache"; }

/// Drops timings ("*_ms") and the sensors' object (render / voxelise times only).
nlohmann::json WithoutTimes(const nlohmann::json& j) {
  if (j.is_array()) {
    nlohmann::json a = nlohmann::json::array();
    for (const nlohmann::json& v : j) a.push_back(WithoutTimes(v));
    return a;
  }
  if (!j.is_object()) return j;
  nlohmann::json o = nlohmann::json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k == "sensors" || (k.size() > 3 && k.substr(k.size() - 3) == "_ms")) continue;
    o[k] = WithoutTimes(it.value());
  }
  return o;
}

std::vector<nlohmann::json> Steps(const std::string& run_dir) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(run_dir + "/steps.jsonl");
  for (std::string line; std::getline(in, line);) lines.push_back(WithoutTimes(nlohmann::json::parse(line)));
  return lines;
}

EpisodeResult RunCpp(const std::string& planner, const std::string& out) {
  const ScenarioSpec spec = LoadScenario(kScenario);
  EpisodeOptions o;
  o.id.scenario_file = kScenario;
  o.id.scenario = spec.name;
  o.id.scenario_type = spec.type;
  o.id.seed = spec.seed;
  o.id.run_id = spec.name + "-s" + std::to_string(spec.seed);
  o.id.planner = planner;
  o.run_dir = out;
  o.cache_dir = Cache();
  return RunEpisode(o);
}

class RunnerStepperTest : public ::testing::TestWithParam<bool> {};

TEST_P(RunnerStepperTest, ConstantVelocityProposalsEqualTheCppPlanner) {
  const bool gate = GetParam();
  const std::string tag = gate ? "gated" : "raw";
  const EpisodeResult cpp = RunCpp(gate ? "constant-velocity+gate" : "constant-velocity", BaseDir() + "/cpp-" + tag);
  ASSERT_TRUE(cpp.ok) << cpp.error;

  StepperOptions o;
  o.scenario_file = kScenario;
  o.run_dir = BaseDir() + "/stepper-" + tag;
  o.cache_dir = Cache();
  o.gate = gate;
  EpisodeStepper stepper(o);
  int decisions = 0;
  StepOutcome last;
  while (!stepper.done()) {
    const model::Observation obs = stepper.Observation();
    ASSERT_EQ(obs.frames.size(), 1u);
    ASSERT_EQ(obs.frames[0].images.size(), 6u);
    EXPECT_EQ(obs.frames[0].images[0].width, kDefaultRenderWidth);
    EXPECT_DOUBLE_EQ(obs.frames[0].t_s, stepper.state().t_s);
    const EgoState& ego = stepper.state().ego;
    last = stepper.Step(ConstantVelocityTrajectory(ego.speed_mps, ego.yaw_rate_rps));
    ++decisions;
    EXPECT_EQ(last.done, stepper.done());
  }
  EXPECT_THROW(stepper.Step(std::nullopt), std::logic_error);
  const EpisodeResult mine = stepper.Finish();
  ASSERT_TRUE(mine.ok) << mine.error;
  EXPECT_EQ(mine.id.planner, gate ? "model+gate" : "model");
  EXPECT_EQ(mine.metrics, cpp.metrics);
  EXPECT_EQ(last.metrics, cpp.metrics);  // the last step's metrics so far are the episode's
  EXPECT_EQ(decisions, cpp.metrics.at("decisions").get<int>());
  EXPECT_EQ(ReadFileToString(o.run_dir + "/timeline.json"), ReadFileToString(BaseDir() + "/cpp-" + tag + "/timeline.json"));
  EXPECT_EQ(Steps(o.run_dir), Steps(BaseDir() + "/cpp-" + tag));
  EXPECT_TRUE(fs::exists(o.run_dir + "/timing.json"));
  EXPECT_THROW(stepper.Finish(), std::logic_error);
}

INSTANTIATE_TEST_SUITE_P(Gate, RunnerStepperTest, ::testing::Bool());

TEST(RunnerStepperMisuseTest, NoProposalIsAModelFailureAndBadOptionsThrow) {
  StepperOptions o;
  o.scenario_file = kScenario;
  o.run_dir = BaseDir() + "/nan";
  o.cache_dir = Cache();
  EpisodeStepper stepper(o);
  const StepOutcome first = stepper.Step(std::nullopt);
  EXPECT_EQ(first.decision.at("decision").at("reject_reason"), "nan");
  EXPECT_TRUE(first.reward.at("gate_rejected").get<bool>());
  EXPECT_FALSE(first.done);
  const EpisodeResult partial = stepper.Finish();  // before done: what was driven
  ASSERT_TRUE(partial.ok) << partial.error;
  EXPECT_EQ(partial.metrics.at("decisions"), 1);

  StepperOptions bad = o;
  bad.perception = "model";
  EXPECT_THROW(EpisodeStepper{bad}, std::invalid_argument);
  bad = o;
  bad.scenario_file = BaseDir() + "/missing.yaml";
  EXPECT_THROW(EpisodeStepper{bad}, InputError);
}

}  // namespace
}  // namespace occloop
