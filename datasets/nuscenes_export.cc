#include "datasets/nuscenes_export.h"

#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "core/io.h"

namespace occloop {
namespace {

constexpr int64_t kExportEpoch_us = 1600000000000000;
constexpr int64_t kSceneSpacing_us = 1000000000;

std::string Tok(const std::string& key) { return NuToken(0, key); }

const std::vector<std::string>& AttributeNames() {
  static const std::vector<std::string> kNames = {"vehicle.moving", "vehicle.stopped", "vehicle.parked",
                                                  "pedestrian.moving", "pedestrian.standing", "cycle.with_rider"};
  return kNames;
}

// Categories, attributes, visibility levels and camera sensors.
void AddSharedRows(NuScenesTables* t) {
  std::set<std::string> cats;
  for (int c = 0; c < kNumOccupiedClasses; ++c) cats.insert(ExportCategoryName(static_cast<Occ3dClass>(c)));
  for (const std::string& c : cats) t->category.push_back({Tok("category:" + c), c, "occloop simulated " + c});
  for (const std::string& a : AttributeNames()) t->attribute.push_back({Tok("attribute:" + a), a, a});
  t->visibility = {{"1", "v0-40", "0-40% of the instance's voxels seen by a camera"},
                   {"2", "v40-60", "40-60%"}, {"3", "v60-80", "60-80%"}, {"4", "v80-100", "80-100%"}};
  for (const CameraSpec& c : NuScenesRig().cameras) t->sensor.push_back({Tok("sensor:" + c.name), c.name, "camera"});
}

std::array<double, 4> YawQuaternion(double yaw) { return QuaternionWxyz(RotZ(yaw)); }

const char* VisibilityToken(int visible_pct) {
  return visible_pct < 40 ? "1" : visible_pct < 60 ? "2" : visible_pct < 80 ? "3" : "4";
}

// "" for classes nuScenes gives no attribute.
std::string AttributeName(const ExportObject& o) {
  if (o.cls == Occ3dClass::kPedestrian) return std::abs(o.speed_mps) > 0.2 ? "pedestrian.moving" : "pedestrian.standing";
  if (o.cls == Occ3dClass::kBicycle || o.cls == Occ3dClass::kMotorcycle) return "cycle.with_rider";
  if (IsVehicleClass(o.cls)) return o.parked ? "vehicle.parked" : std::abs(o.speed_mps) > 0.2 ? "vehicle.moving" : "vehicle.stopped";
  return "";
}

template <class Row>
void AppendUnique(const std::vector<Row>& src, std::vector<Row>* dst) {
  std::set<std::string> seen;
  for (const Row& r : *dst) seen.insert(r.token);
  for (const Row& r : src) if (seen.insert(r.token).second) dst->push_back(r);
}

template <class Row>
void Append(const std::vector<Row>& src, std::vector<Row>* dst) {
  dst->insert(dst->end(), src.begin(), src.end());
}

void AppendMaps(const std::vector<NuMap>& src, std::vector<NuMap>* dst) {
  for (const NuMap& m : src) {
    bool seen = false;
    for (NuMap& have : *dst) {
      if (have.token != m.token) continue;
      have.log_tokens.insert(have.log_tokens.end(), m.log_tokens.begin(), m.log_tokens.end());
      seen = true;
    }
    if (!seen) dst->push_back(m);
  }
}

}  // namespace

int64_t ExportSceneStart_us(size_t scene_index) {
  return kExportEpoch_us + static_cast<int64_t>(scene_index) * kSceneSpacing_us;
}

const char* ExportCategoryName(Occ3dClass c) {
  switch (c) {
    case Occ3dClass::kCar: return "vehicle.car";
    case Occ3dClass::kTruck: return "vehicle.truck";
    case Occ3dClass::kBus: return "vehicle.bus.rigid";
    case Occ3dClass::kTrailer: return "vehicle.trailer";
    case Occ3dClass::kConstructionVehicle: return "vehicle.construction";
    case Occ3dClass::kMotorcycle: return "vehicle.motorcycle";
    case Occ3dClass::kBicycle: return "vehicle.bicycle";
    case Occ3dClass::kPedestrian: return "human.pedestrian.adult";
    case Occ3dClass::kBarrier: return "movable_object.barrier";
    case Occ3dClass::kTrafficCone: return "movable_object.trafficcone";
    default: return "movable_object.debris";
  }
}

ExportImagePaths ExportImagePathsOf(const std::string& scene_name, const std::string& camera_name,
                                    int64_t timestamp_us) {
  const std::string stem = scene_name + "__" + camera_name + "__" + std::to_string(timestamp_us);
  return {"samples/" + camera_name + "/" + stem + ".jpg", "depth/" + camera_name + "/" + stem + ".png",
          "semantic/" + camera_name + "/" + stem + ".png"};
}

std::string ExportLabelsPath(const std::string& scene_name, const std::string& sample_token) {
  return "gts/" + scene_name + "/" + sample_token + "/labels.npz";
}

ExportMapFile WriteExportMapMask(const std::string& dataroot, const MapMask& mask) {
  const std::string png = EncodeMapMaskPng(mask);
  ExportMapFile map;
  map.token = Tok("map:" + png);
  map.filename = "maps/" + map.token + ".png";
  if (!FileExists(dataroot + "/" + map.filename)) WriteFileAtomic(dataroot + "/" + map.filename, png);
  return map;
}

BoxVoxelCount CountBoxVoxels(const OccupancyGrid& semantics, const std::vector<uint8_t>& mask_camera,
                             const std::vector<uint8_t>& mask_lidar, const Box& box_E) {
  const OccGridSpec& g = semantics.spec;
  int total = 0, seen = 0, lidar = 0;
  const double r = 0.5 * std::hypot(box_E.length, box_E.width);
  const Pose2 X_EB = box_E.pose2(), X_BE = X_EB.Inverse();
  for (double x = box_E.center.x() - r; x <= box_E.center.x() + r; x += g.voxel_size_m) {
    for (double y = box_E.center.y() - r; y <= box_E.center.y() + r; y += g.voxel_size_m) {
      for (double z = box_E.center.z() - 0.5 * box_E.height; z <= box_E.center.z() + 0.5 * box_E.height;
           z += g.voxel_size_m) {
        int i, j, k;
        if (!g.VoxelOf(x, y, z, &i, &j, &k)) continue;
        double cx, cy, cz;
        g.VoxelCenter(i, j, k, &cx, &cy, &cz);
        const Vec2 p_B = X_BE * Vec2(cx, cy);
        if (std::abs(p_B.x()) > 0.5 * box_E.length + 0.2 || std::abs(p_B.y()) > 0.5 * box_E.width + 0.2) continue;
        const size_t idx = g.Index(i, j, k);
        if (semantics.labels[idx] == kFreeLabel) continue;
        ++total;
        seen += mask_camera[idx];
        lidar += mask_lidar[idx];
      }
    }
  }
  return {total ? 100 * seen / total : 0, lidar};
}

NuSceneTablesBuilder::NuSceneTablesBuilder(std::string scene_name, const std::string& location)
    : scene_name_(std::move(scene_name)), log_token_(Key("log")), scene_token_(Key("scene")) {
  AddSharedRows(&tables_);
  tables_.log.push_back({log_token_, scene_name_, "occloop-sim", "2020-09-13", location});
}

std::string NuSceneTablesBuilder::Key(const std::string& what) const { return Tok(scene_name_ + ":" + what); }

void NuSceneTablesBuilder::AddMap(const ExportMapFile& map) {
  tables_.map.push_back({map.token, "semantic_prior", map.filename, {log_token_}});
}

void NuSceneTablesBuilder::AddCameras(const CameraRig& rig) {
  for (const CameraSpec& c : rig.cameras) {
    NuCalibratedSensor cs;
    cs.token = Key("calibrated_sensor:" + c.name);
    cs.sensor_token = Tok("sensor:" + c.name);
    cs.translation = {c.X_EC.translation().x(), c.X_EC.translation().y(), c.X_EC.translation().z()};
    cs.rotation = QuaternionWxyz(c.X_EC.linear());
    const Eigen::Matrix3d K = c.intrinsics.K();
    for (int r = 0; r < 3; ++r) cs.camera_intrinsic.push_back({K(r, 0), K(r, 1), K(r, 2)});
    tables_.calibrated_sensor.push_back(cs);
  }
}

std::string NuSceneTablesBuilder::AddKeyframe(int64_t timestamp_us) {
  const std::string sample_token = Key("sample:" + std::to_string(tables_.sample.size()));
  NuSample smp{sample_token, scene_token_, "", "", timestamp_us};
  if (!tables_.sample.empty()) {
    smp.prev = tables_.sample.back().token;
    tables_.sample.back().next = sample_token;
  }
  tables_.sample.push_back(smp);
  return sample_token;
}

void NuSceneTablesBuilder::AddCameraImage(const std::string& camera_name, const std::string& rgb_filename, int width,
                                          int height, const Pose2& X_GE) {
  if (tables_.sample.empty()) throw std::logic_error("NuSceneTablesBuilder::AddCameraImage before AddKeyframe");
  const NuSample& smp = tables_.sample.back();
  const std::string keyframe = std::to_string(tables_.sample.size() - 1);
  NuEgoPose ep;
  ep.token = Key("ego_pose:" + keyframe + ":" + camera_name);
  ep.timestamp = smp.timestamp;
  ep.translation = {X_GE.x, X_GE.y, 0.0};
  ep.rotation = YawQuaternion(X_GE.yaw);
  tables_.ego_pose.push_back(ep);
  NuSampleData d;
  d.token = Key("sample_data:" + keyframe + ":" + camera_name);
  d.sample_token = smp.token;
  d.ego_pose_token = ep.token;
  d.calibrated_sensor_token = Key("calibrated_sensor:" + camera_name);
  d.filename = rgb_filename;
  d.fileformat = "jpg";
  d.timestamp = smp.timestamp;
  d.is_key_frame = true;
  d.width = width;
  d.height = height;
  auto it = last_data_row_.find(camera_name);
  if (it != last_data_row_.end()) {
    d.prev = tables_.sample_data[it->second].token;
    tables_.sample_data[it->second].next = d.token;
  }
  last_data_row_[camera_name] = tables_.sample_data.size();
  tables_.sample_data.push_back(d);
}

void NuSceneTablesBuilder::AddAnnotation(const ExportObject& o) {
  if (tables_.sample.empty()) throw std::logic_error("NuSceneTablesBuilder::AddAnnotation before AddKeyframe");
  const std::string inst_token = Key("instance:" + o.id);
  NuSampleAnnotation a;
  a.token = Key("annotation:" + std::to_string(tables_.sample.size() - 1) + ":" + o.id);
  a.sample_token = tables_.sample.back().token;
  a.instance_token = inst_token;
  a.num_lidar_pts = o.voxels.lidar_voxels;
  a.visibility_token = VisibilityToken(o.voxels.visible_pct);
  a.translation = {o.box_G.center.x(), o.box_G.center.y(), o.box_G.center.z()};
  a.size = {o.box_G.width, o.box_G.length, o.box_G.height};
  a.rotation = YawQuaternion(o.box_G.yaw);
  const std::string attribute = AttributeName(o);
  if (!attribute.empty()) a.attribute_tokens.push_back(Tok("attribute:" + attribute));
  auto prev = last_ann_row_.find(inst_token);
  if (prev != last_ann_row_.end()) {
    a.prev = tables_.sample_annotation[prev->second].token;
    tables_.sample_annotation[prev->second].next = a.token;
  }
  last_ann_row_[inst_token] = tables_.sample_annotation.size();
  auto inst = instance_row_.find(inst_token);
  if (inst == instance_row_.end()) {
    instance_row_[inst_token] = tables_.instance.size();
    tables_.instance.push_back({inst_token, Tok(std::string("category:") + ExportCategoryName(o.cls)), a.token, a.token, 1});
  } else {
    NuInstance& in = tables_.instance[inst->second];
    in.last_annotation_token = a.token;
    ++in.nbr_annotations;
  }
  tables_.sample_annotation.push_back(a);
}

NuScenesTables NuSceneTablesBuilder::Finish(const std::string& description) const {
  if (tables_.sample.empty()) throw std::runtime_error(scene_name_ + ": the episode produced no keyframe");
  NuScenesTables t = tables_;
  t.scene.push_back({scene_token_, log_token_, scene_name_, description, t.sample.front().token, t.sample.back().token,
                     static_cast<int>(t.sample.size())});
  return t;
}

void AppendSceneTables(const NuScenesTables& p, NuScenesTables* all) {
  Append(p.log, &all->log);
  Append(p.scene, &all->scene);
  Append(p.sample, &all->sample);
  Append(p.sample_data, &all->sample_data);
  Append(p.ego_pose, &all->ego_pose);
  Append(p.calibrated_sensor, &all->calibrated_sensor);
  Append(p.instance, &all->instance);
  Append(p.sample_annotation, &all->sample_annotation);
  AppendUnique(p.category, &all->category);
  AppendUnique(p.attribute, &all->attribute);
  AppendUnique(p.visibility, &all->visibility);
  AppendUnique(p.sensor, &all->sensor);
  AppendMaps(p.map, &all->map);
}

}  // namespace occloop
