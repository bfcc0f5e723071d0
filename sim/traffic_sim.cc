#include "sim/traffic_sim.h"

#include <libsumo/libsumo.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/log.h"
#include "sim/static_map_builder.h"
#include "sim/sumo_frames.h"

namespace occloop {
namespace {

constexpr double kStepLength_s = 0.1;
constexpr const char* kEgoId = "ego";
constexpr const char* kEgoType = "occloop_ego";
constexpr const char* kPropPrefix = "occloop_prop_";
constexpr const char* kTrailerSuffix = "/trailer";
// Longest a scenario may keep the ego waiting for insertion, past depart_s.
constexpr double kMaxInsertionWait_s = 120.0;
// Messages kept for grouping (GroupWarnings counts them; the cap bounds memory).
constexpr size_t kMaxWarnings = 100000;
// SUMO's default speed mode and the same without the deceleration limit.
constexpr int kDefaultSpeedMode = 31;
constexpr int kSpeedModeNoDecelLimit = 27;
// Lane-change mode for scripted changes: only TraCI requests, avoid immediate collisions.
constexpr int kScriptedLaneChangeMode = 256;

std::atomic<bool> g_sim_alive{false};

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

// Typical truck tractor length when a SUMO "trailer" vehicle (a truck with a
// trailer) is split into a truck box and a trailer box.
constexpr double kTractorLength_m = 6.0;

struct TypeInfo {
  Occ3dClass cls = Occ3dClass::kCar;
  bool split_trailer = false;  ///< SUMO vClass "trailer": truck + trailer boxes
};

struct ActiveEvent {
  SimEvent ev;
  std::string vehicle;   ///< resolved SUMO id
  double t0_s = 0.0;     ///< episode time it started
  double v0_mps = 0.0;   ///< speed at start
  double release_s = 0.0;
  int saved_mode = 0;    ///< speed mode or lane-change mode to restore
  double saved_decel = 0.0, saved_emergency_decel = 0.0;
};

bool IsDigits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

/// SUMO's command line for the setup: network, routes, additionals, and the
/// options every episode runs with (0.1 s steps, no teleports, collisions
/// only warned about: occloop detects them itself).
std::vector<std::string> SumoArgs(const SimSetup& setup) {
  std::vector<std::string> args = {"sumo", "-n", setup.net_file};
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
    return s;
  };
  if (!setup.route_files.empty()) { args.push_back("-r"); args.push_back(join(setup.route_files)); }
  if (!setup.additional_files.empty()) { args.push_back("-a"); args.push_back(join(setup.additional_files)); }
  const std::vector<std::string> opts = {
      "--seed", std::to_string(setup.seed % 2147483647ULL),
      "--step-length", "0.1",
      "--collision.action", "warn",
      "--collision.mingap-factor", "0",
      "--time-to-teleport", "-1",
      "--time-to-teleport.highways", "-1",
      "--no-step-log", "true",
      "--duration-log.disable", "true",
      "--xml-validation", "never",
      "--xml-validation.net", "never",
      "--xml-validation.routes", "never",
      "--default.action-step-length", "0.1",
      "--device.rerouting.probability", "0"};
  args.insert(args.end(), opts.begin(), opts.end());
  return args;
}

/// The ego's vType: SUMO's default passenger car with occloop's ego dimensions.
/// @throws libsumo::TraCIException.
void AddEgoType() {
  libsumo::VehicleType::copy("DEFAULT_VEHTYPE", kEgoType);
  libsumo::VehicleType::setVehicleClass(kEgoType, "passenger");
  libsumo::VehicleType::setLength(kEgoType, kEgoLength_m);
  libsumo::VehicleType::setWidth(kEgoType, kEgoWidth_m);
  libsumo::VehicleType::setHeight(kEgoType, kEgoHeight_m);
  // The expert is an attentive driver: no random dawdling (Krauss sigma),
  // so its log is a smooth reference.
  libsumo::VehicleType::setImperfection(kEgoType, 0.0);
  // ... who keeps to the speed limit (SUMO draws a speed factor per vehicle
  // otherwise, up to 2x the limit).
  libsumo::VehicleType::setSpeedFactor(kEgoType, 1.0);
  libsumo::VehicleType::setSpeedDeviation(kEgoType, 0.0);
}

}  // namespace

Occ3dClass Occ3dClassFromSumo(const std::string& vclass, const std::string& type_id, const std::string& occ3d_param) {
  if (!occ3d_param.empty()) {
    if (auto c = Occ3dClassFromName(occ3d_param)) return *c;
  }
  std::string t = type_id;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t.find("construction") != std::string::npos) return Occ3dClass::kConstructionVehicle;
  if (vclass == "truck") return Occ3dClass::kTruck;
  if (vclass == "trailer") return Occ3dClass::kTrailer;
  if (vclass == "bus" || vclass == "coach" || vclass == "tram") return Occ3dClass::kBus;
  if (vclass == "motorcycle" || vclass == "moped") return Occ3dClass::kMotorcycle;
  if (vclass == "bicycle") return Occ3dClass::kBicycle;
  if (vclass == "pedestrian") return Occ3dClass::kPedestrian;
  if (vclass == "rail" || vclass == "rail_urban" || vclass == "rail_electric" || vclass == "rail_fast" ||
      vclass == "ship") {
    return Occ3dClass::kOthers;
  }
  return Occ3dClass::kCar;  // passenger, private, taxi, delivery, emergency, authority, evehicle, ...
}

