#include "openloop/dataset.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/camera_rig.h"
#include "core/io.h"
#include "core/log.h"
#include "core/time_base.h"
#include "metrics/ray_iou.h"

namespace occloop::openloop {

namespace {

bool StartsWith(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

/// Planar pose of an SE(3) pose (yaw of the rotated x axis).
Pose2 Planar(const Isometry3& X) { return Pose2::FromIsometry3(X); }

}  // namespace

Occ3dClass Occ3dClassOfCategory(const std::string& c) {
  if (c == "vehicle.car" || StartsWith(c, "vehicle.emergency.")) return Occ3dClass::kCar;
  if (StartsWith(c, "vehicle.bus")) return Occ3dClass::kBus;
  if (c == "vehicle.truck") return Occ3dClass::kTruck;
  if (c == "vehicle.construction") return Occ3dClass::kConstructionVehicle;
  if (c == "vehicle.trailer") return Occ3dClass::kTrailer;
  if (c == "vehicle.motorcycle") return Occ3dClass::kMotorcycle;
  if (c == "vehicle.bicycle") return Occ3dClass::kBicycle;
  if (StartsWith(c, "human.pedestrian")) return Occ3dClass::kPedestrian;
  if (c == "movable_object.barrier") return Occ3dClass::kBarrier;
  if (c == "movable_object.trafficcone") return Occ3dClass::kTrafficCone;
  return Occ3dClass::kOthers;
}

OpenLoopDataset::OpenLoopDataset(const std::string& dataroot, const std::string& version, const std::string& occ_dir,
                                 const std::vector<std::string>& scenes)
    : dataroot_(dataroot), occ_dir_(occ_dir) {
  tables_ = std::make_unique<NuScenesTables>(ReadNuScenes(dataroot, version));
  index_ = std::make_unique<NuScenesIndex>(*tables_);
  const NuScenesTables& t = *tables_;
  for (size_t r = 0; r < t.sample_annotation.size(); ++r) annotation_row_.emplace(t.sample_annotation[r].token, r);
  std::unordered_map<std::string, std::string> category_name;
  for (const NuCategory& c : t.category) category_name[c.token] = c.name;
  for (const NuInstance& in : t.instance) instance_class_[in.token] = Occ3dClassOfCategory(category_name[in.category_token]);

  std::set<std::string> wanted(scenes.begin(), scenes.end()), have;
  for (const NuScene& s : t.scene) {
    have.insert(s.name);
    if (!scenes.empty() && !wanted.count(s.name)) continue;
    Scene sc;
    sc.name = s.name;
    for (const NuSample* smp : index_->SceneSamples(s.token)) {
      Keyframe kf;
      kf.token = smp->token;
      kf.timestamp_us = smp->timestamp;
      const auto data = index_->KeyframeData(smp->token);
      const NuSampleData* ref = index_->ReferenceData(smp->token);
      if (ref) {
        const NuEgoPose& ep = index_->ego_pose(ref->ego_pose_token);
        kf.has_pose = true;
        kf.X_WE = PoseFromTable(ep.translation, ep.rotation);
      }
      auto lidar = data.find("LIDAR_TOP");
      if (lidar != data.end()) {
        const NuCalibratedSensor& cs = index_->calibrated_sensor(lidar->second->calibrated_sensor_token);
        kf.X_EL = PoseFromTable(cs.translation, cs.rotation);
      } else {
        kf.X_EL = LidarTopInEgo();
      }
      sc.keyframes.push_back(std::move(kf));
    }
    for (size_t k = 0; k < sc.keyframes.size(); ++k) samples_.push_back({scenes_.size(), static_cast<int>(k)});
    scenes_.push_back(std::move(sc));
  }
  for (const std::string& name : scenes) {
    if (!have.count(name)) missing_scenes_.push_back(name);
  }
  if (!missing_scenes_.empty()) {
    Log().warn("{} of {} split scenes are not in {}/{} (first: {}); evaluating the other {}", missing_scenes_.size(),
                scenes.size(), dataroot, version, missing_scenes_.front(), scenes_.size());
  }
  if (scenes_.empty()) {
    throw InputError(dataroot + "/" + version + "/scene.json", "name", "none of the split's scenes is in the tree");
  }
}

const std::string& OpenLoopDataset::token(size_t i) const {
  const SampleRef& r = samples_.at(i);
  return scenes_[r.scene].keyframes[r.keyframe].token;
}

const std::string& OpenLoopDataset::scene_name(size_t i) const { return scenes_[samples_.at(i).scene].name; }

const OpenLoopDataset::Keyframe* OpenLoopDataset::KeyframeAt(size_t i, int offset) const {
  const SampleRef& r = samples_.at(i);
  const int k = r.keyframe + offset;
  const auto& kfs = scenes_[r.scene].keyframes;
  if (k < 0 || k >= static_cast<int>(kfs.size())) return nullptr;
  return &kfs[k];
}

std::optional<Isometry3> OpenLoopDataset::KeyframePose(size_t i, int offset) const {
  const Keyframe* kf = KeyframeAt(i, offset);
  if (!kf || !kf->has_pose) return std::nullopt;
  return kf->X_WE;
}

std::string OpenLoopDataset::LabelsPath(size_t i, int offset) const {
  const Keyframe* kf = KeyframeAt(i, offset);
  return occ_dir_ + "/" + scene_name(i) + "/" + (kf ? kf->token : std::string("?")) + "/labels.npz";
}

SampleGroundTruth OpenLoopDataset::LoadGroundTruth(size_t i, std::optional<SkipReason>* fatal) const {
  SampleGroundTruth gt;
  gt.token = token(i);
  gt.scene_name = scene_name(i);
  const Keyframe* cur = KeyframeAt(i, 0);
  if (!cur->has_pose) {
    if (fatal) *fatal = SkipReason{"no keyframe sample_data", "sample " + gt.token + " has no keyframe sample_data (no ego pose)"};
    return gt;
  }
  // Labels at t, t+1 s, t+2 s, t+3 s.
  for (int h = 0; h < 4; ++h) {
    const int offset = 2 * h;
    if (!KeyframeAt(i, offset)) {
      gt.label_missing[h] = {"no future keyframe", "sample " + gt.token + " has no keyframe " + std::to_string(offset) + " ahead"};
      continue;
    }
    const std::string path = LabelsPath(i, offset);
    if (!FileExists(path)) {
      gt.label_missing[h] = {"labels.npz missing", path + ": missing"};
      continue;
    }
    try {
      gt.labels[h] = ReadOcc3dLabels(path);
    } catch (const InputError& e) {
      gt.label_missing[h] = {"labels.npz malformed", e.what()};
    }
  }
  // Future ego trajectory.
  const Isometry3 X_EW = cur->X_WE.inverse();
  gt.full_future = true;
  for (int k = 1; k <= kHorizonWaypoints; ++k) {
    const Keyframe* f = KeyframeAt(i, k);
    if (!f || !f->has_pose) {
      gt.full_future = false;
      break;
    }
    const Isometry3 X_EF = X_EW * f->X_WE;
    gt.trajectory.p_E[k - 1] = Vec2(X_EF.translation().x(), X_EF.translation().y());
  }
  if (const Keyframe* prev = KeyframeAt(i, -1); prev != nullptr && prev->has_pose) {
    const double dt = (cur->timestamp_us - prev->timestamp_us) * 1e-6;
    if (dt > 0) {
      const Vec3 d = (X_EW * prev->X_WE).translation();  // the previous pose in E_t: behind by v dt
      gt.v_E_mps = Vec2(-d.x() / dt, -d.y() / dt);
    }
  }
  // Agents: instances annotated at t, followed along their next links.
  std::array<std::string, kHorizonWaypoints + 1> kf_tokens;
  for (int k = 0; k <= kHorizonWaypoints; ++k) {
    const Keyframe* f = KeyframeAt(i, k);
    if (f) kf_tokens[k] = f->token;
  }
  const Pose2 X_EW2 = Planar(X_EW);
  const double ego_z = cur->X_WE.translation().z();
  for (const NuSampleAnnotation* a0 : index_->Annotations(gt.token)) {
    AgentTrack track;
    track.id = a0->instance_token;
    auto cls = instance_class_.find(a0->instance_token);
    track.cls = cls == instance_class_.end() ? Occ3dClass::kOthers : cls->second;
    // Each next link moves at least one keyframe ahead: 7 hops cover t..t+6.
    const NuSampleAnnotation* a = a0;
    for (int hop = 0; a && hop <= kHorizonWaypoints; ++hop) {
      const auto it = std::find(kf_tokens.begin(), kf_tokens.end(), a->sample_token);
      if (it == kf_tokens.end()) break;  // beyond t+6 (or another scene)
      Box b_W;
      b_W.center = Vec3(a->translation[0], a->translation[1], a->translation[2]);
      b_W.yaw = Planar(PoseFromTable(a->translation, a->rotation)).yaw;
      b_W.width = a->size[0];
      b_W.length = a->size[1];
      b_W.height = a->size[2];
      Box b_E = b_W.TransformedBy(X_EW2);
      b_E.center.z() = a->translation[2] - ego_z;
      track.box_E[it - kf_tokens.begin()] = b_E;
      if (a->next.empty()) break;
      auto nx = annotation_row_.find(a->next);
      a = nx == annotation_row_.end() ? nullptr : &tables_->sample_annotation[nx->second];
    }
    gt.agents.push_back(std::move(track));
  }
  // Ray origins: the scene's keyframe lidar origins in E.
  const SampleRef& r = samples_.at(i);
  std::vector<Vec3> origins;
  for (const Keyframe& f : scenes_[r.scene].keyframes) {
    if (!f.has_pose) continue;
    origins.push_back(X_EW * f.X_WE * f.X_EL.translation());
  }
  gt.ray_origins_E = SelectRayOrigins(origins);
  return gt;
}

std::vector<model::EgoMotionSample> OpenLoopDataset::EgoMotion(size_t i) const {
  std::vector<model::EgoMotionSample> out;
  auto motion_between = [](const Keyframe& a, const Keyframe& b, bool in_b) {
    // Planar motion from a to b over their timestamp difference, in b's frame
    // (backward difference) or a's (forward difference).
    const Pose2 X_AB = Planar(a.X_WE.inverse() * b.X_WE);
    const double dt = std::max(1e-3, (b.timestamp_us - a.timestamp_us) * 1e-6);
    Vec2 d = X_AB.translation();
    if (in_b) d = Pose2(0, 0, X_AB.yaw).Inverse().Rotate(d);
    return model::EgoMotionSample{d.x() / dt, d.y() / dt, WrapAngle(X_AB.yaw) / dt};
  };
  for (int k = -4; k <= 0; ++k) {
    const Keyframe* f = KeyframeAt(i, k);
    if (!f || !f->has_pose) continue;
    const Keyframe* prev = KeyframeAt(i, k - 1);
    const Keyframe* next = KeyframeAt(i, k + 1);
    if (prev && prev->has_pose) out.push_back(motion_between(*prev, *f, true));
    else if (next && next->has_pose) out.push_back(motion_between(*f, *next, false));
    else out.push_back({});
  }
  return out;
}

model::RouteCommand OpenLoopDataset::Command(size_t i) const {
  const Keyframe* cur = KeyframeAt(i, 0);
  const Keyframe* end = KeyframeAt(i, kHorizonWaypoints);
  if (!cur->has_pose || !end || !end->has_pose) return model::RouteCommand::kStraight;
  const Vec3 d = cur->X_WE.inverse() * end->X_WE * end->X_EL.translation() - cur->X_EL.translation();
  return model::CommandFromLateralOffset(d.y());
}

model::EgoStateVector OpenLoopDataset::EgoState(size_t i) const {
  std::vector<model::EgoMotionSample> motion = EgoMotion(i);
  if (motion.empty()) motion.push_back({});
  return model::MakeEgoState(motion, Command(i));
}

Status OpenLoopDataset::BuildObservation(size_t i, int history, model::Observation* obs, std::string* category) const {
  auto fail = [&](const std::string& cat, const std::string& msg) {
    if (category) *category = cat;
    return Status(StatusCode::kInvalidInput, msg);
  };
  obs->frames.clear();
  obs->rig.cameras.clear();
  const CameraRig ref_rig = NuScenesRig();
  // Rig from the current keyframe's calibration.
  const auto cur_data = index_->KeyframeData(token(i));
  for (const CameraSpec& ref_cam : ref_rig.cameras) {
    auto it = cur_data.find(ref_cam.name);
    if (it == cur_data.end()) {
      return fail("camera missing", "sample " + token(i) + ": no keyframe sample_data for " + ref_cam.name);
    }
    const NuSampleData& d = *it->second;
    const NuCalibratedSensor& cs = index_->calibrated_sensor(d.calibrated_sensor_token);
    std::optional<CameraSpec> cam = CameraFromCalibration(cs, d, ref_cam.name);
    if (!cam) {
      return fail("camera calibration", "calibrated_sensor " + cs.token + ".camera_intrinsic: expected a 3x3 matrix for " +
                                            ref_cam.name + " and sample_data " + d.token + " a positive width and height");
    }
    obs->rig.cameras.push_back(*cam);
  }
  // Frames: t, then t-1 .. t-history (the oldest available repeated).
  int last_available = 0;
  for (int h = 0; h <= history; ++h) {
    const Keyframe* f = KeyframeAt(i, -h);
    if (f && f->has_pose) last_available = -h;
    const Keyframe* use = KeyframeAt(i, last_available);
    model::ObservationFrame frame;
    frame.X_WE = use->X_WE;
    frame.t_s = (use->timestamp_us - KeyframeAt(i, 0)->timestamp_us) * 1e-6;
    if (h > 0 && last_available != -h) {  // repeat of an earlier-built frame
      frame.images = obs->frames.back().images;
      obs->frames.push_back(std::move(frame));
      continue;
    }
    const auto data = index_->KeyframeData(use->token);
    for (const CameraSpec& cam : obs->rig.cameras) {
      auto it = data.find(cam.name);
      if (it == data.end()) {
        return fail("camera missing", "sample " + use->token + ": no keyframe sample_data for " + cam.name);
      }
      const NuSampleData& d = *it->second;
      const std::string path = dataroot_ + "/" + d.filename;
      if (!FileExists(path)) {
        return fail("image unreadable", path + " (sample_data " + d.token + ".filename): missing");
      }
      std::string bytes;
      try {
        bytes = ReadFileToString(path);
      } catch (const InputError& e) {
        return fail("image unreadable", std::string(e.what()) + " (sample_data " + d.token + ".filename)");
      }
      const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data());
      const cv::Mat bgr = bytes.empty() ? cv::Mat() : cv::imdecode(raw, cv::IMREAD_COLOR);
      if (bgr.empty()) {
        return fail("image unreadable", path + " (sample_data " + d.token + ".filename): cannot be decoded as an image");
      }
      if (bgr.cols != d.width || bgr.rows != d.height) {
        return fail("image size", path + ": decoded " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                                      ", sample_data " + d.token + ".width/height say " + std::to_string(d.width) + "x" +
                                      std::to_string(d.height));
      }
      if (d.width != cam.intrinsics.width || d.height != cam.intrinsics.height) {
        return fail("image size", path + ": " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                                      " differs from the current keyframe's " + std::to_string(cam.intrinsics.width) +
                                      "x" + std::to_string(cam.intrinsics.height) + " for " + cam.name);
      }
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      model::RgbImage im;
      im.width = rgb.cols;
      im.height = rgb.rows;
      im.data.resize(static_cast<size_t>(im.width) * im.height * 3);
      for (int r = 0; r < rgb.rows; ++r) {
        std::copy(rgb.ptr<uint8_t>(r), rgb.ptr<uint8_t>(r) + im.width * 3, im.data.data() + static_cast<size_t>(r) * im.width * 3);
      }
      frame.images.push_back(std::move(im));
    }
    obs->frames.push_back(std::move(frame));
  }
  obs->command = Command(i);
  obs->ego_state = EgoState(i);
  return Status::Ok();
}

}  // namespace occloop::openloop
