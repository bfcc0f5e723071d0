#include "datasets/sample_source.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "core/camera_rig.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "datasets/nuscenes.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

// "samples/CAM_X/<stem>.jpg" -> "<folder>/CAM_X/<stem>.png"; "" when the
// filename is not under samples/.
std::string LabelPath(const std::string& filename, const std::string& folder) {
  const std::string prefix = "samples/";
  if (filename.compare(0, prefix.size(), prefix) != 0) return "";
  fs::path p(filename.substr(prefix.size()));
  p.replace_extension(".png");
  return folder + "/" + p.string();
}

cv::Mat ReadImage(const std::string& path, int flags, int want_type, const char* field, int width, int height) {
  const cv::Mat m = cv::imread(path, flags);
  if (m.empty()) throw InputError(path, field, "missing or cannot be decoded");
  if (m.type() != want_type) {
    throw InputError(path, field, std::string("expected ") + (want_type == CV_16UC1 ? "a 16-bit one-channel PNG"
                                                                                     : "an 8-bit one-channel PNG"));
  }
  if (m.cols != width || m.rows != height) {
    throw InputError(path, field, "decoded " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                      ", sample_data width/height say " + std::to_string(width) + "x" +
                                      std::to_string(height));
  }
  return m;
}

model::EgoMotionSample MotionBetween(int64_t ta_us, const Isometry3& X_WA, int64_t tb_us, const Isometry3& X_WB,
                                     bool in_b) {
  const Pose2 X_AB = Pose2::FromIsometry3(X_WA.inverse() * X_WB);
  const double dt = std::max(1e-3, (tb_us - ta_us) * 1e-6);
  Vec2 d = X_AB.translation();
  if (in_b) d = Pose2(0, 0, X_AB.yaw).Inverse().Rotate(d);
  return model::EgoMotionSample{d.x() / dt, d.y() / dt, WrapAngle(X_AB.yaw) / dt};
}

/// @throws InputError for an option out of range.
void CheckOptions(const std::string& dataroot, const NuScenesSampleOptions& options) {
  if (options.future_frames < 0 || options.future_frames > kHorizonWaypoints) {
    throw InputError(dataroot, "future_frames", "must be 0.." + std::to_string(kHorizonWaypoints) + ", got " +
                                                    std::to_string(options.future_frames));
  }
  if (options.history_frames < 0) {
    throw InputError(dataroot, "history_frames", "must be >= 0, got " + std::to_string(options.history_frames));
  }
  if ((options.image_width > 0) != (options.image_height > 0) || options.image_width < 0 || options.image_height < 0) {
    throw InputError(dataroot, "image size", "width and height must both be positive or both 0, got " +
                                                 std::to_string(options.image_width) + "x" +
                                                 std::to_string(options.image_height));
  }
}

/// The tree's only v1.0-* table folder. @throws InputError for none or several.
std::string OnlyTableFolder(const std::string& dataroot) {
  std::error_code ec;
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dataroot, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.compare(0, 5, "v1.0-") == 0) found.push_back(n);
  }
  std::sort(found.begin(), found.end());
  if (found.size() != 1) {
    throw InputError(dataroot, "version", found.empty() ? std::string("no v1.0-* table folder (not an occloop gen tree?)")
                                                        : "several table folders (" + found.front() + ", " +
                                                              found[1] + ", ...); name one");
  }
  return found.front();
}

/// @throws InputError naming scene_file for a listed scene the tables lack.
void CheckListedScenes(const NuScenesTables& t, const std::vector<std::string>& scenes, const std::string& scene_file) {
  std::set<std::string> have;
  for (const NuScene& s : t.scene) have.insert(s.name);
  for (const std::string& name : scenes) {
    if (!have.count(name)) throw InputError(scene_file, "name", "the split's scene '" + name + "' is not in the tree");
  }
}

/// A camera of the rig from its keyframe sample_data `d` and calibration `cs`
/// (intrinsics at d's width x height, X_EC). @throws InputError naming
/// calib_file when cs has no 3x3 matrix or d no positive size.
CameraSpec RigCamera(const std::string& name, const NuCalibratedSensor& cs, const NuSampleData& d,
                     const std::string& calib_file) {
  std::optional<CameraSpec> cam = CameraFromCalibration(cs, d, name);
  if (!cam) {
    throw InputError(calib_file, "camera_intrinsic",
                     "calibrated_sensor " + cs.token + " of " + name + " (sample_data " + d.token +
                         ") needs a 3x3 matrix and a positive width and height");
  }
  return *cam;
}

