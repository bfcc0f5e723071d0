#include "metrics/ray_iou.h"

#include <cfloat>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "metrics/json_number.h"
#include "metrics/occupancy.h"

namespace occloop {

using metrics_json::Num;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxStep = 1000;  // SparseOcc's MAX_STEP

/// One ray through the grid (voxel units), SparseOcc's traversal.
RayHit March(const uint8_t* labels, int nx, int ny, int nz, float ox_f, float oy_f, float oz_f, float ex_f, float ey_f,
             float ez_f) {
  const double xo = ox_f, yo = oy_f, zo = oz_f;
  const double rx = static_cast<double>(ex_f) - xo, ry = static_cast<double>(ey_f) - yo,
               rz = static_cast<double>(ez_f) - zo;
  const double len = std::sqrt(rx * rx + ry * ry + rz * rz);
  const double dx = rx / len, dy = ry / len, dz = rz / len;
  int vx = static_cast<int>(xo), vy = static_cast<int>(yo), vz = static_cast<int>(zo);
  const int step_x = dx >= 0 ? 1 : -1, step_y = dy >= 0 ? 1 : -1, step_z = dz >= 0 ? 1 : -1;
  double t_max_x = dx != 0 ? (vx + (step_x < 0 ? 0 : 1) - xo) / dx : DBL_MAX;
  double t_max_y = dy != 0 ? (vy + (step_y < 0 ? 0 : 1) - yo) / dy : DBL_MAX;
  double t_max_z = dz != 0 ? (vz + (step_z < 0 ? 0 : 1) - zo) / dz : DBL_MAX;
  const double t_delta_x = dx != 0 ? step_x / dx : DBL_MAX;
  const double t_delta_y = dy != 0 ? step_y / dy : DBL_MAX;
  const double t_delta_z = dz != 0 ? step_z / dz : DBL_MAX;
  bool was_inside = false;
  int last_x = 0, last_y = 0, last_z = 0;
  double last_exit = -1.0;
  for (int step = 0;; ) {
    const bool inside = vx >= 0 && vx < nx && vy >= 0 && vy < ny && vz >= 0 && vz < nz;
    if (!inside && was_inside) break;
    const int cx = vx, cy = vy, cz = vz;
    double exit_d;
    if (t_max_x < t_max_y) {
      if (t_max_x < t_max_z) { exit_d = t_max_x; vx += step_x; t_max_x += t_delta_x; }
      else { exit_d = t_max_z; vz += step_z; t_max_z += t_delta_z; }
    } else {
      if (t_max_y < t_max_z) { exit_d = t_max_y; vy += step_y; t_max_y += t_delta_y; }
      else { exit_d = t_max_z; vz += step_z; t_max_z += t_delta_z; }
    }
    if (inside) {
      was_inside = true;
      const uint8_t label = labels[(static_cast<size_t>(cx) * ny + cy) * nz + cz];
      if (label != kFreeLabel) return {exit_d, label};
      last_x = cx; last_y = cy; last_z = cz;
      last_exit = exit_d;
    }
    if (++step > kMaxStep) break;
  }
  if (!was_inside) return {-1.0, labels[0]};  // never entered: SparseOcc leaves -1 and voxel (0, 0, 0)
  return {last_exit, labels[(static_cast<size_t>(last_x) * ny + last_y) * nz + last_z]};
}

}  // namespace

const Vec3& NuScenesLidarOrigin_E() {
  static const Vec3 p(0.9858, 0.0, 1.8402);
  return p;
}

std::vector<double> SparseOccRayPitches() {
  std::vector<double> pitch;
  for (int k = 0; k < 10; ++k) pitch.push_back(-(kPi / 2 - std::atan(static_cast<double>(k + 1))));
  while (pitch.back() < 0.21) {
    const double delta = pitch[pitch.size() - 1] - pitch[pitch.size() - 2];
    pitch.push_back(pitch.back() + delta);
  }
  return pitch;
}

const std::vector<std::array<float, 3>>& SparseOccRayDirections() {
  static const std::vector<std::array<float, 3>> dirs = [] {
    std::vector<std::array<float, 3>> out;
    for (double p : SparseOccRayPitches()) {
      for (int a = 0; a < 360; ++a) {
        const double az = a * (kPi / 180.0);
        out.push_back({static_cast<float>(std::cos(p) * std::cos(az)), static_cast<float>(std::cos(p) * std::sin(az)),
                       static_cast<float>(std::sin(p))});
      }
    }
    return out;
  }();
  return dirs;
}

std::vector<Vec3> SelectRayOrigins(const std::vector<Vec3>& origins_E) {
  std::vector<Vec3> kept;
  for (const Vec3& o : origins_E) {
    if (std::abs(o.x()) < 39.0 && std::abs(o.y()) < 39.0) kept.push_back(o);
  }
  if (kept.size() <= 8) return kept;
  std::vector<Vec3> out;
  const double n1 = static_cast<double>(kept.size() - 1);
  const double step = n1 / 7.0;
  for (int i = 0; i < 8; ++i) {
    const double v = i == 7 ? n1 : i * step;
    out.push_back(kept[static_cast<size_t>(std::nearbyint(v))]);  // half to even, as numpy
  }
  return out;
}

