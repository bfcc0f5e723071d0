// NuScenesSampleSource on a small `occloop gen` export (smoke suite, 3 s per
// episode, 176x64): shapes, order, poses, trajectories, labels, options,
// skipped samples and input errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/camera_rig.h"
#include "core/error.h"
#include "core/io.h"
#include "datasets/nuscenes.h"
#include "datasets/sample_source.h"
#include "tests/test_util.h"
#include "tests/train/gen_tree.h"

namespace occloop {
namespace {

Isometry3 PoseOf(const NuEgoPose& p) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = RotationFromWxyz(p.rotation);
  X.translation() = Vec3(p.translation[0], p.translation[1], p.translation[2]);
  return X;
}

class SampleSourceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tree_ = new testing::GenTree(testing::SmokeTree()); }
  static testing::GenTree* tree_;
};
testing::GenTree* SampleSourceTest::tree_ = nullptr;

TEST_F(SampleSourceTest, OneSamplePerKeyframeInSceneThenTimeOrder) {
  const NuScenesSampleSource src(tree_->dir, NuScenesSampleOptions{});
  EXPECT_EQ(src.version(), "v1.0-smoke");
  const NuScenesTables t = ReadNuScenes(tree_->dir, tree_->version);
  const NuScenesIndex idx(t);
  ASSERT_EQ(t.scene.size(), 3u);
  std::vector<std::string> want;
  for (const NuScene& s : t.scene)
    for (const NuSample* smp : idx.SceneSamples(s.token)) want.push_back(smp->token);
  ASSERT_EQ(src.size(), want.size());
  EXPECT_EQ(src.num_skipped(), 0);
  EXPECT_EQ(want.size(), 21u);  // 3 scenes x keyframes at 0, 0.5, ..., 3 s
  for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(src.Get(i).token, want[i]) << i;
}