/// One warning summarising the skipped keyframes per reason, with the first
/// message of each.
void WarnSkipped(const std::string& dataroot, const std::map<std::string, int>& skipped, int num_skipped,
                 const std::map<std::string, std::string>& first_missing) {
  if (skipped.empty()) return;
  std::string what;
  for (const auto& [reason, n] : skipped) {
    what += (what.empty() ? "" : "; ") + std::to_string(n) + " " + reason + " (first: " + first_missing.at(reason) + ")";
  }
  Log().warn("{}: skipped {} keyframes: {}", dataroot, num_skipped, what);
}

}  // namespace


NuScenesSampleSource::NuScenesSampleSource(const std::string& dataroot, const NuScenesSampleOptions& options)
    : dataroot_(dataroot), version_(options.version), options_(options) {
  CheckOptions(dataroot, options);
  std::error_code ec;
  if (!fs::is_directory(dataroot, ec)) throw InputError(dataroot, "data", "no such folder");
  if (version_.empty()) version_ = OnlyTableFolder(dataroot);
  const NuScenesTables t = ReadNuScenes(dataroot, version_);
  const NuScenesIndex index(t);
  CheckListedScenes(t, options.scenes, dataroot + "/" + version_ + "/scene.json");
  const std::set<std::string> wanted(options.scenes.begin(), options.scenes.end());
  const CameraRig ref_rig = NuScenesRig();
  std::map<std::string, std::string> first_missing;
  for (const NuScene& s : t.scene) {
    if (!wanted.empty() && !wanted.count(s.name)) continue;
    if (options.max_scenes >= 0 && static_cast<int>(scenes_.size()) >= options.max_scenes) break;
    Scene sc = ReadScene(index, s, ref_rig, &first_missing);
    for (size_t k = 0; k < sc.keyframes.size(); ++k) {
      if (Usable(sc.keyframes[k])) samples_.push_back({scenes_.size(), static_cast<int>(k)});
    }
    scenes_.push_back(std::move(sc));
  }
  WarnSkipped(dataroot, skipped_, num_skipped(), first_missing);
}

NuScenesSampleSource::Scene NuScenesSampleSource::ReadScene(const NuScenesIndex& index, const NuScene& scene,
                                                            const CameraRig& ref_rig,
                                                            std::map<std::string, std::string>* first_missing) {
  Scene sc;
  sc.name = scene.name;
  bool have_rig = false;
  for (const NuSample* smp : index.SceneSamples(scene.token)) {
    CameraRig rig;
    Skip skip;
    Keyframe kf = ReadKeyframe(index, scene.name, *smp, ref_rig, &rig, &skip);
    if (!skip.reason.empty()) {
      ++skipped_[skip.reason];
      first_missing->emplace(skip.reason, skip.message);
    }
    if (!have_rig && kf.views_ok) {
      sc.rig = rig;
      have_rig = true;
    }
    sc.keyframes.push_back(std::move(kf));
  }
  return sc;
}