void CastRays(const std::vector<uint8_t>& labels, const OccGridSpec& spec, const Vec3& origin_E,
              const std::vector<std::array<float, 3>>& directions, std::vector<RayHit>* hits) {
  if (labels.size() != spec.num_voxels()) {
    throw std::invalid_argument("CastRays: expected " + std::to_string(spec.num_voxels()) + " labels, got " +
                                std::to_string(labels.size()));
  }
  // SparseOcc divides by a float32 voxel size and scales float32 distances back.
  const float s_f = static_cast<float>(spec.voxel_size_m);
  const double s = s_f;
  const double ox = origin_E.x() - spec.x_min_m, oy = origin_E.y() - spec.y_min_m, oz = origin_E.z() - spec.z_min_m;
  const float o_x = static_cast<float>(ox / s), o_y = static_cast<float>(oy / s), o_z = static_cast<float>(oz / s);
  hits->resize(directions.size());
  for (size_t r = 0; r < directions.size(); ++r) {
    const auto& d = directions[r];
    // End point one metre along the ray, in metres then voxel units (float32, as SparseOcc).
    const float e_x = static_cast<float>((static_cast<double>(d[0]) + ox) / s);
    const float e_y = static_cast<float>((static_cast<double>(d[1]) + oy) / s);
    const float e_z = static_cast<float>((static_cast<double>(d[2]) + oz) / s);
    RayHit h = March(labels.data(), spec.nx, spec.ny, spec.nz, o_x, o_y, o_z, e_x, e_y, e_z);
    h.distance_m = static_cast<float>(static_cast<float>(h.distance_m) * s_f);
    (*hits)[r] = h;
  }
}

RayIoUAccumulator::RayIoUAccumulator(OccGridSpec spec) : spec_(spec) { spec_.Validate(); }

void RayIoUAccumulator::AddSample(const std::vector<uint8_t>& pred, const std::vector<uint8_t>& gt,
                                  const std::vector<Vec3>& origins_E) {
  if (pred.size() != spec_.num_voxels() || gt.size() != spec_.num_voxels()) {
    throw std::invalid_argument("RayIoUAccumulator::AddSample: expected " + std::to_string(spec_.num_voxels()) +
                                " voxels, got pred " + std::to_string(pred.size()) + ", gt " +
                                std::to_string(gt.size()));
  }
  if (origins_E.empty()) throw std::invalid_argument("RayIoUAccumulator::AddSample: no ray origin");
  const auto& dirs = SparseOccRayDirections();
  for (const Vec3& o : origins_E) {
    CastRays(pred, spec_, o, dirs, &pred_hits_);
    CastRays(gt, spec_, o, dirs, &gt_hits_);
    for (size_t r = 0; r < dirs.size(); ++r) {
      const RayHit& g = gt_hits_[r];
      if (g.label == kFreeLabel) continue;
      const RayHit& p = pred_hits_[r];
      if (g.label < kNumOccupiedClasses) ++gt_cnt_[g.label];
      if (p.label < kNumOccupiedClasses) ++pred_cnt_[p.label];
      if (p.label == g.label && g.label < kNumOccupiedClasses) {
        const double err = std::abs(p.distance_m - g.distance_m);
        for (int t = 0; t < kThresholds; ++t) {
          if (err < kThresholds_m[t]) ++tp_cnt_[t][g.label];
        }
      }
    }
  }
  ++samples_;
}

std::array<double, kNumOccupiedClasses> RayIoUAccumulator::ClassIoU(int t) const {
  std::array<double, kNumOccupiedClasses> iou{};
  for (int c = 0; c < kNumOccupiedClasses; ++c) {
    const uint64_t denom = gt_cnt_[c] + pred_cnt_[c] - tp_cnt_.at(t)[c];
    iou[c] = denom == 0 ? kNaN : static_cast<double>(tp_cnt_[t][c]) / static_cast<double>(denom);
  }
  return iou;
}

double RayIoUAccumulator::RayIoUAt(int t) const {
  const auto iou = ClassIoU(t);
  return NanMean(iou.data(), kNumOccupiedClasses);
}

double RayIoUAccumulator::RayIoU() const {
  std::array<double, kThresholds * kNumOccupiedClasses> all{};
  for (int t = 0; t < kThresholds; ++t) {
    const auto iou = ClassIoU(t);
    for (int c = 0; c < kNumOccupiedClasses; ++c) all[t * kNumOccupiedClasses + c] = iou[c];
  }
  return NanMean(all.data(), static_cast<int>(all.size()));
}

nlohmann::json RayIoUAccumulator::ToJson() const {
  nlohmann::json j;
  j["samples"] = samples_;
  j["rayiou"] = Num(RayIoU());
  j["rayiou_1m"] = Num(RayIoUAt(0));
  j["rayiou_2m"] = Num(RayIoUAt(1));
  j["rayiou_4m"] = Num(RayIoUAt(2));
  nlohmann::json per = nlohmann::json::object();
  std::array<std::array<double, kNumOccupiedClasses>, kThresholds> iou;
  for (int t = 0; t < kThresholds; ++t) iou[t] = ClassIoU(t);
  for (int c = 0; c < kNumOccupiedClasses; ++c) {
    per[std::string(Occ3dClassName(static_cast<Occ3dClass>(c)))] = {Num(iou[0][c]), Num(iou[1][c]), Num(iou[2][c])};
  }
  j["class_rayiou"] = std::move(per);
  return j;
}

}  // namespace occloop
