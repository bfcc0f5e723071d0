// End-to-end open-loop evaluation on a small `occloop gen` export (the smoke
// suite, 4 s per scene at 352x128: 3 scenes x 9 keyframes, 3 per scene with six
// future keyframes). The export is made once per build folder and reused.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/io.h"
#include "core/npz.h"
#include "datasets/nuscenes.h"
#include "openloop/evaluate.h"
#include "openloop/predictor.h"
#include "tests/test_util.h"

namespace occloop::openloop {
namespace {

namespace fs = std::filesystem;

constexpr const char* kVersion = "v1.0-smoke";
constexpr int kScenes = 3, kKeyframes = 9, kFullFuture = 3;

std::string Occloop() { return testing::BinaryDir() + "/apps/occloop"; }

int Shell(const std::string& cmd, std::string* output = nullptr) {
  const std::string log = ::testing::TempDir() + "/openloop_cmd.log";
  const int rc = std::system((cmd + " >" + log + " 2>&1").c_str());
  if (output) *output = ReadFileToString(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// The generated tree, made on first use and kept keyed on its parameters.
const std::string& GenRoot() {
  static const std::string root = [] {
    const std::string key = "smoke.yaml --resolution 352x128 --max-duration 4\n";
    const std::string dir = testing::BinaryDir() + "/openloop_test_data/smoke_352x128_d4";
    if (FileExists(dir + "/ready") && ReadFileToString(dir + "/ready") == key) return dir;
    fs::remove_all(dir);
    std::string out;
    const int rc = Shell(Occloop() + " gen " + testing::SourceDir() + "/scenarios/suites/smoke.yaml --out " + dir +
                           " --resolution 352x128 --max-duration 4 -j 2",
                       &out);
    if (rc != 0) throw std::runtime_error("occloop gen failed:\n" + out);
    WriteFileAtomic(dir + "/ready", key);
    return dir;
  }();
  return root;
}

OpenLoopOptions Options(const std::string& out, const std::string& model) {
  OpenLoopOptions o;
  o.dataroot = GenRoot();
  o.version = kVersion;
  o.split = "all";
  o.model_name = model;
  o.out_dir = out;
  fs::remove_all(out);
  return o;
}

std::string Fresh(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/openloop_" + name;
  fs::remove_all(d);
  return d;
}

/// tables.json without the model name (which names the predictor).
nlohmann::json Tables(const std::string& out) {
  nlohmann::json j = ReadJsonFile(out + "/tables.json");
  j.erase("model");
  for (auto& row : j["table2_forecast"]) row.erase("model");
  return j;
}

TEST(OpenLoopGen, OracleIsPerfectAndCopyPasteIsWorseAtEveryHorizon) {
  OpenLoopOptions o = Options(Fresh("oracle"), "oracle");
  o.copy_paste = true;
  o.jobs = 2;
  const OpenLoopRunResult r = RunOpenLoop(o, MakePredictorFactory("oracle"), {});
  const nlohmann::json& j = r.tables;
  EXPECT_EQ(j["samples"], kScenes * kKeyframes);
  EXPECT_EQ(j["scored"]["occupancy"], kScenes * kKeyframes);
  EXPECT_EQ(j["scored"]["forecast"], kScenes * kFullFuture);
  EXPECT_EQ(j["scored"]["planning"], kScenes * kFullFuture);
  EXPECT_EQ(j["skipped"]["planning"]["no 6 future keyframes"], kScenes * (kKeyframes - kFullFuture));
  EXPECT_DOUBLE_EQ(j["table1_occupancy"]["miou_pct"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["table1_occupancy"]["iou_pct"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["table1_occupancy"]["class_iou_pct"]["driveable_surface"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["rayiou"]["rayiou_pct"].get<double>(), 100.0);
  const nlohmann::json& oracle = j["table2_forecast"][0];
  const nlohmann::json& cp = j["table2_forecast"][1];
  EXPECT_EQ(cp["model"], "copy-paste:oracle");
  for (const char* h : {"1s", "2s", "3s", "avg"}) {
    EXPECT_DOUBLE_EQ(oracle["miou_" + std::string(h) + "_pct"].get<double>(), 100.0) << h;
    EXPECT_DOUBLE_EQ(oracle["iou_" + std::string(h) + "_pct"].get<double>(), 100.0) << h;
    EXPECT_LT(cp["miou_" + std::string(h) + "_pct"].get<double>(), 95.0) << h;
    EXPECT_LT(cp["iou_" + std::string(h) + "_pct"].get<double>(), 95.0) << h;
  }
  // The world moves on: the copied grid gets worse with the horizon.
  EXPECT_GT(cp["miou_1s_pct"].get<double>(), cp["miou_3s_pct"].get<double>());
  const nlohmann::json& plan = j["table3_planning"];
  for (const char* h : {"1s", "2s", "3s", "avg"}) {
    EXPECT_DOUBLE_EQ(plan["l2_stp3_m_" + std::string(h)].get<double>(), 0.0) << h;
    EXPECT_DOUBLE_EQ(plan["l2_at_m_" + std::string(h)].get<double>(), 0.0) << h;
    // The ground truth's own collisions are left out (docs/metrics.md): its rate is 0.
    EXPECT_DOUBLE_EQ(plan["collision_stp3_pct_" + std::string(h)].get<double>(), 0.0) << h;
    EXPECT_DOUBLE_EQ(plan["collision_exact_pct_" + std::string(h)].get<double>(), 0.0) << h;
  }
  EXPECT_TRUE(FileExists(o.out_dir + "/tables.md"));
  EXPECT_EQ(ReadJsonFile(o.out_dir + "/tables.json"), j);
}

// oracle:NXxNYxNZ is the ceiling of a coarser grid: below 100, lower for a
// coarser grid, and 100 for the Occ3D grid itself; a bad grid is one InputError.
TEST(OpenLoopGen, OracleOfACoarserGridIsItsCeiling) {
  auto miou = [](const std::string& spec) {
    OpenLoopOptions o = Options(Fresh("ceiling_" + spec.substr(7)), spec);
    return RunOpenLoop(o, MakePredictorFactory(spec), {}).tables["table1_occupancy"]["miou_pct"].get<double>();
  };
  const double full = miou("oracle:200x200x16"), fine = miou("oracle:100x100x16"), coarse = miou("oracle:50x50x4");
  EXPECT_DOUBLE_EQ(full, 100.0);
  EXPECT_LT(fine, 90.0);
  EXPECT_GT(fine, coarse + 10.0);
  std::printf("ceiling mIoU: 100x100x16 %.2f, 50x50x4 %.2f\n", fine, coarse);
  EXPECT_THROW(MakePredictorFactory("oracle:30x30x16"), InputError);
  EXPECT_THROW(MakePredictorFactory("oracle:100x100"), InputError);
}

TEST(OpenLoopGen, TablesDoNotDependOnJobs) {
  OpenLoopOptions a = Options(Fresh("j1"), "oracle"), b = Options(Fresh("j3"), "oracle");
  a.copy_paste = b.copy_paste = true;
  b.jobs = 3;
  RunOpenLoop(a, MakePredictorFactory("oracle"), {});
  RunOpenLoop(b, MakePredictorFactory("oracle"), {});
  EXPECT_EQ(ReadFileToString(a.out_dir + "/tables.json"), ReadFileToString(b.out_dir + "/tables.json"));
  EXPECT_EQ(ReadFileToString(a.out_dir + "/samples.jsonl"), ReadFileToString(b.out_dir + "/samples.jsonl"));
}

TEST(OpenLoopGen, ResumeAfterAnInterruptionGivesTheSameTables) {
  OpenLoopOptions full = Options(Fresh("full"), "oracle");
  full.copy_paste = true;
  RunOpenLoop(full, MakePredictorFactory("oracle"), {});
  // An interrupted run: 10 committed samples and half of the 11th line.
  OpenLoopOptions cut = Options(Fresh("cut"), "oracle");
  cut.copy_paste = true;
  MakeDirs(cut.out_dir);
  std::ifstream in(full.out_dir + "/samples.jsonl");
  std::string line, journal;
  for (int i = 0; i < 10 && std::getline(in, line); ++i) journal += line + "\n";
  std::getline(in, line);
  journal += line.substr(0, line.size() / 2);
  WriteFileAtomic(cut.out_dir + "/samples.jsonl", journal);
  fs::copy_file(full.out_dir + "/run.json", cut.out_dir + "/run.json");
  // Without --resume the folder is refused; with it the run completes.
  EXPECT_THROW(RunOpenLoop(cut, MakePredictorFactory("oracle"), {}), InputError);
  cut.resume = true;
  size_t first_total = 0;
  OpenLoopRunResult r;
  {
    testing::ExpectWarnings torn;  // "line 11 is incomplete"
    r = RunOpenLoop(cut, MakePredictorFactory("oracle"), [&](const OpenLoopProgress& p) {
      if (!first_total) first_total = p.total;
    });
  }
  EXPECT_EQ(r.resumed, 10u);
  EXPECT_EQ(first_total, static_cast<size_t>(kScenes * kKeyframes - 10));
  EXPECT_EQ(ReadFileToString(cut.out_dir + "/tables.json"), ReadFileToString(full.out_dir + "/tables.json"));
  EXPECT_EQ(ReadFileToString(cut.out_dir + "/samples.jsonl"), ReadFileToString(full.out_dir + "/samples.jsonl"));
  // A resume against other options is refused, naming the key.
  OpenLoopOptions other = cut;
  other.copy_paste = false;
  try {
    RunOpenLoop(other, MakePredictorFactory("oracle"), {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "copy_paste") << e.what();
  }
}

TEST(OpenLoopGen, DumpThenScoreReproducesTheTables) {
  // The untrained tiny PreWorld through the CLI: images, calibration, history and ego state
  // go through the model; its dump scored by `occloop score` gives the same tables.
  const std::string out = Fresh("tiny"), dump = Fresh("tiny_dump"), scored = Fresh("tiny_scored");
  const std::string common = " --dataroot " + GenRoot() + " --version " + kVersion + " --split all --limit 6 --copy-paste";
  std::string log;
  ASSERT_EQ(Shell(Occloop() + " openloop" + common + " --model preworld-untrained:" + testing::SourceDir() +
                    "/model/configs/tiny.yaml -j 2 --dump " + dump + " --out " + out,
                &log),
            0)
      << log;
  EXPECT_NE(log.find("## Table 1"), std::string::npos) << log;
  EXPECT_NE(log.find("samples/s"), std::string::npos) << log;
  ASSERT_EQ(Shell(Occloop() + " score " + dump + common + " --out " + scored, &log), 0) << log;
  const nlohmann::json a = Tables(out), b = Tables(scored);
  EXPECT_EQ(a, b) << a.dump(1) << "\n" << b.dump(1);
  EXPECT_EQ(a["scored"]["planning"], kFullFuture);
  EXPECT_EQ(a["scored"]["occupancy"], 6);
  EXPECT_GT(a["table3_planning"]["l2_stp3_m_3s"].get<double>(), 0.0);  // an untrained model is not the expert

  // Missing and malformed prediction files are named and counted; the run goes on.
  const NuScenesTables t = ReadNuScenes(GenRoot(), kVersion);
  const std::string t0 = t.sample[0].token, t1 = t.sample[1].token;
  fs::remove(dump + "/" + t0 + "/traj.json");
  WriteFileAtomic(dump + "/" + t1 + "/occ.npz", "truncated");
  const std::string scored2 = Fresh("tiny_scored2");
  ASSERT_EQ(Shell(Occloop() + " score " + dump + common + " --out " + scored2, &log), 0) << log;
  const nlohmann::json c = Tables(scored2);
  EXPECT_EQ(c["skipped"]["planning"]["traj.json missing"], 1);
  EXPECT_EQ(c["skipped"]["occupancy"]["occ.npz malformed"], 1);
  EXPECT_EQ(c["scored"]["occupancy"], 5);
  EXPECT_EQ(c["scored"]["planning"], kFullFuture - 1);
  EXPECT_NE(log.find(dump + "/" + t0 + "/traj.json"), std::string::npos) << log;
  EXPECT_NE(log.find(dump + "/" + t1 + "/occ.npz"), std::string::npos) << log;
  // A tree that is not there: exit 2, naming the table file.
  ASSERT_EQ(Shell(Occloop() + " score " + dump + " --dataroot /nonexistent --version v1.0-x --split all --out " + scored2, &log), 2);
  EXPECT_NE(log.find("/nonexistent/v1.0-x/"), std::string::npos) << log;
}

TEST(OpenLoopGen, BadLabelAndMissingImageAreSkippedAndCounted) {
  // A copy of the tree with sample 0's labels truncated, sample 1's of the wrong shape and
  // one of sample 3's images gone.
  const std::string root = Fresh("broken_tree");
  fs::copy(GenRoot(), root, fs::copy_options::recursive);
  const NuScenesTables t = ReadNuScenes(root, kVersion);
  const NuScenesIndex idx(t);
  const std::string scene = t.scene[0].name;
  const std::string label0 = root + "/gts/" + scene + "/" + t.sample[0].token + "/labels.npz";
  const std::string label1 = root + "/gts/" + scene + "/" + t.sample[1].token + "/labels.npz";
  const std::string bytes = ReadFileToString(label0);
  WriteFileAtomic(label0, bytes.substr(0, bytes.size() / 3));
  WriteNpz(label1, {{"semantics", NpyArray::From<uint8_t>({200, 200, 8}, std::vector<uint8_t>(320000, 17))},
                    {"mask_lidar", NpyArray::From<uint8_t>({200, 200, 8}, std::vector<uint8_t>(320000, 1))},
                    {"mask_camera", NpyArray::From<uint8_t>({200, 200, 8}, std::vector<uint8_t>(320000, 1))}});
  const std::string image3 = root + "/" + idx.KeyframeData(t.sample[3].token).at("CAM_BACK")->filename;
  fs::remove(image3);

  OpenLoopOptions o = Options(Fresh("broken_out"), "tiny");
  o.dataroot = root;
  o.limit = 4;
  OpenLoopRunResult r;
  {
    testing::ExpectWarnings expected;
    r = RunOpenLoop(o, MakePredictorFactory("preworld-untrained:" + testing::SourceDir() + "/model/configs/tiny.yaml"), {});
  }
  const nlohmann::json& j = r.tables;
  EXPECT_EQ(j["samples"], 4);
  EXPECT_EQ(j["scored"]["occupancy"], 1);  // sample 2
  EXPECT_EQ(j["skipped"]["occupancy"]["labels.npz malformed"], 2);
  EXPECT_EQ(j["skipped"]["occupancy"]["image unreadable"], 1);
  EXPECT_EQ(j["scored"]["planning"], 3);   // samples 0-2: the model ran, the labels do not matter
  EXPECT_EQ(j["skipped"]["planning"]["image unreadable"], 1);
  EXPECT_EQ(j["scored"]["forecast"], 3);
  // One example message per reason names the file (and the key for the wrong shape).
  EXPECT_NE(r.reason_examples.at("image unreadable").find(image3), std::string::npos);
  const std::string bad = r.reason_examples.at("labels.npz malformed");
  EXPECT_TRUE(bad.find(label0) != std::string::npos || bad.find(label1) != std::string::npos) << bad;
  EXPECT_NE(FormatSkipSummary(r).find("labels.npz malformed"), std::string::npos);
}

}  // namespace
}  // namespace occloop::openloop