NuScenesSampleSource::Keyframe NuScenesSampleSource::ReadKeyframe(const NuScenesIndex& index, const std::string& scene_name,
                                                                  const NuSample& smp, const CameraRig& ref_rig,
                                                                  CameraRig* rig, Skip* skip) const {
  Keyframe kf;
  kf.token = smp.token;
  kf.timestamp_us = smp.timestamp;
  kf.labels_path = dataroot_ + "/gts/" + scene_name + "/" + smp.token + "/labels.npz";
  const auto data = index.KeyframeData(smp.token);
  const NuSampleData* ref = index.ReferenceData(smp.token);
  if (ref) {
    const NuEgoPose& ep = index.ego_pose(ref->ego_pose_token);
    kf.X_WE = PoseFromTable(ep.translation, ep.rotation);
  } else {
    *skip = {"camera missing", "sample " + smp.token + " has no keyframe sample_data"};
  }
  auto lidar = data.find("LIDAR_TOP");
  kf.X_EL = lidar != data.end()
                ? PoseFromTable(index.calibrated_sensor(lidar->second->calibrated_sensor_token).translation,
                             index.calibrated_sensor(lidar->second->calibrated_sensor_token).rotation)
                : LidarTopInEgo();
  for (const CameraSpec& rc : ref_rig.cameras) {
    if (!skip->reason.empty()) break;
    auto it = data.find(rc.name);
    if (it == data.end()) {
      *skip = {"camera missing", "sample " + smp.token + ": no keyframe sample_data for " + rc.name};
      break;
    }
    const NuSampleData& d = *it->second;
    rig->cameras.push_back(RigCamera(rc.name, index.calibrated_sensor(d.calibrated_sensor_token), d,
                                                 dataroot_ + "/" + version_ + "/calibrated_sensor.json"));
    CameraFile f;
    f.name = rc.name;
    f.image = dataroot_ + "/" + d.filename;
    const std::string depth = LabelPath(d.filename, "depth"), sem = LabelPath(d.filename, "semantic");
    f.depth = depth.empty() ? "" : dataroot_ + "/" + depth;
    f.semantic = sem.empty() ? "" : dataroot_ + "/" + sem;
    f.width = d.width;
    f.height = d.height;
    if (!FileExists(f.image)) {
      *skip = {"image missing", f.image + " (sample_data " + d.token + ".filename): missing"};
    } else if (options_.labels_2d && (f.depth.empty() || !FileExists(f.depth) || !FileExists(f.semantic))) {
      *skip = {"2D labels missing", (f.depth.empty() ? d.filename : f.depth) + ": no depth/semantic label PNG"};
    }
    kf.cameras.push_back(std::move(f));
  }
  if (skip->reason.empty()) kf.views_ok = true;
  else kf.cameras.clear();
  kf.labels_ok = !options_.occupancy || FileExists(kf.labels_path);
  if (skip->reason.empty() && !kf.labels_ok) *skip = {"labels.npz missing", kf.labels_path + ": missing"};
  return kf;
}

int NuScenesSampleSource::num_skipped() const {
  int n = 0;
  for (const auto& [reason, c] : skipped_) n += c;
  return n;
}

const std::string& NuScenesSampleSource::scene_name(size_t index) const { return scenes_[samples_.at(index).scene].name; }

bool NuScenesSampleSource::Usable(const Keyframe& kf) const { return kf.views_ok && kf.labels_ok; }

