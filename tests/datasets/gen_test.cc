// Round trip: `occloop gen` -> datasets/ reader gives back the poses,
// calibration, boxes and labels of the same expert drive, which this test
// replays in-process with the simulator and the renderer.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/camera_rig.h"
#include "core/io.h"
#include "core/time_base.h"
#include "datasets/map_mask.h"
#include "datasets/nuscenes.h"
#include "render/scene.h"
#include "render/voxeliser.h"
#include "scenarios/scenario.h"
#include "sim/traffic_sim.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

TEST(Gen, TablesAndLabelsMatchTheExpertDrive) {
  const std::string out = ::testing::TempDir() + "/occloop_gen_test";
  std::filesystem::remove_all(out);
  const std::string suite = testing::SourceDir() + "/tests/datasets/data/gen_suite.yaml";
  const std::string cmd = testing::BinaryDir() + "/apps/occloop gen " + suite + " --out " + out +
                          " --resolution 96x54 --max-duration 1.0 -j 1 >" + out + ".log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadFileToString(out + ".log");
  const NuScenesTables t = ReadNuScenes(out, "v1.0-gentest");
  ASSERT_EQ(t.scene.size(), 1u);
  EXPECT_EQ(t.scene[0].name, "smoke_hard_braking_lead-s0");
  ASSERT_EQ(t.sample.size(), 3u);  // t = 0, 0.5, 1.0 s
  EXPECT_EQ(t.sample[1].timestamp - t.sample[0].timestamp, 500000);
  EXPECT_EQ(t.sample_data.size(), 18u);
  const NuScenesIndex idx(t);

  // Calibration is the rig at the export resolution.
  const CameraRig rig = NuScenesRig().Scaled(96, 54);
  for (const CameraSpec& c : rig.cameras) {
    const auto data = idx.KeyframeData(t.sample[0].token);
    ASSERT_TRUE(data.count(c.name)) << c.name;
    const NuSampleData& d = *data.at(c.name);
    EXPECT_EQ(d.width, 96);
    EXPECT_TRUE(FileExists(out + "/" + d.filename)) << d.filename;
    const std::string stem = std::filesystem::path(d.filename).stem().string();
    EXPECT_TRUE(FileExists(out + "/depth/" + c.name + "/" + stem + ".png"));
    EXPECT_TRUE(FileExists(out + "/semantic/" + c.name + "/" + stem + ".png"));
    const NuCalibratedSensor& cs = idx.calibrated_sensor(d.calibrated_sensor_token);
    EXPECT_NEAR(cs.camera_intrinsic[0][0], c.intrinsics.fx, 1e-9);
    EXPECT_NEAR(cs.camera_intrinsic[1][2], c.intrinsics.cy, 1e-9);
    EXPECT_TRUE(RotationFromWxyz(cs.rotation).isApprox(c.X_EC.linear(), 1e-9)) << c.name;
    EXPECT_NEAR(cs.translation[2], c.X_EC.translation().z(), 1e-12);
  }

  // The map mask the devkit loads: the file map.json names, linked to the scene's log.
  ASSERT_EQ(t.map.size(), 1u);
  EXPECT_EQ(t.map[0].category, "semantic_prior");
  EXPECT_EQ(t.map[0].log_tokens, std::vector<std::string>{t.scene[0].log_token});
  const MapMask mask = ReadMapMaskPng(out + "/" + t.map[0].filename);

  // Replay the expert in this process and compare poses, boxes and labels.
  const ScenarioSpec spec = LoadScenario(testing::SourceDir() + "/scenarios/smoke/hard_braking_lead.yaml");
  SimSetup setup = MaterialiseScenario(spec, 0, out + "/.cache");
  setup.expert_drives_ego = true;
  setup.duration_s = 1.0;
  auto sim = TrafficSim::Start(setup);
  SceneConfig sc;
  RenderScene scene(sim->static_map(), sc);
  for (size_t k = 0; k < t.sample.size(); ++k) {
    while (sim->state().step < static_cast<long>(k) * kStepsPerKeyframe) sim->Step();
    const WorldState& s = sim->state();
    const NuSampleData& d = *idx.KeyframeData(t.sample[k].token).at("CAM_FRONT");
    const NuEgoPose& ep = idx.ego_pose(d.ego_pose_token);
    EXPECT_NEAR(ep.translation[0], s.ego.X_WE.x + kExportGlobalOffset_m, 1e-9) << "keyframe " << k;
    EXPECT_NEAR(ep.translation[1], s.ego.X_WE.y + kExportGlobalOffset_m, 1e-9);
    EXPECT_TRUE(mask.IsOnMask(ep.translation[0], ep.translation[1])) << "keyframe " << k;
    // 40 m to the left and to the right of the straight two-lane road: off the mask.
    for (double lateral_m : {40.0, -40.0}) {
      const Vec2 beside = s.ego.X_WE * Vec2(0.0, lateral_m) + Vec2::Constant(kExportGlobalOffset_m);
      EXPECT_FALSE(mask.IsOnMask(beside.x(), beside.y())) << "keyframe " << k;
    }
    EXPECT_NEAR(Pose2::FromIsometry3(Isometry3(RotationFromWxyz(ep.rotation))).yaw, s.ego.X_WE.yaw, 1e-9);
    const auto anns = idx.Annotations(t.sample[k].token);
    ASSERT_EQ(anns.size(), s.agents.size() + sim->static_map().props().size());
    for (const AgentState& a : s.agents) {
      bool found = false;
      for (const NuSampleAnnotation* ann : anns) {
        if (std::abs(ann->translation[0] - kExportGlobalOffset_m - a.box_W.center.x()) > 1e-9 ||
            std::abs(ann->translation[1] - kExportGlobalOffset_m - a.box_W.center.y()) > 1e-9) {
          continue;
        }
        found = true;
        EXPECT_EQ(ann->size, (std::array<double, 3>{a.box_W.width, a.box_W.length, a.box_W.height}));  // w, l, h
      }
      EXPECT_TRUE(found) << a.id << " not annotated at keyframe " << k;
    }
    scene.Update(s);
    const Occ3dLabels expect = Voxeliser().Compute(scene, NuScenesRig());
    const Occ3dLabelArrays got = ReadOcc3dLabels(out + "/gts/" + t.scene[0].name + "/" + t.sample[k].token + "/labels.npz");
    EXPECT_EQ(got.semantics, expect.semantics.labels) << "keyframe " << k;
    EXPECT_EQ(got.mask_camera, expect.mask_camera);
    EXPECT_EQ(got.mask_lidar, expect.mask_lidar);
  }
  // Instances link their annotations in time order.
  for (const NuInstance& in : t.instance) EXPECT_EQ(in.nbr_annotations, 3) << in.token;

  // Rerunning resumes: nothing is regenerated and the tables are unchanged.
  const std::string before = ReadFileToString(out + "/v1.0-gentest/sample_annotation.json");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadFileToString(out + ".log");
  EXPECT_NE(ReadFileToString(out + ".log").find("(1 already done)"), std::string::npos) << ReadFileToString(out + ".log");
  EXPECT_EQ(ReadFileToString(out + "/v1.0-gentest/sample_annotation.json"), before);

  // numpy reads the labels.
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0) {
    const std::string npz = out + "/gts/" + t.scene[0].name + "/" + t.sample[0].token + "/labels.npz";
    const std::string py = "/usr/bin/python3 -c \"import numpy as np; z = np.load('" + npz +
                           "'); assert z['semantics'].shape == (200, 200, 16); assert z['mask_camera'].dtype == np.uint8; "
                           "assert (z['semantics'] == 11).sum() > 1000\"";
    EXPECT_EQ(std::system(py.c_str()), 0);
  }
}

}  // namespace
}  // namespace occloop
