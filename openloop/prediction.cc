#include "openloop/prediction.h"

#include <cmath>

#include "core/error.h"
#include "core/io.h"
#include "core/npz.h"

namespace occloop::openloop {

namespace {

const std::vector<size_t> kGridShape = {200, 200, 16};
const std::array<const char*, 4> kOccKeys = {"semantics", "semantics_1s", "semantics_2s", "semantics_3s"};

}  // namespace

void WriteDumpedPrediction(const std::string& dir, const std::string& token, const SamplePrediction& pred) {
  const std::string sdir = dir + "/" + token;
  MakeDirs(sdir);
  if (pred.occupancy[0]) {
    NpzEntries entries;
    for (int h = 0; h < 4; ++h) {
      if (pred.occupancy[h]) entries.emplace_back(kOccKeys[h], NpyArray::From<uint8_t>(kGridShape, *pred.occupancy[h]));
    }
    WriteNpz(sdir + "/occ.npz", entries, true);
  }
  if (pred.trajectory) {
    nlohmann::json wp = nlohmann::json::array();
    for (const Vec2& p : pred.trajectory->p_E) wp.push_back({p.x(), p.y()});
    WriteJsonFileAtomic(sdir + "/traj.json", nlohmann::json{{"trajectory", wp}});
  }
}

SamplePrediction ReadDumpedPrediction(const std::string& dir, const std::string& token) {
  SamplePrediction out;
  const std::string occ_path = dir + "/" + token + "/occ.npz";
  if (!FileExists(occ_path)) {
    for (int h = 0; h < 4; ++h) out.occupancy_missing[h] = {"occ.npz missing", occ_path + ": missing"};
  } else {
    try {
      const NpzFile npz = NpzFile::Open(occ_path);
      for (int h = 0; h < 4; ++h) {
        if (!npz.Has(kOccKeys[h])) {
          out.occupancy_missing[h] = {h == 0 ? "occ.npz malformed" : "occ.npz has no forecast",
                                      occ_path + ": key " + kOccKeys[h] + ": missing"};
          continue;
        }
        try {
          const NpyArray& a = npz.Require(kOccKeys[h], NpyDtype::kUint8, kGridShape);
          std::vector<uint8_t> v = a.Values<uint8_t>();
          size_t bad = v.size();
          for (size_t i = 0; i < v.size() && bad == v.size(); ++i) if (v[i] > kFreeLabel) bad = i;
          if (bad != v.size()) {
            out.occupancy_missing[h] = {"occ.npz malformed", occ_path + ": key " + kOccKeys[h] + ": label " +
                                                                 std::to_string(v[bad]) + " at index " + std::to_string(bad) +
                                                                 " (expected 0..17)"};
            continue;
          }
          out.occupancy[h] = std::move(v);
        } catch (const InputError& e) {
          out.occupancy_missing[h] = {"occ.npz malformed", e.what()};
        }
      }
    } catch (const InputError& e) {
      for (int h = 0; h < 4; ++h) out.occupancy_missing[h] = {"occ.npz malformed", e.what()};
    }
  }
  const std::string traj_path = dir + "/" + token + "/traj.json";
  if (!FileExists(traj_path)) {
    out.trajectory_missing = {"traj.json missing", traj_path + ": missing"};
    return out;
  }
  try {
    const nlohmann::json j = ReadJsonFile(traj_path);
    const nlohmann::json* wp = &j;
    std::string key = "(top level)";
    if (j.is_object()) {
      if (!j.contains("trajectory")) throw InputError(traj_path, "trajectory", "missing key");
      wp = &j["trajectory"];
      key = "trajectory";
    }
    if (!wp->is_array() || wp->size() != kHorizonWaypoints) {
      throw InputError(traj_path, key, "expected 6 waypoints [x, y], got " + wp->dump().substr(0, 80));
    }
    Trajectory t;
    for (int k = 0; k < kHorizonWaypoints; ++k) {
      const nlohmann::json& p = (*wp)[k];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        throw InputError(traj_path, key + "[" + std::to_string(k) + "]", "expected [x, y] numbers, got " + p.dump());
      }
      t.p_E[k] = Vec2(p[0].get<double>(), p[1].get<double>());
      if (!std::isfinite(t.p_E[k].x()) || !std::isfinite(t.p_E[k].y())) {
        throw InputError(traj_path, key + "[" + std::to_string(k) + "]", "not finite");
      }
    }
    out.trajectory = t;
  } catch (const InputError& e) {
    out.trajectory_missing = {"traj.json malformed", e.what()};
  }
  return out;
}

}  // namespace occloop::openloop
