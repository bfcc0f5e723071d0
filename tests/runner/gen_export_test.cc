// runner/gen_export.h through the library (no occloop binary): the smoke
// suite's expert drives, 1 s each at 176x64, exported by forked workers and
// by one scene in this process; the tree reads back through datasets/.
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "core/io.h"
#include "datasets/nuscenes.h"
#include "datasets/nuscenes_export.h"
#include "runner/gen_export.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

constexpr size_t kScenes = 3, kKeyframesPerScene = 3;  // t = 0, 0.5, 1.0 s

GenExportOptions Options(const std::string& name, int jobs) {
  GenExportOptions o;
  o.suite_file = testing::SourceDir() + "/scenarios/suites/smoke.yaml";
  o.out_dir = testing::BinaryDir() + "/gen_export_test/" + name;
  o.cache_dir = testing::BinaryDir() + "/gen_export_test/cache";  // shared: same networks
  o.width = 176;
  o.height = 64;
  o.jobs = jobs;
  o.max_duration_s = 1.0;
  fs::remove_all(o.out_dir);
  return o;
}

std::string Table(const GenExportOptions& o, const std::string& version, const std::string& table) {
  return ReadFileToString(o.out_dir + "/" + version + "/" + table + ".json");
}

TEST(GenExport, WorkersExportTheSuiteAndResume) {
  const GenExportOptions o = Options("j2", 2);
  const GenExportPlan plan = PlanGenExport(o);
  ASSERT_EQ(plan.suite.entries.size(), kScenes);
  EXPECT_EQ(plan.done_before, 0u);
  EXPECT_EQ(plan.pending, (std::vector<size_t>{0, 1, 2}));

  const GenExportResult r = ExportDataset(o, plan);
  ASSERT_TRUE(r.complete()) << r.failed << " failed";
  EXPECT_EQ(r.workers_failed, 0u);
  EXPECT_EQ(r.version, "v1.0-smoke");
  EXPECT_EQ(r.scenes, kScenes);
  EXPECT_EQ(r.keyframes, kScenes * kKeyframesPerScene);
  EXPECT_EQ(r.new_keyframes, r.keyframes);

  const NuScenesTables t = ReadNuScenes(o.out_dir, r.version);
  ASSERT_EQ(t.scene.size(), kScenes);
  EXPECT_EQ(t.sample_annotation.size(), r.annotations);
  for (size_t i = 0; i < kScenes; ++i) {
    EXPECT_EQ(t.scene[i].name, plan.suite.entries[i].run_id());  // suite order, whatever finished first
    EXPECT_EQ(t.scene[i].nbr_samples, static_cast<int>(kKeyframesPerScene));
  }
  EXPECT_EQ(t.sample[0].timestamp, ExportSceneStart_us(0));
  EXPECT_EQ(t.sample[kKeyframesPerScene].timestamp, ExportSceneStart_us(1));
  EXPECT_EQ(t.sample_data.size(), 6 * t.sample.size());
  EXPECT_EQ(t.sensor.size(), 6u);  // shared rows kept once over the scenes
  const NuScenesIndex idx(t);
  for (const NuSample& s : t.sample) {
    for (const NuScene& sc : t.scene) {
      if (sc.token != s.scene_token) continue;
      EXPECT_TRUE(FileExists(o.out_dir + "/" + ExportLabelsPath(sc.name, s.token))) << s.token;
    }
    for (const auto& [channel, d] : idx.KeyframeData(s.token)) {
      EXPECT_EQ(d->width, 176) << channel;
      EXPECT_TRUE(FileExists(o.out_dir + "/" + d->filename)) << d->filename;
    }
  }

  // A second call finds every part done, generates nothing, writes the same tables.
  const std::string before = Table(o, r.version, "sample_annotation");
  const GenExportPlan again = PlanGenExport(o);
  EXPECT_EQ(again.done_before, kScenes);
  EXPECT_TRUE(again.pending.empty());
  const GenExportResult r2 = ExportDataset(o, again);
  ASSERT_TRUE(r2.complete());
  EXPECT_EQ(r2.new_keyframes, 0u);
  EXPECT_EQ(Table(o, r.version, "sample_annotation"), before);

  // One worker writes the same bytes.
  const GenExportOptions o1 = Options("j1", 1);
  ASSERT_TRUE(ExportDataset(o1, PlanGenExport(o1)).complete());
  for (const char* table : {"scene", "sample", "sample_data", "ego_pose", "calibrated_sensor", "instance",
                            "sample_annotation", "category", "map", "log"}) {
    EXPECT_EQ(Table(o1, r.version, table), Table(o, r.version, table)) << table;
  }
  const std::string labels = ExportLabelsPath(t.scene[2].name, t.sample[2 * kKeyframesPerScene + 1].token);
  EXPECT_EQ(ReadFileToString(o1.out_dir + "/" + labels), ReadFileToString(o.out_dir + "/" + labels));
}

TEST(GenExport, MissingPartLeavesTheTreeUnmergedUntilRerun) {
  GenExportOptions o = Options("missing", 1);
  GenExportPlan plan = PlanGenExport(o);
  // Generate only the first scene in this process: the export is incomplete.
  EXPECT_EQ(GenerateScene(o, plan.suite.entries[0], 0), kKeyframesPerScene);
  EXPECT_EQ(ReadFileToString(o.out_dir + "/.parts/" + plan.suite.entries[0].run_id() + "/done"), "3\n");
  GenExportPlan partial = plan;
  partial.pending.clear();  // nothing run: two entries stay without a part
  const GenExportResult r = ExportDataset(o, partial);
  EXPECT_FALSE(r.complete());
  EXPECT_EQ(r.failed, 2u);
  EXPECT_TRUE(r.version.empty());
  EXPECT_FALSE(fs::exists(o.out_dir + "/v1.0-smoke"));
  // The rerun plans only the two missing scenes.
  const GenExportPlan rerun = PlanGenExport(o);
  EXPECT_EQ(rerun.done_before, 1u);
  EXPECT_EQ(rerun.pending, (std::vector<size_t>{1, 2}));
}

TEST(GenExport, OptionsAreValidated) {
  GenExportOptions o;
  o.suite_file = "s.yaml";
  o.out_dir = "out";
  EXPECT_NO_THROW(o.Validate());
  EXPECT_EQ(o.CacheDir(), "out/.cache");
  GenExportOptions bad = o;
  bad.width = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = o;
  bad.jobs = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = o;
  bad.max_duration_s = -1.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = o;
  bad.out_dir.clear();
  EXPECT_THROW(PlanGenExport(bad), std::invalid_argument);
}

}  // namespace
}  // namespace occloop