model::TrainingFrame NuScenesSampleSource::LoadFrame(const Keyframe& kf, const Keyframe& ref, bool views, bool labels_2d,
                                                    bool occupancy) const {
  model::TrainingFrame frame;
  frame.X_WE = kf.X_WE;
  if (views) {
    for (const CameraFile& f : kf.cameras) {
      const int W = options_.image_width > 0 ? options_.image_width : f.width;
      const int H = options_.image_height > 0 ? options_.image_height : f.height;
      model::LabeledView v;
      cv::Mat bgr = cv::imread(f.image, cv::IMREAD_COLOR);
      if (bgr.empty()) throw InputError(f.image, "filename", "missing or cannot be decoded");
      if (bgr.cols != f.width || bgr.rows != f.height) {
        throw InputError(f.image, "width/height", "decoded " + std::to_string(bgr.cols) + "x" +
                                                      std::to_string(bgr.rows) + ", sample_data says " +
                                                      std::to_string(f.width) + "x" + std::to_string(f.height));
      }
      if (bgr.cols != W || bgr.rows != H) cv::resize(bgr, bgr, cv::Size(W, H), 0, 0, cv::INTER_AREA);
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      v.image.width = W;
      v.image.height = H;
      v.image.data.resize(static_cast<size_t>(W) * H * 3);
      for (int r = 0; r < H; ++r) {
        std::copy(rgb.ptr<uint8_t>(r), rgb.ptr<uint8_t>(r) + W * 3, v.image.data.data() + static_cast<size_t>(r) * W * 3);
      }
      if (labels_2d) {
        cv::Mat depth = ReadImage(f.depth, cv::IMREAD_UNCHANGED, CV_16UC1, "depth", f.width, f.height);
        cv::Mat sem = ReadImage(f.semantic, cv::IMREAD_UNCHANGED, CV_8UC1, "semantic", f.width, f.height);
        for (int r = 0; r < sem.rows; ++r) {
          for (int c = 0; c < sem.cols; ++c) {
            const uint8_t l = sem.at<uint8_t>(r, c);
            if (l > kFreeLabel) {
              throw InputError(f.semantic, "semantic", "class id " + std::to_string(l) + " at row " +
                                                           std::to_string(r) + ", column " + std::to_string(c) +
                                                           " (expected 0..17)");
            }
          }
        }
        if (depth.cols != W || depth.rows != H) {
          cv::resize(depth, depth, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
          cv::resize(sem, sem, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
        }
        v.depth_m.resize(static_cast<size_t>(W) * H);
        v.semantic.resize(v.depth_m.size());
        for (int r = 0; r < H; ++r) {
          for (int c = 0; c < W; ++c) {
            const size_t p = static_cast<size_t>(r) * W + c;
            v.depth_m[p] = static_cast<float>(depth.at<uint16_t>(r, c) * 1e-3);
            const uint8_t l = sem.at<uint8_t>(r, c);
            v.semantic[p] = l == kFreeLabel ? 255 : l;
          }
        }
      }
      frame.views.push_back(std::move(v));
    }
  }
  if (occupancy) {
    Occ3dLabelArrays a = ReadOcc3dLabels(kf.labels_path);
    frame.has_occupancy = true;
    frame.occupancy.labels = std::move(a.semantics);
    frame.occupancy.X_WE = Pose2::FromIsometry3(kf.X_WE);
    frame.occupancy.t_s = (kf.timestamp_us - ref.timestamp_us) * 1e-6;
    frame.camera_mask = std::move(a.mask_camera);
  }
  return frame;
}

model::TrainingSample NuScenesSampleSource::Get(size_t index) const {
  const Ref& ref = samples_.at(index);
  const Scene& sc = scenes_[ref.scene];
  const auto& kfs = sc.keyframes;
  const int k0 = ref.keyframe;
  const Keyframe& cur = kfs[k0];
  model::TrainingSample s;
  s.token = cur.token;
  s.rig = options_.image_width > 0 ? sc.rig.Scaled(options_.image_width, options_.image_height) : sc.rig;
  s.current = LoadFrame(cur, cur, true, options_.labels_2d, options_.occupancy);
  for (int h = 1; h <= options_.history_frames && k0 - h >= 0; ++h) {
    const Keyframe& kf = kfs[k0 - h];
    if (!kf.views_ok) break;
    s.history.push_back(LoadFrame(kf, cur, true, options_.labels_2d, false));
  }
  for (int f = 1; f <= options_.future_frames && k0 + f < static_cast<int>(kfs.size()); ++f) {
    const Keyframe& kf = kfs[k0 + f];
    if (!Usable(kf)) break;
    s.future.push_back(LoadFrame(kf, cur, options_.labels_2d, options_.labels_2d, options_.occupancy));
  }
  // Expert trajectory from the poses (every pose exists, whatever the files).
  const Isometry3 X_EW = cur.X_WE.inverse();
  for (int k = 1; k <= kHorizonWaypoints && k0 + k < static_cast<int>(kfs.size()); ++k) {
    const Vec3 p = (X_EW * kfs[k0 + k].X_WE).translation();
    s.future_trajectory.p_E[k - 1] = Vec2(p.x(), p.y());
    s.num_future_waypoints = k;
  }
  // Route command (ST-P3) and ego state.
  s.command = model::RouteCommand::kStraight;
  if (k0 + kHorizonWaypoints < static_cast<int>(kfs.size())) {
    const Keyframe& end = kfs[k0 + kHorizonWaypoints];
    const Vec3 d = X_EW * end.X_WE * end.X_EL.translation() - cur.X_EL.translation();
    s.command = model::CommandFromLateralOffset(d.y());
  }
  std::vector<model::EgoMotionSample> motion;
  const int n = static_cast<int>(kfs.size());
  for (int k = k0 - 4; k <= k0; ++k) {
    if (k < 0) continue;
    if (k > 0) motion.push_back(MotionBetween(kfs[k - 1].timestamp_us, kfs[k - 1].X_WE, kfs[k].timestamp_us, kfs[k].X_WE, true));
    else if (k + 1 < n) motion.push_back(MotionBetween(kfs[k].timestamp_us, kfs[k].X_WE, kfs[k + 1].timestamp_us, kfs[k + 1].X_WE, false));
    else motion.push_back({});
  }
  s.ego_state = model::MakeEgoState(motion, s.command);
  return s;
}

}  // namespace occloop