/// OCCLOOP_TEST_SUMO_FAULT=<scenario file name>:<t> (traffic_sim.h): the episode time from
/// which this scenario's steps fail, or +inf.
static double SumoFaultTime(const std::string& scenario_file) {
  const char* env = std::getenv("OCCLOOP_TEST_SUMO_FAULT");
  if (env == nullptr) return std::numeric_limits<double>::infinity();
  const std::string v = env;
  const size_t colon = v.rfind(':');
  if (colon == std::string::npos || std::filesystem::path(scenario_file).filename().string() != v.substr(0, colon)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::stod(v.substr(colon + 1));
}

class TrafficSim::Impl {
 public:
  explicit Impl(SimSetup setup) : setup_(std::move(setup)), sumo_fault_t_s_(SumoFaultTime(setup_.scenario_file)) {}
  ~Impl() {
    CaptureEnd();
    if (far_warnings_ > 0) {
      Log().debug("{}: {} emergency-braking warnings of vehicles beyond {:.0f} m of the ego not reported",
                  setup_.scenario_file, far_warnings_, setup_.agent_radius_m);
    }
    if (started_) {
      try {
        libsumo::Simulation::close();
      } catch (const std::exception& e) {
        Log().debug("libsumo close: {}", e.what());
      }
    }
    if (capture_fd_ >= 0) close(capture_fd_);
    if (!capture_path_.empty()) {
      std::error_code ec;
      std::filesystem::remove(capture_path_, ec);
    }
    g_sim_alive = false;
  }

  void Start();
  void Advance(const Pose2* X_WE, double speed_mps);

  SimSetup setup_;
  StaticMap map_;
  WorldState state_;
  std::vector<std::string> warnings_;
  bool started_ = false;

 private:
  [[noreturn]] void Fail(const std::string& what);
  // SUMO writes its messages to stderr; while libsumo runs, stderr goes to a
  // capture file that is read back after every call.
  void CaptureBegin();
  void CaptureEnd();
  std::vector<std::string> TakeCaptured();
  std::string ReadErrorLog();
  void CollectSumoMessages();
  // True for SUMO's emergency-braking warning about a background vehicle
  // farther from the ego than agent_radius_m (outside the episode's world).
  bool FarFromEgo(const std::string& line);
  // Start()'s steps, in order.
  void CheckSetup();
  void OpenCapture();
  void LoadSumo(const std::vector<std::string>& args);
  // The ego's route must exist and be connected (clear message before SUMO sees it).
  Polyline2 EgoRouteCentreline();
  // Adds the ego and the props, then steps until the ego is in the network:
  // that step is t = 0. Returns the props' obstacles.
  std::vector<StaticObstacle> AddAndInsertEgo();
  bool StepUntilEgoInserted();
  void WarnUninsertedProps();
  void ReadFirstState();
  void AddProps(std::vector<StaticObstacle>* obstacles);
  void ReadState(const Pose2* X_WE, double speed_mps);
  void ReadAgents();
  void ApplyEvents();
  std::string ResolveVehicle(const std::string& id);
  const TypeInfo& Type(const std::string& type_id);

  std::string capture_path_;
  int capture_fd_ = -1;
  int saved_stderr_ = -1;
  off_t capture_read_ = 0;
  std::string capture_partial_;
  std::map<std::string, TypeInfo> types_;
  std::map<std::string, double> prev_person_speed_;
  std::vector<std::string> prop_vehicles_;
  std::vector<SimEvent> pending_events_;
  std::vector<ActiveEvent> active_events_;
  double prev_speed_ = 0.0;
  double prev_yaw_ = 0.0;
  bool ego_gone_ = false;
  long far_warnings_ = 0;
  double sumo_fault_t_s_;  ///< OCCLOOP_TEST_SUMO_FAULT (traffic_sim.h); +inf without it
};

void TrafficSim::Impl::Fail(const std::string& what) {
  CaptureEnd();
  throw SimError(setup_.scenario_file + ": " + what);
}

void TrafficSim::Impl::CaptureBegin() {
  if (capture_fd_ < 0 || saved_stderr_ >= 0) return;
  std::cerr.flush();
  std::fflush(stderr);
  saved_stderr_ = dup(2);
  if (saved_stderr_ >= 0) dup2(capture_fd_, 2);
}

void TrafficSim::Impl::CaptureEnd() {
  if (saved_stderr_ < 0) return;
  std::cerr.flush();
  std::fflush(stderr);
  dup2(saved_stderr_, 2);
  close(saved_stderr_);
  saved_stderr_ = -1;
}

std::vector<std::string> TrafficSim::Impl::TakeCaptured() {
  std::vector<std::string> out;
  if (capture_fd_ < 0) return out;
  char buf[4096];
  for (;;) {
    const ssize_t n = pread(capture_fd_, buf, sizeof(buf), capture_read_);
    if (n <= 0) break;
    capture_read_ += n;
    capture_partial_.append(buf, static_cast<size_t>(n));
  }
  // Complete lines only; a line starting with a space continues the message before it.
  size_t pos;
  while ((pos = capture_partial_.find('\n')) != std::string::npos) {
    std::string line = capture_partial_.substr(0, pos);
    capture_partial_.erase(0, pos + 1);
    if (line.empty()) continue;
    if (line.rfind("Warning: Environment variable SUMO_HOME", 0) == 0) continue;
    if (!out.empty() && line[0] == ' ') {
      out.back() += line;
    } else {
      out.push_back(line);
    }
  }
  return out;
}

std::string TrafficSim::Impl::ReadErrorLog() {
  std::string out;
  for (const auto& m : TakeCaptured()) out += (out.empty() ? "" : "; ") + m;
  return out;
}

void TrafficSim::Impl::CollectSumoMessages() {
  for (const auto& line : TakeCaptured()) {
    Log().debug("sumo: {}", line);
    // Collisions involving the ego are occloop's to detect (planner/, metrics/).
    if (line.find("'" + std::string(kEgoId) + "'") != std::string::npos && line.find("ollision") != std::string::npos) {
      continue;
    }
    if (FarFromEgo(line)) continue;
    if (warnings_.size() < kMaxWarnings) warnings_.push_back(line);
  }
}

bool TrafficSim::Impl::FarFromEgo(const std::string& line) {
  // "Warning: Vehicle 'v7' performs emergency braking on lane ..."
  static const std::string kPrefix = "Vehicle '", kBraking = "' performs emergency braking";
  const size_t a = line.find(kPrefix);
  const size_t b = line.find(kBraking);
  if (a == std::string::npos || b == std::string::npos || b <= a + kPrefix.size() || !started_ || ego_gone_) return false;
  const std::string id = line.substr(a + kPrefix.size(), b - a - kPrefix.size());
  if (id == kEgoId) return false;
  try {
    const auto ids = libsumo::Vehicle::getIDList();
    if (std::find(ids.begin(), ids.end(), id) == ids.end() || std::find(ids.begin(), ids.end(), kEgoId) == ids.end()) {
      return false;
    }
    const auto p = libsumo::Vehicle::getPosition(id);
    const auto e = libsumo::Vehicle::getPosition(kEgoId);
    const double d = std::hypot(p.x - e.x, p.y - e.y);
    if (d <= setup_.agent_radius_m) return false;
    ++far_warnings_;
    return true;
  } catch (const libsumo::TraCIException&) {
    return false;
  }
}

void TrafficSim::Impl::Start() {
  if (const char* home = std::getenv("SUMO_HOME"); home == nullptr || *home == '\0') {
    setenv("SUMO_HOME", "/usr/share/sumo", 0);
  }
  CheckSetup();
  OpenCapture();
  LoadSumo(SumoArgs(setup_));
  Polyline2 route_W = EgoRouteCentreline();
  std::vector<StaticObstacle> obstacles = AddAndInsertEgo();
  WarnUninsertedProps();
  if (!setup_.expert_drives_ego) {
    libsumo::Vehicle::setSpeedMode(kEgoId, 0);
    libsumo::Vehicle::setLaneChangeMode(kEgoId, 0);
  }
  map_ = ExtractStaticMap(std::move(obstacles), std::move(route_W));
  pending_events_ = setup_.events;
  std::stable_sort(pending_events_.begin(), pending_events_.end(),
                   [](const SimEvent& a, const SimEvent& b) { return a.t_s < b.t_s; });
  ReadFirstState();
  Log().debug("{}: ego inserted at SUMO time {:.1f} s on lane '{}'", setup_.scenario_file,
              libsumo::Simulation::getTime(), state_.ego_lane_id);
}

void TrafficSim::Impl::CheckSetup() {
  namespace fs = std::filesystem;
  auto must_exist = [&](const std::string& f, const char* what) {
    if (f.empty() || !fs::is_regular_file(f)) Fail(std::string(what) + " '" + f + "' does not exist");
  };
  must_exist(setup_.net_file, "network file");
  for (const auto& r : setup_.route_files) must_exist(r, "route file");
  for (const auto& a : setup_.additional_files) must_exist(a, "additional file");
  if (setup_.ego.route_edges.empty()) Fail("ego route is empty");
  if (!(setup_.duration_s > 0.0)) Fail("duration_s must be > 0, got " + Fmt(setup_.duration_s));
}

void TrafficSim::Impl::OpenCapture() {
  namespace fs = std::filesystem;
  static std::atomic<int> counter{0};
  capture_path_ = (fs::temp_directory_path() /
                   ("occloop-sumo-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ".log"))
                      .string();
  capture_fd_ = open(capture_path_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_APPEND, 0600);
  if (capture_fd_ < 0) Fail("cannot create the SUMO message capture file '" + capture_path_ + "'");
}

void TrafficSim::Impl::LoadSumo(const std::vector<std::string>& args) {
  CaptureBegin();
  try {
    libsumo::Simulation::start(args);
  } catch (const std::exception& e) {
    CaptureEnd();
    const std::string msg = ReadErrorLog();
    Fail("SUMO failed to load: " + (msg.empty() ? std::string(e.what()) : msg));
  }
  CaptureEnd();
  started_ = true;
  CollectSumoMessages();
}

Polyline2 TrafficSim::Impl::EgoRouteCentreline() {
  const EgoSetup& ego = setup_.ego;
  Polyline2 route_W;
  try {
    const int lane_idx = IsDigits(ego.depart_lane) ? std::stoi(ego.depart_lane) : -1;
    route_W = RouteCentreline(ego.route_edges, lane_idx, ego.depart_pos_m);
  } catch (const SimError& e) {
    Fail(e.what());
  }
  return route_W;
}

std::vector<StaticObstacle> TrafficSim::Impl::AddAndInsertEgo() {
  const EgoSetup& ego = setup_.ego;
  std::vector<StaticObstacle> obstacles;
  CaptureBegin();
  try {
    AddEgoType();
    libsumo::Route::add("occloop_ego_route", ego.route_edges);
    AddProps(&obstacles);
    libsumo::Vehicle::add(kEgoId, "occloop_ego_route", kEgoType, Fmt(ego.depart_s), ego.depart_lane,
                          Fmt(ego.depart_pos_m), Fmt(ego.depart_speed_mps));
  } catch (const libsumo::TraCIException& e) {
    CaptureEnd();
    const std::string log = ReadErrorLog();
    Fail(std::string("SUMO rejected the ego or a prop: ") + e.what() + (log.empty() ? "" : " (" + log + ")"));
  }
  const bool inserted = StepUntilEgoInserted();
  CaptureEnd();
  CollectSumoMessages();
  if (!inserted) {
    const std::string log = ReadErrorLog();
    Fail("the ego was never inserted on edge '" + ego.route_edges[0] + "' (depart " + Fmt(ego.depart_s) +
         " s, waited " + Fmt(kMaxInsertionWait_s) + " s)" + (log.empty() ? "" : ": " + log));
  }
  return obstacles;
}

bool TrafficSim::Impl::StepUntilEgoInserted() {
  const long max_steps = static_cast<long>(std::ceil((setup_.ego.depart_s + kMaxInsertionWait_s) / kStepLength_s));
  bool inserted = false;
  try {
    for (long k = 0; k < max_steps && !inserted; ++k) {
      libsumo::Simulation::step();
      const auto ids = libsumo::Vehicle::getIDList();
      inserted = std::find(ids.begin(), ids.end(), kEgoId) != ids.end();
      if (!inserted) {
        const auto arrived = libsumo::Simulation::getArrivedIDList();
        if (std::find(arrived.begin(), arrived.end(), kEgoId) != arrived.end()) break;
      }
    }
  } catch (const std::exception& e) {
    CaptureEnd();
    const std::string log = ReadErrorLog();
    Fail(std::string("SUMO failed while inserting the ego: ") + e.what() + (log.empty() ? "" : " (" + log + ")"));
  }
  return inserted;
}

void TrafficSim::Impl::WarnUninsertedProps() {
  for (const auto& pv : prop_vehicles_) {
    const auto ids = libsumo::Vehicle::getIDList();
    if (std::find(ids.begin(), ids.end(), pv) == ids.end()) {
      warnings_.push_back("prop vehicle '" + pv + "' could not be inserted (lane occupied?)");
      Log().info("{}: prop vehicle '{}' could not be inserted", setup_.scenario_file, pv);
    }
  }
}

void TrafficSim::Impl::ReadFirstState() {
  state_.step = 0;
  state_.t_s = 0.0;
  ReadState(nullptr, 0.0);
  prev_speed_ = state_.ego.speed_mps;
  prev_yaw_ = state_.ego.X_WE.yaw;
  state_.ego.accel_mps2 = setup_.expert_drives_ego ? state_.ego.accel_mps2 : 0.0;
  state_.ego.yaw_rate_rps = 0.0;
}

void TrafficSim::Impl::AddProps(std::vector<StaticObstacle>* obstacles) {
  int n = 0;
  for (const auto& p : setup_.props) {
    StaticObstacle o;
    o.id = p.id;
    o.cls = p.cls;
    o.box_W = p.box_W;
    std::string edge;
    int lane_index = 0;
    if (!p.lane_id.empty()) {
      const auto lanes = libsumo::Lane::getIDList();
      if (std::find(lanes.begin(), lanes.end(), p.lane_id) == lanes.end()) {
        Fail("prop '" + p.id + "': lane '" + p.lane_id + "' is not in the network");
      }
      edge = libsumo::Lane::getEdgeID(p.lane_id);
      lane_index = std::stoi(p.lane_id.substr(p.lane_id.rfind('_') + 1));
      std::vector<Vec2> shape;
      for (const auto& q : libsumo::Lane::getShape(p.lane_id).value) shape.emplace_back(q.x, q.y);
      const Pose2 at = PoseAlongPolyline(shape, p.lane_pos_m);
      const Vec2 c = at * Vec2(0.0, p.lateral_m);
      o.box_W.center = Vec3(c.x(), c.y(), 0.5 * p.box_W.height);
      o.box_W.yaw = at.yaw + p.box_W.yaw;
    }
    obstacles->push_back(o);
    if (!p.blocks_lane) continue;
    if (edge.empty()) {
      const auto rp = libsumo::Simulation::convertRoad(o.box_W.center.x(), o.box_W.center.y(), false, "ignoring");
      edge = rp.edgeID;
      lane_index = rp.laneIndex;
      if (edge.empty() || edge[0] == ':') {
        Fail("prop '" + p.id + "' blocks_lane but is not on a lane (it is placed by pose, not on an edge)");
      }
    }
    const std::string lane_id = edge + "_" + std::to_string(lane_index);
    double pos = 0.0;
    if (!p.lane_id.empty()) {
      pos = p.lane_pos_m;
    } else {
      pos = libsumo::Simulation::convertRoad(o.box_W.center.x(), o.box_W.center.y(), false, "ignoring").pos;
    }
    const double len = std::max(0.3, p.box_W.length);
    const double front = std::min(libsumo::Lane::getLength(lane_id), pos + 0.5 * len);
    const std::string vid = kPropPrefix + p.id;
    const std::string tid = std::string(kPropPrefix) + "type_" + std::to_string(n++);
    libsumo::VehicleType::copy("DEFAULT_VEHTYPE", tid);
    libsumo::VehicleType::setVehicleClass(tid, "ignoring");
    libsumo::VehicleType::setLength(tid, len);
    libsumo::VehicleType::setWidth(tid, std::max(0.3, p.box_W.width));
    libsumo::VehicleType::setHeight(tid, std::max(0.3, p.box_W.height));
    libsumo::VehicleType::setMinGap(tid, 0.0);
    libsumo::Route::add(vid + "_route", {edge});
    libsumo::Vehicle::add(vid, vid + "_route", tid, "0", std::to_string(lane_index), Fmt(front), "0");
    libsumo::Vehicle::setStop(vid, edge, front, lane_index, 1e9);
    prop_vehicles_.push_back(vid);
  }
}

const TypeInfo& TrafficSim::Impl::Type(const std::string& type_id) {
  auto it = types_.find(type_id);
  if (it != types_.end()) return it->second;
  TypeInfo info;
  const std::string vclass = libsumo::VehicleType::getVehicleClass(type_id);
  const std::string param = libsumo::VehicleType::getParameter(type_id, "occ3d_class");
  if (!param.empty() && !Occ3dClassFromName(param)) {
    warnings_.push_back("vType '" + type_id + "' has unknown occ3d_class '" + param + "'");
  }
  info.cls = Occ3dClassFromSumo(vclass, type_id, param);
  info.split_trailer = param.empty() && vclass == "trailer";
  return types_.emplace(type_id, info).first->second;
}

void TrafficSim::Impl::ReadAgents() {
  state_.agents.clear();
  const Vec2 ego_c = state_.ego.box_W.center.head<2>();
  const double r2 = setup_.agent_radius_m * setup_.agent_radius_m;
  for (const auto& id : libsumo::Vehicle::getIDList()) {
    if (id == kEgoId || id.rfind(kPropPrefix, 0) == 0) continue;
    const auto p = libsumo::Vehicle::getPosition(id);
    const double len = libsumo::Vehicle::getLength(id);
    // Cheap reject on the front bumper (the box centre is within len/2 of it).
    const double dx = p.x - ego_c.x(), dy = p.y - ego_c.y();
    const double reach = setup_.agent_radius_m + len;
    if (dx * dx + dy * dy > reach * reach) continue;
    const double angle = libsumo::Vehicle::getAngle(id);
    const std::string type_id = libsumo::Vehicle::getTypeID(id);
    const TypeInfo& ti = Type(type_id);
    AgentState a;
    a.id = id;
    a.cls = ti.cls;
    a.box_W = BoxFromSumoFront(p.x, p.y, angle, len, libsumo::Vehicle::getWidth(id), libsumo::Vehicle::getHeight(id));
    if ((a.box_W.center.head<2>() - ego_c).squaredNorm() > r2) continue;
    a.speed_mps = libsumo::Vehicle::getSpeed(id);
    a.v_W = a.speed_mps * Vec2(std::cos(a.box_W.yaw), std::sin(a.box_W.yaw));
    a.accel_mps2 = libsumo::Vehicle::getAcceleration(id);
    if (ti.split_trailer && len > kTractorLength_m + 1.0) {
      // A SUMO "trailer" is a truck with a trailer: a truck tractor box at the
      // front and a trailer box behind it, both along the vehicle's heading.
      AgentState tr = a;
      const double h = a.box_W.height, w = a.box_W.width;
      a.cls = Occ3dClass::kTruck;
      a.box_W = BoxFromSumoFront(p.x, p.y, angle, kTractorLength_m, w, h);
      tr.id = id + kTrailerSuffix;
      tr.cls = Occ3dClass::kTrailer;
      const Vec2 dir(std::cos(a.box_W.yaw), std::sin(a.box_W.yaw));
      tr.box_W = BoxFromSumoFront(p.x - kTractorLength_m * dir.x(), p.y - kTractorLength_m * dir.y(), angle,
                                  len - kTractorLength_m, w, h);
      state_.agents.push_back(std::move(a));
      state_.agents.push_back(std::move(tr));
      continue;
    }
    state_.agents.push_back(std::move(a));
  }
  std::map<std::string, double> person_speed;
  for (const auto& id : libsumo::Person::getIDList()) {
    const auto p = libsumo::Person::getPosition(id);
    const double dx = p.x - ego_c.x(), dy = p.y - ego_c.y();
    if (dx * dx + dy * dy > (setup_.agent_radius_m + 1.0) * (setup_.agent_radius_m + 1.0)) continue;
    AgentState a;
    a.id = id;
    a.cls = Occ3dClass::kPedestrian;
    a.is_pedestrian = true;
    // SUMO places a person by its front like a vehicle (the striping model's
    // position is the leading edge along the walking direction).
    a.box_W = BoxFromSumoFront(p.x, p.y, libsumo::Person::getAngle(id), libsumo::Person::getLength(id),
                               libsumo::Person::getWidth(id), libsumo::Person::getHeight(id));
    if ((a.box_W.center.head<2>() - ego_c).squaredNorm() > r2) continue;
    a.speed_mps = libsumo::Person::getSpeed(id);
    a.v_W = a.speed_mps * Vec2(std::cos(a.box_W.yaw), std::sin(a.box_W.yaw));
    auto it = prev_person_speed_.find(id);
    a.accel_mps2 = it == prev_person_speed_.end() ? 0.0 : (a.speed_mps - it->second) / kStepLength_s;
    person_speed[id] = a.speed_mps;
    state_.agents.push_back(std::move(a));
  }
  prev_person_speed_ = std::move(person_speed);
  std::sort(state_.agents.begin(), state_.agents.end(),
            [](const AgentState& x, const AgentState& y) { return x.id < y.id; });
}

void TrafficSim::Impl::ReadState(const Pose2* X_WE, double speed_mps) {
  bool present = !ego_gone_;
  if (present) {
    const auto ids = libsumo::Vehicle::getIDList();
    present = std::find(ids.begin(), ids.end(), kEgoId) != ids.end();
    if (!present) ego_gone_ = true;
  }
  EgoState& e = state_.ego;
  if (!present) {
    state_.ego_arrived = true;
    e.speed_mps = X_WE ? speed_mps : 0.0;
    if (X_WE) e.X_WE = *X_WE;
    e.box_W = EgoBox(e.X_WE);
  } else if (X_WE) {
    e.X_WE = *X_WE;
    e.speed_mps = speed_mps;
  } else {
    const auto p = libsumo::Vehicle::getPosition(kEgoId);
    e.X_WE = EgoPoseFromSumoFront(p.x, p.y, libsumo::Vehicle::getAngle(kEgoId), kEgoLength_m);
    e.speed_mps = libsumo::Vehicle::getSpeed(kEgoId);
  }
  if (present || X_WE) {
    e.box_W = EgoBox(e.X_WE);
    e.v_WE = e.speed_mps * Vec2(std::cos(e.X_WE.yaw), std::sin(e.X_WE.yaw));
    if (present && !X_WE) {
      e.accel_mps2 = libsumo::Vehicle::getAcceleration(kEgoId);
    } else {
      e.accel_mps2 = (e.speed_mps - prev_speed_) / kStepLength_s;
    }
    e.yaw_rate_rps = WrapAngle(e.X_WE.yaw - prev_yaw_) / kStepLength_s;
  }
  if (present) {
    state_.ego_lane_id = libsumo::Vehicle::getLaneID(kEgoId);
    state_.ego_in_junction = !state_.ego_lane_id.empty() && state_.ego_lane_id[0] == ':';
    state_.signals.clear();
    try {
      for (const auto& tl : libsumo::Vehicle::getNextTLS(kEgoId)) {
        SignalState s;
        s.tls_id = tl.id;
        s.state = tl.state;
        s.distance_m = tl.dist;
        state_.signals.push_back(s);
      }
    } catch (const libsumo::TraCIException& ex) {
      Log().debug("getNextTLS: {}", ex.what());
    }
  } else {
    state_.ego_lane_id.clear();
    state_.ego_in_junction = false;
    state_.signals.clear();
  }
  ReadAgents();
}

std::string TrafficSim::Impl::ResolveVehicle(const std::string& id) {
  if (ego_gone_) return "";
  try {
    if (id == "lead") return libsumo::Vehicle::getLeader(kEgoId, 200.0).first;
    if (id == "left_leader" || id == "right_leader") {
      // getNeighbors mode: bit 0 = left, bit 1 = leaders.
      const auto n = libsumo::Vehicle::getNeighbors(kEgoId, id == "left_leader" ? 3 : 2);
      std::string best;
      double best_d = 1e18;
      for (const auto& [vid, d] : n) {
        if (d < best_d) { best_d = d; best = vid; }
      }
      return best;
    }
  } catch (const libsumo::TraCIException& e) {
    Log().debug("resolving event vehicle '{}': {}", id, e.what());
    return "";
  }
  const auto ids = libsumo::Vehicle::getIDList();
  return std::find(ids.begin(), ids.end(), id) != ids.end() ? id : "";
}

void TrafficSim::Impl::ApplyEvents() {
  const double t = state_.t_s;
  const double eps = 1e-6;
  // Start the events that are due.
  while (!pending_events_.empty() && pending_events_.front().t_s <= t + eps) {
    SimEvent ev = pending_events_.front();
    pending_events_.erase(pending_events_.begin());
    ActiveEvent a;
    a.ev = ev;
    a.vehicle = ResolveVehicle(ev.vehicle_id);
    a.t0_s = t;
    if (a.vehicle.empty()) {
      const std::string w = "t=" + Fmt(t) + " s: event vehicle '" + ev.vehicle_id + "' not found; event skipped";
      warnings_.push_back(w);
      Log().info("{}: {}", setup_.scenario_file, w);
      continue;
    }
    Log().debug("t={:.1f}: event on '{}' ({})", t, a.vehicle, ev.vehicle_id);
    if (ev.kind == SimEvent::Kind::kLaneChange) {
      a.saved_mode = libsumo::Vehicle::getLaneChangeMode(a.vehicle);
      libsumo::Vehicle::setLaneChangeMode(a.vehicle, kScriptedLaneChangeMode);
      libsumo::Vehicle::changeLaneRelative(a.vehicle, ev.lane_offset, ev.duration_s);
      a.release_s = t + ev.duration_s;
    } else {
      a.v0_mps = libsumo::Vehicle::getSpeed(a.vehicle);
      a.saved_mode = libsumo::Vehicle::getSpeedMode(a.vehicle);
      libsumo::Vehicle::setSpeedMode(a.vehicle, kSpeedModeNoDecelLimit);
      // The scripted deceleration is what the driver wishes (not an emergency).
      a.saved_decel = libsumo::Vehicle::getDecel(a.vehicle);
      a.saved_emergency_decel = libsumo::Vehicle::getEmergencyDecel(a.vehicle);
      if (ev.decel_mps2 > a.saved_decel) {
        libsumo::Vehicle::setEmergencyDecel(a.vehicle, std::max(a.saved_emergency_decel, ev.decel_mps2));
        libsumo::Vehicle::setDecel(a.vehicle, ev.decel_mps2);
      }
      const double target = ev.kind == SimEvent::Kind::kStop ? 0.0 : ev.speed_mps;
      const double rate = std::max(0.1, ev.decel_mps2);
      a.release_s = t + std::abs(a.v0_mps - target) / rate + ev.duration_s;
    }
    active_events_.push_back(a);
  }
  // Drive the active ones for the coming step.
  const auto ids = libsumo::Vehicle::getIDList();
  for (auto it = active_events_.begin(); it != active_events_.end();) {
    ActiveEvent& a = *it;
    if (std::find(ids.begin(), ids.end(), a.vehicle) == ids.end()) {
      it = active_events_.erase(it);
      continue;
    }
    const double t_next = t + kStepLength_s;
    if (t_next > a.release_s + eps) {
      if (a.ev.kind == SimEvent::Kind::kLaneChange) {
        libsumo::Vehicle::setLaneChangeMode(a.vehicle, a.saved_mode);
      } else {
        libsumo::Vehicle::setSpeed(a.vehicle, -1.0);
        libsumo::Vehicle::setSpeedMode(a.vehicle, a.saved_mode);
        libsumo::Vehicle::setDecel(a.vehicle, a.saved_decel);
        libsumo::Vehicle::setEmergencyDecel(a.vehicle, a.saved_emergency_decel);
      }
      it = active_events_.erase(it);
      continue;
    }
    if (a.ev.kind != SimEvent::Kind::kLaneChange) {
      const double target = a.ev.kind == SimEvent::Kind::kStop ? 0.0 : a.ev.speed_mps;
      const double rate = std::max(0.1, a.ev.decel_mps2);
      const double dt = t_next - a.t0_s;
      const double v = a.v0_mps > target ? std::max(target, a.v0_mps - rate * dt) : std::min(target, a.v0_mps + rate * dt);
      libsumo::Vehicle::setSpeed(a.vehicle, v);
    }
    ++it;
  }
}

void TrafficSim::Impl::Advance(const Pose2* X_WE, double speed_mps) {
  try {
    if (state_.t_s + 1e-9 >= sumo_fault_t_s_) libsumo::Vehicle::getSpeed("occloop_test_fault_no_such_vehicle");
    ApplyEvents();
    if (X_WE && !ego_gone_) {
      const Vec2 front = SumoFrontFromEgoPose(*X_WE, kEgoLength_m);
      libsumo::Vehicle::moveToXY(kEgoId, "", -1, front.x(), front.y(), SumoAngleDegFromYaw(X_WE->yaw), 2);
      libsumo::Vehicle::setSpeed(kEgoId, std::max(0.0, speed_mps));
    }
    prev_speed_ = state_.ego.speed_mps;
    prev_yaw_ = state_.ego.X_WE.yaw;
    CaptureBegin();
    try {
      libsumo::Simulation::step();
    } catch (...) {
      CaptureEnd();
      throw;
    }
    CaptureEnd();
    CollectSumoMessages();
    state_.step += 1;
    state_.t_s = state_.step * kStepLength_s;
    ReadState(X_WE, speed_mps);
  } catch (const libsumo::TraCIException& e) {
    Fail("SUMO error at t=" + Fmt(state_.t_s) + " s: " + e.what());
  }
}

// ---- TrafficSim ----

std::unique_ptr<TrafficSim> TrafficSim::Start(const SimSetup& setup) {
  bool expected = false;
  if (!g_sim_alive.compare_exchange_strong(expected, true)) {
    throw SimError(setup.scenario_file + ": another TrafficSim is alive in this process (libsumo allows one)");
  }
  auto impl = std::make_unique<Impl>(setup);  // its destructor clears g_sim_alive
  impl->Start();
  return std::unique_ptr<TrafficSim>(new TrafficSim(std::move(impl)));
}

TrafficSim::TrafficSim(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TrafficSim::~TrafficSim() = default;

const StaticMap& TrafficSim::static_map() const { return impl_->map_; }
const WorldState& TrafficSim::state() const { return impl_->state_; }
const SimSetup& TrafficSim::setup() const { return impl_->setup_; }

const WorldState& TrafficSim::Step() {
  if (!impl_->setup_.expert_drives_ego) throw std::logic_error("TrafficSim::Step: the harness drives the ego; use StepWithEgo");
  impl_->Advance(nullptr, 0.0);
  return impl_->state_;
}

const WorldState& TrafficSim::StepWithEgo(const Pose2& X_WE, double speed_mps) {
  if (impl_->setup_.expert_drives_ego) throw std::logic_error("TrafficSim::StepWithEgo: SUMO drives the ego (expert mode); use Step");
  if (!std::isfinite(X_WE.x) || !std::isfinite(X_WE.y) || !std::isfinite(X_WE.yaw) || !std::isfinite(speed_mps)) {
    throw std::invalid_argument("TrafficSim::StepWithEgo: non-finite pose (" + Fmt(X_WE.x) + ", " + Fmt(X_WE.y) + ", " +
                                Fmt(X_WE.yaw) + ") or speed " + Fmt(speed_mps));
  }
  impl_->Advance(&X_WE, speed_mps);
  return impl_->state_;
}

bool TrafficSim::Finished() const {
  const WorldState& s = impl_->state_;
  return s.ego_arrived || s.t_s >= impl_->setup_.duration_s - 1e-9;
}

std::vector<std::string> TrafficSim::sim_warnings() const { return GroupWarnings(impl_->warnings_); }

std::vector<std::string> GroupWarnings(const std::vector<std::string>& messages) {
  static const std::regex kQuoted("'[^']*'"), kNumber("[-+]?[0-9]+(\\.[0-9]+)?([eE][-+]?[0-9]+)?");
  std::vector<std::string> kinds, firsts;
  std::vector<long> counts;
  std::map<std::string, size_t> index;
  for (const std::string& m : messages) {
    const std::string kind = std::regex_replace(std::regex_replace(m, kQuoted, "'%'"), kNumber, "%");
    const auto [it, inserted] = index.emplace(kind, firsts.size());
    if (inserted) {
      firsts.push_back(m);
      counts.push_back(0);
    }
    ++counts[it->second];
  }
  std::vector<std::string> out;
  for (size_t i = 0; i < firsts.size(); ++i) {
    out.push_back(counts[i] == 1 ? firsts[i] : firsts[i] + " (" + std::to_string(counts[i]) + " messages of this kind)");
  }
  return out;
}

}  // namespace occloop
