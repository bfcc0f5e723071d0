// openloop/ on small hand-computed inputs: splits, the hand-written mini
// nuScenes tree (tests/data/nuscenes_mini), scoring and the tables.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "core/npz.h"
#include "datasets/nuscenes.h"
#include "metrics/ray_iou.h"
#include "openloop/dataset.h"
#include "openloop/predictor.h"
#include "datasets/splits.h"
#include "openloop/tables.h"
#include "tests/test_util.h"

namespace occloop::openloop {
namespace {

const std::string kMini = testing::TestDataDir() + "/nuscenes_mini";

std::string Tok(const std::string& prefix, int i) {
  char buf[8];
  std::snprintf(buf, sizeof(buf), "%04x", i);
  std::string s = prefix + buf;
  return s + std::string(32 - s.size(), '0');
}

// ---- splits ----

TEST(OpenLoopSplits, OfficialListsHaveTheDevkitSizesAndMembers) {
  EXPECT_EQ(OfficialSplit("train")->size(), 700u);
  EXPECT_EQ(OfficialSplit("val")->size(), 150u);
  EXPECT_EQ(OfficialSplit("test")->size(), 150u);
  EXPECT_EQ(*OfficialSplit("mini_train"), (std::vector<std::string>{"scene-0061", "scene-0553", "scene-0655", "scene-0757",
                                                                     "scene-0796", "scene-1077", "scene-1094", "scene-1100"}));
  EXPECT_EQ(*OfficialSplit("mini_val"), (std::vector<std::string>{"scene-0103", "scene-0916"}));
  EXPECT_EQ(OfficialSplit("val")->front(), "scene-0003");
  EXPECT_EQ(OfficialSplit("val")->back(), "scene-1073");
  EXPECT_EQ(OfficialSplit("train")->front(), "scene-0001");
  EXPECT_EQ(OfficialSplit("train")->back(), "scene-1110");
  EXPECT_FALSE(OfficialSplit("trainval"));
}

TEST(OpenLoopSplits, VersionMismatchAndBadFilesAreClearErrors) {
  try {
    ResolveSplit("val", "v1.0-mini");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trainval"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ResolveSplit("mini_val", "v1.0-mini").size(), 2u);
  EXPECT_TRUE(ResolveSplit("all", "v1.0-anything").empty());
  EXPECT_THROW(ResolveSplit("/nonexistent/scenes.txt", "v1.0-mini"), InputError);
  const std::string file = ::testing::TempDir() + "/openloop_split.txt";
  WriteFileAtomic(file, "# my scenes\nscene-0061\n\n  scene-0103  \n");
  EXPECT_EQ(ResolveSplit(file, "v1.0-mini"), (std::vector<std::string>{"scene-0061", "scene-0103"}));
  WriteFileAtomic(file, "scene-0061\nscene-0061\n");
  try {
    ResolveSplit(file, "v1.0-mini");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
}

// ---- the hand-written mini tree ----

TEST(OpenLoopMiniTree, ReadsSweepLidarAndRadarRowsAndBuildsGroundTruth) {
  testing::ExpectWarnings expected;  // "7 of 8 split scenes are not in the tree"
  const OpenLoopDataset data(kMini, "v1.0-mini", ::testing::TempDir() + "/no_gts", *OfficialSplit("mini_train"));
  ASSERT_EQ(data.size(), 7u);  // keyframes only: the sweep is not a sample
  EXPECT_EQ(data.missing_scenes().size(), 7u);  // the other mini_train scenes are not in this tree
  EXPECT_EQ(data.token(0), Tok("5a3b", 0));
  EXPECT_EQ(data.scene_name(0), "scene-0061");
  EXPECT_EQ(data.tables().sample_data.size(), 16u);  // 7 lidar + 7 camera keyframes, 1 sweep, 1 radar

  // Poses come from LIDAR_TOP (camera poses drift 0.1 m east per keyframe).
  const SampleGroundTruth gt = data.LoadGroundTruth(0);
  ASSERT_TRUE(gt.full_future);
  const double want[6][2] = {{2.5, 0}, {5, 0}, {7.5, 0}, {10, 0}, {12.5, 0}, {15, 3}};
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(gt.trajectory.p_E[k].x(), want[k][0], 1e-9) << k;
    EXPECT_NEAR(gt.trajectory.p_E[k].y(), want[k][1], 1e-9) << k;
  }
  // Labels are absent: named with their path, per horizon.
  EXPECT_FALSE(gt.labels[0]);
  EXPECT_EQ(gt.label_missing[0].category, "labels.npz missing");
  EXPECT_NE(gt.label_missing[0].message.find("scene-0061/" + Tok("5a3b", 0) + "/labels.npz"), std::string::npos);
  EXPECT_NE(gt.label_missing[3].message.find(Tok("5a3b", 6)), std::string::npos);

  // Agents: the car along its next links (absent at keyframe 3, where the chain skips), the pedestrian at t only.
  ASSERT_EQ(gt.agents.size(), 3u);
  const AgentTrack* car = nullptr;
  const AgentTrack* ped = nullptr;
  const AgentTrack* barrier = nullptr;
  for (const AgentTrack& a : gt.agents) {
    if (a.cls == Occ3dClass::kCar) car = &a;
    if (a.cls == Occ3dClass::kPedestrian) ped = &a;
    if (a.cls == Occ3dClass::kBarrier) barrier = &a;
  }
  ASSERT_TRUE(car && ped && barrier);
  for (int k : {0, 1, 2, 4}) {
    ASSERT_TRUE(car->box_E[k]) << k;
    EXPECT_NEAR(car->box_E[k]->center.x(), 10.0, 1e-9);
    EXPECT_NEAR(car->box_E[k]->center.y(), 0.0, 1e-9);
    EXPECT_NEAR(car->box_E[k]->center.z(), 1.0, 1e-9);
    EXPECT_NEAR(car->box_E[k]->yaw, 0.0, 1e-9);
    EXPECT_DOUBLE_EQ(car->box_E[k]->length, 4.5);
    EXPECT_DOUBLE_EQ(car->box_E[k]->width, 1.9);
  }
  for (int k : {3, 5, 6}) EXPECT_FALSE(car->box_E[k]) << k;
  ASSERT_TRUE(ped->box_E[0]);
  EXPECT_NEAR(ped->box_E[0]->center.x(), 5.0, 1e-9);   // 5 m north of the ego = ahead
  EXPECT_NEAR(ped->box_E[0]->center.y(), -3.0, 1e-9);  // 3 m east = to the right
  EXPECT_NEAR(ped->box_E[0]->yaw, -kPi / 2, 1e-9);
  EXPECT_FALSE(ped->box_E[1]);

  // RayIoU origins: the seven keyframes' lidar (0.943713 m ahead, 1.84023 m up) in the ego frame at t.
  ASSERT_EQ(gt.ray_origins_E.size(), 7u);
  EXPECT_NEAR(gt.ray_origins_E[0].x(), 0.943713, 1e-9);
  EXPECT_NEAR(gt.ray_origins_E[0].z(), 1.84023, 1e-9);
  EXPECT_NEAR(gt.ray_origins_E[2].x(), 5.943713, 1e-9);
  EXPECT_NEAR(gt.ray_origins_E[6].x(), 15.943713, 1e-9);
  EXPECT_NEAR(gt.ray_origins_E[6].y(), 3.0, 1e-9);

  // Later samples lack six future keyframes.
  EXPECT_FALSE(data.LoadGroundTruth(1).full_future);
}

TEST(OpenLoopMiniTree, CommandAndEgoStateFollowTheLidarTrajectory) {
  const OpenLoopDataset data(kMini, "v1.0-mini", "", {"scene-0061"});
  // At t+3 s the lidar is 3 m to the left: ST-P3's LEFT (>= 2 m).
  EXPECT_EQ(data.Command(0), model::RouteCommand::kLeft);
  EXPECT_EQ(data.Command(1), model::RouteCommand::kStraight);  // no keyframe t+6
  const model::EgoStateVector e0 = data.EgoState(0);
  for (int r = 0; r < 5; ++r) {  // one keyframe of history: forward difference 2.5 m / 0.5 s, repeated
    EXPECT_FLOAT_EQ(e0[3 * r], 5.0f) << r;
    EXPECT_FLOAT_EQ(e0[3 * r + 1], 0.0f) << r;
    EXPECT_FLOAT_EQ(e0[3 * r + 2], 0.0f) << r;
  }
  EXPECT_FLOAT_EQ(e0[15], 0.0f);
  EXPECT_FLOAT_EQ(e0[18], 1.0f);  // left one-hot
  EXPECT_FLOAT_EQ(e0[19], 0.0f);
  // Keyframe 6: moved (-3, +2.5) m in the world (3 m left, 2.5 m ahead) in 0.5 s.
  const model::EgoStateVector e6 = data.EgoState(6);
  EXPECT_FLOAT_EQ(e6[12], 5.0f);
  EXPECT_FLOAT_EQ(e6[13], 6.0f);
  EXPECT_FLOAT_EQ(e6[16], 12.0f);  // ay = (6 - 0) / 0.5
  EXPECT_FLOAT_EQ(e6[19], 1.0f);   // straight
}

TEST(OpenLoopMiniTree, ObservationNamesTheMissingCamera) {
  const OpenLoopDataset data(kMini, "v1.0-mini", "", {});
  model::Observation obs;
  std::string category;
  const Status st = data.BuildObservation(0, 1, &obs, &category);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(category, "camera missing");
  EXPECT_NE(st.message().find("CAM_FRONT_RIGHT"), std::string::npos) << st.message();
}

TEST(OpenLoopMiniTree, BrokenTableIsAClearError) {
  const std::string root = ::testing::TempDir() + "/openloop_broken_tree";
  std::filesystem::remove_all(root);
  std::filesystem::copy(kMini, root, std::filesystem::copy_options::recursive);
  WriteFileAtomic(root + "/v1.0-mini/ego_pose.json", "[{\"token\": ");
  try {
    OpenLoopDataset data(root, "v1.0-mini", "", {});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ego_pose.json"), std::string::npos) << e.what();
  }
  std::filesystem::remove(root + "/v1.0-mini/ego_pose.json");
  EXPECT_THROW(OpenLoopDataset(root, "v1.0-mini", "", {}), InputError);
}

// ---- scoring and tables on a fixed input ----

constexpr size_t kN = 200 * 200 * 16;

/// Labels: everything free; voxels 0..9 car, 10..29 driveable surface; camera mask on 0..39.
Occ3dLabelArrays FixedLabels() {
  Occ3dLabelArrays l;
  l.semantics.assign(kN, kFreeLabel);
  l.mask_lidar.assign(kN, 1);
  l.mask_camera.assign(kN, 0);
  for (int i = 0; i < 10; ++i) l.semantics[i] = 4;
  for (int i = 10; i < 30; ++i) l.semantics[i] = 11;
  for (int i = 0; i < 40; ++i) l.mask_camera[i] = 1;
  return l;
}

SampleGroundTruth FixedGroundTruth() {
  SampleGroundTruth gt;
  gt.token = Tok("f1ed", 0);
  for (int h = 0; h < 4; ++h) gt.labels[h] = FixedLabels();
  gt.full_future = true;
  for (int k = 0; k < 6; ++k) gt.trajectory.p_E[k] = Vec2(2.5 * (k + 1), 0.0);
  gt.ray_origins_E = {NuScenesLidarOrigin_E()};
  return gt;
}

TEST(OpenLoopTables, HandComputedOccupancyForecastAndPlanning) {
  // Sample A. Prediction at t: car 0..4 right, 5..9 free (FN), voxels 30..32 car (FP, in the
  // mask), voxel 100 car (FP outside the mask); driveable 10..29 right.
  SampleGroundTruth a = FixedGroundTruth();
  SamplePrediction pa;
  std::vector<uint8_t> p0(kN, kFreeLabel);
  for (int i = 0; i < 5; ++i) p0[i] = 4;
  for (int i = 10; i < 30; ++i) p0[i] = 11;
  for (int i = 30; i < 33; ++i) p0[i] = 4;
  p0[100] = 4;
  pa.occupancy[0] = p0;
  // Forecasts: 1 s perfect; 2 s all driveable predicted as car; 3 s absent -> the sample
  // leaves the forecast table (the copy-paste row still uses the grid at t).
  pa.occupancy[1] = FixedLabels().semantics;
  std::vector<uint8_t> p2 = FixedLabels().semantics;
  for (int i = 10; i < 30; ++i) p2[i] = 4;
  pa.occupancy[2] = p2;
  pa.occupancy_missing[3] = {"occ.npz has no forecast", "x: key semantics_3s: missing"};
  // Trajectory: the ground truth drifting left by 0.5 m per step; a parked car at (18, 3)
  // overlaps the ego box at waypoint 6 (15, 3) only: collision at step 6 in both conventions.
  Trajectory ta = a.trajectory;
  for (int k = 0; k < 6; ++k) ta.p_E[k].y() = 0.5 * (k + 1);
  pa.trajectory = ta;
  AgentTrack car;
  car.id = "parked";
  car.cls = Occ3dClass::kCar;
  for (int k = 0; k <= 6; ++k) {
    Box b;
    b.center = Vec3(18.0, 3.0, 0.8);
    b.length = 4.5;
    b.width = 1.9;
    b.height = 1.6;
    car.box_E[k] = b;
  }
  AgentTrack cone = car;  // a static class: never in the collision protocols
  cone.cls = Occ3dClass::kTrafficCone;
  for (auto& b : cone.box_E) b->center = Vec3(2.5, 0.0, 0.3);
  a.agents = {car, cone};

  // Sample B: perfect prediction, no agents, only 4 future keyframes.
  SampleGroundTruth b = FixedGroundTruth();
  b.token = Tok("f1ed", 1);
  b.full_future = false;
  b.labels[3].reset();
  b.label_missing[3] = {"no future keyframe", "no keyframe 6 ahead"};
  SamplePrediction pb;
  for (int h = 0; h < 4; ++h) pb.occupancy[h] = FixedLabels().semantics;

  OpenLoopTables tables("fixed", Baselines{/*copy_paste=*/true, /*constant_velocity=*/false});
  const SampleScore sa = ScoreSample(a, pa, std::nullopt, Baselines{true, false});
  const SampleScore sb = ScoreSample(b, pb, std::nullopt, Baselines{true, false});
  EXPECT_EQ(sa.skipped.at("forecast").category, "occ.npz has no forecast");
  EXPECT_FALSE(sa.skipped.count("forecast_copy_paste"));
  EXPECT_EQ(sb.skipped.at("planning").category, "no 6 future keyframes");
  ASSERT_TRUE(sa.planning);
  EXPECT_EQ(sa.planning->agents.size(), 1u);  // the cone is dropped
  // The journal record reads back to the same contribution.
  tables.Add(SampleScore::FromJson(nlohmann::json::parse(sa.ToJson().dump()), "journal"));
  tables.Add(sb);
  const nlohmann::json j = tables.ToJson();

  // Table 1 over the mask (40 voxels per sample): car TP 5 + 10, FN 5, FP 3 -> 15 / 23;
  // driveable 40 / 40; mIoU over the two classes present; geometry: occupied TP 25 + 30,
  // FP 3, FN 5 -> 55 / 63.
  const auto& t1 = j["table1_occupancy"];
  EXPECT_EQ(t1["samples"], 2);
  EXPECT_NEAR(t1["class_iou_pct"]["car"].get<double>(), 100.0 * 15 / 23, 1e-6);
  EXPECT_NEAR(t1["class_iou_pct"]["driveable_surface"].get<double>(), 100.0, 1e-9);
  EXPECT_TRUE(t1["class_iou_pct"]["bus"].is_null());
  EXPECT_NEAR(t1["miou_pct"].get<double>(), 100.0 * (15.0 / 23 + 1) / 2, 1e-6);
  EXPECT_NEAR(t1["iou_pct"].get<double>(), 100.0 * 55 / 63, 1e-6);

  // Table 2, model row: no sample (A has no 3 s forecast, B no six future keyframes) -> null;
  // copy-paste row: sample A only.
  const auto& t2 = j["table2_forecast"];
  EXPECT_EQ(t2[0]["samples"], 0);
  EXPECT_TRUE(t2[0]["miou_1s_pct"].is_null());
  EXPECT_EQ(t2[1]["model"], "copy-paste:fixed");
  EXPECT_EQ(t2[1]["samples"], 1);
  // Copy-paste of A's grid at t against the full-grid labels: car TP 5, FN 5, FP 4 (30..32
  // and 100) -> 5 / 14; driveable 20 / 20; geometry TP 25, FP 4, FN 5 -> 25 / 34.
  EXPECT_NEAR(t2[1]["miou_1s_pct"].get<double>(), 100.0 * (5.0 / 14 + 1) / 2, 1e-6);
  EXPECT_NEAR(t2[1]["miou_avg_pct"].get<double>(), 100.0 * (5.0 / 14 + 1) / 2, 1e-6);
  EXPECT_NEAR(t2[1]["iou_3s_pct"].get<double>(), 100.0 * 25 / 34, 1e-6);

  // Table 3: sample A only. Errors 0.5 k m at step k.
  const auto& t3 = j["table3_planning"];
  EXPECT_EQ(t3["samples"], 1);
  EXPECT_NEAR(t3["l2_stp3_m_1s"].get<double>(), 0.75, 1e-9);
  EXPECT_NEAR(t3["l2_stp3_m_2s"].get<double>(), 1.25, 1e-9);
  EXPECT_NEAR(t3["l2_stp3_m_3s"].get<double>(), 1.75, 1e-9);
  EXPECT_NEAR(t3["l2_stp3_m_avg"].get<double>(), 1.25, 1e-9);
  EXPECT_NEAR(t3["l2_at_m_1s"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(t3["l2_at_m_3s"].get<double>(), 3.0, 1e-9);
  // Collision at step 6 only: 0 at 1 s and 2 s, 1/6 at 3 s, in both conventions.
  for (const char* conv : {"collision_stp3_pct", "collision_exact_pct"}) {
    EXPECT_NEAR(t3[std::string(conv) + "_1s"].get<double>(), 0.0, 1e-9) << conv;
    EXPECT_NEAR(t3[std::string(conv) + "_2s"].get<double>(), 0.0, 1e-9) << conv;
    EXPECT_NEAR(t3[std::string(conv) + "_3s"].get<double>(), 100.0 / 6, 1e-6) << conv;
  }
  // Left-out counts by metric and reason.
  EXPECT_EQ(j["scored"]["occupancy"], 2);
  EXPECT_EQ(j["scored"]["planning"], 1);
  EXPECT_EQ(j["skipped"]["planning"]["no 6 future keyframes"], 1);
  EXPECT_EQ(j["skipped"]["forecast"]["occ.npz has no forecast"], 1);
  EXPECT_EQ(j["skipped"]["forecast"]["no 6 future keyframes"], 1);
  // The Markdown carries the same numbers.
  const std::string md = tables.ToMarkdown();
  EXPECT_NE(md.find("| fixed | 82.61 | 87.30 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| L2 stp3 (m; ST-P3/VAD/paper: mean over the horizon) | 0.75 | 1.25 | 1.75 | 1.25 |"), std::string::npos) << md;
}

// The constant-velocity baseline: the ego's velocity at t held for 3 s,
// scored against the same ground truth and agents as the model's trajectory.
TEST(OpenLoopTables, ConstantVelocityRowsOnTheModelsSamples) {
  EXPECT_NEAR(ConstantVelocityTrajectory(Vec2(4.0, 1.0)).p_E[5].x(), 12.0, 1e-12);
  EXPECT_NEAR(ConstantVelocityTrajectory(Vec2(4.0, 1.0)).p_E[0].y(), 0.5, 1e-12);
  // The ground truth drives at 5 m/s (2.5 m per step); the previous keyframe says 4 m/s:
  // the baseline falls behind by 0.5 m per step (L2 stp3 0.75 / 1.25 / 1.75 m), no collision.
  SampleGroundTruth a = FixedGroundTruth();
  a.v_E_mps = Vec2(4.0, 0.0);
  SamplePrediction pa;
  pa.occupancy[0] = FixedLabels().semantics;
  pa.trajectory = a.trajectory;  // the model: perfect
  // Sample B: the first keyframe of its scene (no velocity): the model is scored, the baseline is not.
  SampleGroundTruth b = FixedGroundTruth();
  b.token = Tok("f1ed", 2);
  SamplePrediction pb = pa;
  // Sample C: no six future keyframes: neither.
  SampleGroundTruth c = FixedGroundTruth();
  c.token = Tok("f1ed", 3);
  c.full_future = false;
  c.v_E_mps = Vec2(4.0, 0.0);
  const Baselines with{false, true};
  OpenLoopTables tables("fixed", with);
  const SampleScore sa = ScoreSample(a, pa, std::nullopt, with);
  ASSERT_TRUE(sa.planning_constant_velocity);
  tables.Add(SampleScore::FromJson(nlohmann::json::parse(sa.ToJson().dump()), "journal"));  // via the journal
  const SampleScore sb = ScoreSample(b, pb, std::nullopt, with);
  EXPECT_EQ(sb.skipped.at("planning_constant_velocity").category, "no previous keyframe");
  EXPECT_FALSE(sb.skipped.count("planning"));
  tables.Add(sb);
  const SampleScore sc = ScoreSample(c, pb, std::nullopt, with);
  EXPECT_EQ(sc.skipped.at("planning_constant_velocity").category, "no 6 future keyframes");
  tables.Add(sc);
  const nlohmann::json j = tables.ToJson();
  EXPECT_EQ(j["table3_planning"]["samples"], 2);
  EXPECT_NEAR(j["table3_planning"]["l2_stp3_m_3s"].get<double>(), 0.0, 1e-12);
  const auto& cv = j["table3_planning_constant_velocity"];
  EXPECT_EQ(cv["samples"], 1);
  EXPECT_NEAR(cv["l2_stp3_m_1s"].get<double>(), 0.75, 1e-9);
  EXPECT_NEAR(cv["l2_stp3_m_3s"].get<double>(), 1.75, 1e-9);
  EXPECT_NEAR(cv["collision_exact_pct_3s"].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(j["skipped"]["planning_constant_velocity"]["no previous keyframe"], 1);
  const std::string md = tables.ToMarkdown();
  EXPECT_NE(md.find("| constant velocity: L2 stp3 (m; ST-P3/VAD/paper: mean over the horizon) | 0.75 | 1.25 | 1.75 | 1.25 |"),
            std::string::npos) << md;
  // Off: no row, no count.
  OpenLoopTables off("fixed", Baselines{});
  off.Add(ScoreSample(a, pa, std::nullopt, Baselines{}));
  EXPECT_FALSE(off.ToJson().contains("table3_planning_constant_velocity"));
  EXPECT_FALSE(off.ToJson()["scored"].contains("planning_constant_velocity"));
}

TEST(OpenLoopTables, RayCountsMergeLikeTheAccumulator) {
  SampleGroundTruth gt = FixedGroundTruth();
  // A wall of manmade in front of the lidar, a car behind it in the prediction only.
  std::vector<uint8_t> g(kN, kFreeLabel), p(kN, kFreeLabel);
  const OccGridSpec& spec = Occ3dGrid();
  for (int j = 80; j < 120; ++j) for (int k = 0; k < 16; ++k) { g[spec.Index(120, j, k)] = 15; p[spec.Index(122, j, k)] = 15; }
  for (int j = 90; j < 110; ++j) for (int k = 0; k < 16; ++k) p[spec.Index(110, j, k)] = 4;
  std::vector<Vec3> origins = {NuScenesLidarOrigin_E(), Vec3(-5, 2, 1.8)};
  RayIoUAccumulator direct;
  direct.AddSample(p, g, origins);
  direct.AddSample(g, g, origins);
  RayCounts merged;
  for (const auto* pred : {&p, &g}) {
    RayIoUAccumulator one;
    one.AddSample(*pred, g, origins);
    merged.Merge(RayCounts::Of(one));
  }
  EXPECT_EQ(merged.samples, 2);
  for (int t = 0; t < 3; ++t) EXPECT_DOUBLE_EQ(merged.RayIoUAt(t), direct.RayIoUAt(t)) << t;
  EXPECT_DOUBLE_EQ(merged.RayIoU(), direct.RayIoU());
  EXPECT_GT(direct.RayIoU(), 0.0);
  EXPECT_LT(direct.RayIoU(), 1.0);
}

TEST(OpenLoopTables, WholeSampleFailureIsCountedUnderEveryMetric) {
  const SampleGroundTruth gt = FixedGroundTruth();
  const SampleScore s = ScoreSample(gt, SamplePrediction{}, SkipReason{"image unreadable", "a.jpg: cannot be decoded"}, Baselines{});
  EXPECT_EQ(s.skipped.size(), 4u);  // no copy-paste row
  OpenLoopTables t("m", Baselines{});
  t.Add(s);
  const auto j = t.ToJson();
  for (const char* m : {"occupancy", "rayiou", "forecast", "planning"}) {
    EXPECT_EQ(j["skipped"][m]["image unreadable"], 1) << m;
    EXPECT_EQ(j["scored"][m], 0) << m;
  }
  EXPECT_FALSE(j["scored"].contains("forecast_copy_paste"));
}

// ---- the prediction folder format ----

TEST(OpenLoopDump, RoundTripAndMalformedFilesAreNamed) {
  const std::string dir = ::testing::TempDir() + "/openloop_dump_unit";
  std::filesystem::remove_all(dir);
  SamplePrediction p;
  p.occupancy[0] = FixedLabels().semantics;
  p.occupancy[2] = std::vector<uint8_t>(kN, 11);
  Trajectory t;
  for (int k = 0; k < 6; ++k) t.p_E[k] = Vec2(0.1 + k / 3.0, -k * 1e-7);
  p.trajectory = t;
  WriteDumpedPrediction(dir, "tok", p);
  const SamplePrediction r = ReadDumpedPrediction(dir, "tok");
  ASSERT_TRUE(r.occupancy[0] && r.occupancy[2] && r.trajectory);
  EXPECT_EQ(*r.occupancy[0], *p.occupancy[0]);
  EXPECT_FALSE(r.occupancy[1]);
  EXPECT_EQ(r.occupancy_missing[1].category, "occ.npz has no forecast");
  for (int k = 0; k < 6; ++k) EXPECT_EQ(r.trajectory->p_E[k], t.p_E[k]);  // bit-exact

  // Missing folder: both files named.
  const SamplePrediction none = ReadDumpedPrediction(dir, "other");
  EXPECT_EQ(none.occupancy_missing[0].category, "occ.npz missing");
  EXPECT_NE(none.occupancy_missing[0].message.find(dir + "/other/occ.npz"), std::string::npos);
  EXPECT_EQ(none.trajectory_missing.category, "traj.json missing");
  // Wrong shape, bad labels, broken JSON, five waypoints.
  MakeDirs(dir + "/bad");
  WriteNpz(dir + "/bad/occ.npz", {{"semantics", NpyArray::From<uint8_t>({200, 200, 8}, std::vector<uint8_t>(320000, 17))},
                                   {"semantics_1s", NpyArray::From<uint8_t>({200, 200, 16}, std::vector<uint8_t>(kN, 18))}});
  WriteFileAtomic(dir + "/bad/traj.json", "{\"trajectory\": [[1, 2], [3, 4], [5, 6], [7, 8], [9, 10]]}");
  const SamplePrediction bad = ReadDumpedPrediction(dir, "bad");
  EXPECT_FALSE(bad.occupancy[0]);
  EXPECT_EQ(bad.occupancy_missing[0].category, "occ.npz malformed");
  EXPECT_NE(bad.occupancy_missing[0].message.find("semantics"), std::string::npos) << bad.occupancy_missing[0].message;
  EXPECT_NE(bad.occupancy_missing[0].message.find("(200, 200, 8)"), std::string::npos) << bad.occupancy_missing[0].message;
  EXPECT_NE(bad.occupancy_missing[1].message.find("label 18"), std::string::npos) << bad.occupancy_missing[1].message;
  EXPECT_EQ(bad.trajectory_missing.category, "traj.json malformed");
  EXPECT_NE(bad.trajectory_missing.message.find("6 waypoints"), std::string::npos) << bad.trajectory_missing.message;
  WriteFileAtomic(dir + "/bad/traj.json", "[[1, 2], [3");
  EXPECT_EQ(ReadDumpedPrediction(dir, "bad").trajectory_missing.category, "traj.json malformed");
  WriteFileAtomic(dir + "/bad/occ.npz", "not a zip");
  EXPECT_EQ(ReadDumpedPrediction(dir, "bad").occupancy_missing[0].category, "occ.npz malformed");
}

}  // namespace
}  // namespace occloop::openloop