TEST_F(SampleSourceTest, ShapesPosesTrajectoryAndLabels) {
  const NuScenesTables t = ReadNuScenes(tree_->dir, tree_->version);
  const NuScenesIndex idx(t);
  const NuScenesSampleSource src(tree_->dir, NuScenesSampleOptions{});
  const auto samples = idx.SceneSamples(t.scene[0].token);
  ASSERT_EQ(samples.size(), 7u);
  auto pose = [&](int k) { return PoseOf(idx.ego_pose(idx.KeyframeData(samples[k]->token).at("CAM_FRONT")->ego_pose_token)); };

  // Keyframe 1 of scene 0: one history frame, 5 future frames.
  const model::TrainingSample s = src.Get(1);
  const CameraRig rig = NuScenesRig().Scaled(176, 64);
  ASSERT_EQ(s.rig.cameras.size(), 6u);
  for (size_t c = 0; c < 6; ++c) {
    EXPECT_EQ(s.rig.cameras[c].name, rig.cameras[c].name);
    EXPECT_NEAR(s.rig.cameras[c].intrinsics.fx, rig.cameras[c].intrinsics.fx, 1e-9);
    EXPECT_NEAR(s.rig.cameras[c].intrinsics.cy, rig.cameras[c].intrinsics.cy, 1e-9);
    EXPECT_TRUE(s.rig.cameras[c].X_EC.isApprox(rig.cameras[c].X_EC, 1e-9));
  }
  ASSERT_EQ(s.current.views.size(), 6u);
  for (const model::LabeledView& v : s.current.views) {
    EXPECT_EQ(v.image.width, 176);
    EXPECT_EQ(v.image.height, 64);
    EXPECT_TRUE(v.image.ShapeOk());
    ASSERT_EQ(v.depth_m.size(), 176u * 64u);
    ASSERT_EQ(v.semantic.size(), 176u * 64u);
    // Sky (nothing hit) has no depth and no semantic label; everything else has both.
    for (size_t p = 0; p < v.depth_m.size(); ++p) {
      ASSERT_EQ(v.semantic[p] == 255, v.depth_m[p] == 0.0f) << p;
      ASSERT_TRUE(v.semantic[p] == 255 || v.semantic[p] < kNumOccupiedClasses) << int(v.semantic[p]);
    }
  }
  EXPECT_TRUE(s.current.X_WE.isApprox(pose(1), 1e-12));
  ASSERT_EQ(s.history.size(), 1u);
  EXPECT_TRUE(s.history[0].X_WE.isApprox(pose(0), 1e-12));
  ASSERT_EQ(s.future.size(), 5u);
  for (int f = 0; f < 5; ++f) EXPECT_TRUE(s.future[f].X_WE.isApprox(pose(2 + f), 1e-12)) << f;

  // The GT trajectory is the future ego positions in the ego frame at t.
  ASSERT_EQ(s.num_future_waypoints, 5);
  for (int k = 0; k < 5; ++k) {
    const Vec3 p = (pose(1).inverse() * pose(2 + k)).translation();
    EXPECT_NEAR(s.future_trajectory.p_E[k].x(), p.x(), 1e-9) << k;
    EXPECT_NEAR(s.future_trajectory.p_E[k].y(), p.y(), 1e-9) << k;
  }
  // The expert drives forward: waypoints ahead and increasing.
  EXPECT_GT(s.future_trajectory.p_E[4].x(), s.future_trajectory.p_E[0].x());
  // Ego state row 4 (t): backward difference of keyframes 0 -> 1 over 0.5 s.
  const Vec3 d01 = (pose(1).inverse() * pose(0)).translation();
  EXPECT_NEAR(s.ego_state[12], -d01.x() / 0.5, 1e-4);
  EXPECT_EQ(s.command, model::RouteCommand::kStraight);  // no keyframe t+6 in this scene
  EXPECT_EQ(s.ego_state[18], 0.0f);
  EXPECT_EQ(s.ego_state[19], 1.0f);

  // Occupancy equals labels.npz, centred on the keyframe's pose.
  ASSERT_TRUE(s.current.has_occupancy);
  const Occ3dLabelArrays a =
      ReadOcc3dLabels(tree_->dir + "/gts/" + t.scene[0].name + "/" + samples[1]->token + "/labels.npz");
  EXPECT_EQ(s.current.occupancy.labels, a.semantics);
  EXPECT_EQ(s.current.camera_mask, a.mask_camera);
  EXPECT_NEAR(s.current.occupancy.X_WE.x, pose(1).translation().x(), 1e-9);
  const Occ3dLabelArrays a3 =
      ReadOcc3dLabels(tree_->dir + "/gts/" + t.scene[0].name + "/" + samples[3]->token + "/labels.npz");
  EXPECT_EQ(s.future[1].occupancy.labels, a3.semantics);
  EXPECT_NEAR(s.future[1].occupancy.t_s, 1.0, 1e-9);

  // Scene start: no history; the last keyframe: no future.
  EXPECT_TRUE(src.Get(0).history.empty());
  const model::TrainingSample last = src.Get(6);
  EXPECT_TRUE(last.future.empty());
  EXPECT_EQ(last.num_future_waypoints, 0);
  EXPECT_EQ(src.Get(7).token, idx.SceneSamples(t.scene[1].token)[0]->token);
}

TEST_F(SampleSourceTest, ResizesImagesAndLabelsAndSelectsWhatToLoad) {
  const NuScenesSampleSource full(tree_->dir, NuScenesSampleOptions{});
  NuScenesSampleOptions o;
  o.image_width = 88;
  o.image_height = 32;
  o.history_frames = 0;
  o.future_frames = 2;
  o.occupancy = false;
  const NuScenesSampleSource half(tree_->dir, o);
  const model::TrainingSample a = full.Get(3), b = half.Get(3);
  EXPECT_TRUE(b.history.empty());
  EXPECT_EQ(b.future.size(), 2u);
  EXPECT_FALSE(b.current.has_occupancy);
  EXPECT_FALSE(b.future[0].has_occupancy);
  EXPECT_NEAR(b.rig.cameras[0].intrinsics.fx, 0.5 * a.rig.cameras[0].intrinsics.fx, 1e-9);
  EXPECT_EQ(b.rig.cameras[0].intrinsics.width, 88);
  for (size_t c = 0; c < 6; ++c) {
    const auto& va = a.current.views[c];
    const auto& vb = b.current.views[c];
    ASSERT_EQ(vb.image.width, 88);
    ASSERT_EQ(vb.semantic.size(), 88u * 32u);
    // Nearest neighbour: pixel (r, c) of the half-size labels is (2r, 2c).
    for (int r = 0; r < 32; ++r) {
      for (int x = 0; x < 88; ++x) {
        ASSERT_EQ(vb.semantic[r * 88 + x], va.semantic[2 * r * 176 + 2 * x]);
        ASSERT_EQ(vb.depth_m[r * 88 + x], va.depth_m[2 * r * 176 + 2 * x]);
      }
    }
  }
  // Fine-tuning data: images, 3D labels, no 2D labels, no future images.
  NuScenesSampleOptions f;
  f.labels_2d = false;
  const model::TrainingSample c = NuScenesSampleSource(tree_->dir, f).Get(3);
  EXPECT_TRUE(c.current.views[0].depth_m.empty());
  EXPECT_TRUE(c.current.views[0].image.ShapeOk());
  ASSERT_FALSE(c.future.empty());
  EXPECT_TRUE(c.future[0].views.empty());
  EXPECT_TRUE(c.future[0].has_occupancy);
}

TEST_F(SampleSourceTest, ScenesAndSplitLimitTheScenes) {
  NuScenesSampleOptions o;
  o.max_scenes = 1;
  const NuScenesSampleSource one(tree_->dir, o);
  EXPECT_EQ(one.num_scenes(), 1u);
  EXPECT_EQ(one.size(), 7u);
  const NuScenesTables t = ReadNuScenes(tree_->dir, tree_->version);
  const std::string split = ::testing::TempDir() + "/occloop_split.txt";
  WriteFileAtomic(split, "# validation\n\n  " + t.scene[2].name + "  \n");
  NuScenesSampleOptions s;
  s.scenes = ReadSceneList(split);
  const NuScenesSampleSource last(tree_->dir, s);
  ASSERT_EQ(last.num_scenes(), 1u);
  EXPECT_EQ(last.scene_name(0), t.scene[2].name);
  EXPECT_EQ(last.Get(0).token, t.scene[2].first_sample_token);

  s.scenes = {"no_such_scene"};
  try {
    NuScenesSampleSource bad(tree_->dir, s);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_scene"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("scene.json"), std::string::npos) << e.what();
  }
  WriteFileAtomic(split, "a\nb\na\n");
  EXPECT_THROW(ReadSceneList(split), InputError);
}

TEST_F(SampleSourceTest, MissingLabelsAreSkippedAndCountedCorruptFilesNamed) {
  const std::string copy = ::testing::TempDir() + "/occloop_sample_source_copy";
  std::filesystem::remove_all(copy);
  std::filesystem::copy(tree_->dir, copy, std::filesystem::copy_options::recursive);
  const NuScenesTables t = ReadNuScenes(copy, tree_->version);
  const NuScenesIndex idx(t);
  const auto samples = idx.SceneSamples(t.scene[0].token);
  std::filesystem::remove(copy + "/gts/" + t.scene[0].name + "/" + samples[2]->token + "/labels.npz");
  {
    testing::ExpectWarnings expected;
    const NuScenesSampleSource src(copy, NuScenesSampleOptions{});
    EXPECT_EQ(src.size(), 20u);
    EXPECT_EQ(src.num_skipped(), 1);
    EXPECT_EQ(src.skipped().at("labels.npz missing"), 1);
    // Sample 1's future stops before the keyframe without labels.
    EXPECT_TRUE(src.Get(1).future.empty());
    EXPECT_EQ(src.Get(1).num_future_waypoints, 5);
    EXPECT_EQ(src.Get(2).token, samples[3]->token);
  }
  // Pre-training needs no 3D labels: nothing skipped.
  NuScenesSampleOptions pre;
  pre.occupancy = false;
  EXPECT_EQ(NuScenesSampleSource(copy, pre).size(), 21u);

  // A corrupt semantic PNG: Get names the file.
  const std::string stem = std::filesystem::path(idx.KeyframeData(samples[0]->token).at("CAM_BACK")->filename).stem();
  const std::string sem = copy + "/semantic/CAM_BACK/" + stem + ".png";
  WriteFileAtomic(sem, "not a png");
  const NuScenesSampleSource src(copy, pre);
  try {
    src.Get(0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(sem), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(copy);
}

TEST_F(SampleSourceTest, BadFoldersAreInputErrors) {
  EXPECT_THROW(NuScenesSampleSource("/nonexistent/occloop", NuScenesSampleOptions{}), InputError);
  const std::string empty = ::testing::TempDir() + "/occloop_empty_tree";
  MakeDirs(empty);
  try {
    NuScenesSampleSource src(empty, NuScenesSampleOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v1.0-"), std::string::npos) << e.what();
  }
  NuScenesSampleOptions o;
  o.future_frames = 7;
  EXPECT_THROW(NuScenesSampleSource(tree_->dir, o), InputError);
}

}  // namespace
}  // namespace occloop
