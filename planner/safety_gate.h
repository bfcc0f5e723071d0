// The safety gate: accepts or rejects a candidate trajectory before the ego
// follows it (issue 3, docs/architecture.md "The loop").
//
// What is checked. The candidate (6 waypoints at 0.5 s, ego frame at the
// decision) is sampled every 0.1 s (tau = 0.1 .. 3.0 s after the decision;
// positions piecewise linear between waypoints as Trajectory::PositionAt,
// heading = direction of travel, the current heading while standing still).
// At each sample the ego box (core/box.h EgoBox) must pass, in this order:
//   1. occupancy  - no obstacle voxel under the rotated ego footprint in the
//                   grid nearest in time (OccupancyForecast grids: t, +1, +2,
//                   +3 s). Obstacle classes: 0-10 (objects) and 15/16
//                   (manmade, vegetation); the ground classes 11-14
//                   (driveable_surface, other_flat, sidewalk, terrain) and
//                   17 (free) never block. A voxel blocks only when its z
//                   extent overlaps [ego_z_min_m, ego_z_max_m] (ego frame of
//                   the grid), so an overhanging tree canopy does not. Cells
//                   outside the 80 m x 80 m grid are unknown and treated free.
//                   Exact: a 0.4 m cell counts when the rotated ego rectangle
//                   intersects the cell's square (separating axes). In the
//                   grid of the decision's own time the columns under the
//                   ego's footprint at the decision never block
//                   (GateConfig::clear_own_footprint_now).
//   2. agents     - no FCL overlap (planner/collision.h BoxesCollide) with a
//                   perceived agent box moved at constant velocity
//                   (box centre + v_W * tau, yaw kept), nor with a static prop
//                   of the map (StaticMap::props()).
//   3. drivable   - all four footprint corners satisfy StaticMap::IsDrivable.
// and the whole trajectory must pass
//   4. kinematics - from finite differences of the waypoints at 0.5 s:
//                   curvature (3-point, at the origin using the current
//                   heading; only where both segments are >= 0.5 m long),
//                   longitudinal acceleration (segment speeds, the first one
//                   against the current speed over 0.25 s), jerk (between
//                   consecutive accelerations), speed.
// A non-finite waypoint rejects with reason "nan" before anything else.
//
// The result is a value (GateResult), never an exception: accepted, the
// reason of the first failing check in priority order collision (occupancy
// or agents), offroad, infeasible, the time of that failure, and each
// check's own outcome. Contract violations (no map) throw.
//
// Speed. Prepare() builds one HeightMap per grid (a 2.5D column map: lowest
// and highest obstacle voxel per (x, y) column, 0.47 ms for 200x200x16); a
// trajectory check then touches ~100 columns per sample: a few microseconds
// (bench/planner: bench_planner).
//
// Usage (one decision):
//   SafetyGate gate;                       // GateConfig defaults
//   gate.Prepare(input);                   // PlannerInput: ego, perceived, map
//   GateResult r = gate.Check(candidate);  // any number of candidates
//   if (!r.accepted) ... r.reason, r.first_failure_s, r.occupancy.detail
// CheckPose() is the same per-pose test, for the fallback planner.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/name_value.h"
#include "core/occupancy.h"
#include "core/static_map.h"
#include "core/trajectory.h"
#include "planner/planner.h"

namespace occloop {

/// True for the classes the gate treats as obstacles (0-10, 15, 16).
bool IsObstacleClass(uint8_t label);

/// 2.5D view of one occupancy grid: per (i, j) column the lowest and highest
/// obstacle voxel (z indices, -1 when none), and whether an obstacle voxel in
/// that column overlaps the z band given to Build. Value type.
class HeightMap {
 public:
  /// @throws std::invalid_argument when grid.labels has the wrong size.
  static HeightMap Build(const OccupancyGrid& grid, double z_min_m, double z_max_m);

  const OccGridSpec& spec() const { return spec_; }
  const Pose2& X_WG() const { return X_WG_; }  ///< the grid's ego pose (grid frame G)
  double t_s() const { return t_s_; }
  int8_t lowest(int i, int j) const { return lo_[Cell(i, j)]; }
  int8_t highest(int i, int j) const { return hi_[Cell(i, j)]; }
  bool blocked(int i, int j) const { return blocked_[Cell(i, j)] != 0; }
  /// True when any blocked column intersects the footprint of `box` (box in
  /// world); on true, *i_out / *j_out name the first such column.
  bool FootprintBlocked(const Box& box_W, int* i_out = nullptr, int* j_out = nullptr) const;
  /// Unblocks (and empties) every column that intersects the footprint of `box_W`.
  void ClearFootprint(const Box& box_W);

 private:
  /// Calls fn(i, j) for each column whose cell square intersects the rotated
  /// footprint (separating axes); stops and returns true when fn does.
  template <typename Fn>
  bool ForEachFootprintCell(const Box& box_W, Fn&& fn) const;
  size_t Cell(int i, int j) const { return static_cast<size_t>(i) * spec_.ny + j; }
  OccGridSpec spec_;
  Pose2 X_WG_;
  double t_s_ = 0.0;
  std::vector<int8_t> lo_, hi_;
  std::vector<uint8_t> blocked_;
};

struct GateConfig {
  double sample_dt_s = 0.1;             ///< sampling step along the candidate
  double ego_z_min_m = 0.0;             ///< ego's vertical band in the grid frame
  double ego_z_max_m = kEgoHeight_m;
  double max_curvature_per_m = 0.2;     ///< 5 m turning radius (TrackerLimits)
  double max_accel_mps2 = 4.0;
  double max_decel_mps2 = 8.0;          ///< emergency braking is feasible
  double max_jerk_mps3 = 15.0;          ///< finite differences at 0.5 s
  double max_speed_mps = 35.0;
  double min_segment_for_curvature_m = 0.5;
  bool check_occupancy = true;
  bool check_agents = true;             ///< perceived agents and map props
  bool check_drivable = true;
  bool check_kinematics = true;
  /// In the occupancy grid of the decision's own time, the columns under the
  /// ego's footprint at the decision are not obstacles: nothing but the ego
  /// can be there (an obstacle there would already be a collision), the
  /// cameras do not see it, and a model's guess there is no evidence. Ground
  /// truth never has an obstacle there (the voxeliser leaves the ego out), so
  /// oracle-occupancy runs are unchanged; a camera model's hallucination under
  /// the ego would otherwise reject every candidate and make the fallback's
  /// start pose invalid. Later grids are checked in full.
  bool clear_own_footprint_now = true;
  /// GatedPlanner re-times each candidate along its own path onto the
  /// acceleration, jerk and speed limits above before the check
  /// (planner/trajectory_projection.h); off, a candidate that asks for too
  /// much acceleration is rejected as "infeasible".
  bool project_candidate = false;

  /// Every field, once (core/name_value.h): the `gate:` section of a
  /// --planner-config file and of run.yaml (docs/planner-config.md).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit(OCCLOOP_NVP(sample_dt_s));
    a->Visit(OCCLOOP_NVP(ego_z_min_m));
    a->Visit(OCCLOOP_NVP(ego_z_max_m));
    a->Visit(OCCLOOP_NVP(max_curvature_per_m));
    a->Visit(OCCLOOP_NVP(max_accel_mps2));
    a->Visit(OCCLOOP_NVP(max_decel_mps2));
    a->Visit(OCCLOOP_NVP(max_jerk_mps3));
    a->Visit(OCCLOOP_NVP(max_speed_mps));
    a->Visit(OCCLOOP_NVP(min_segment_for_curvature_m));
    a->Visit(OCCLOOP_NVP(check_occupancy));
    a->Visit(OCCLOOP_NVP(check_agents));
    a->Visit(OCCLOOP_NVP(check_drivable));
    a->Visit(OCCLOOP_NVP(check_kinematics));
    a->Visit(OCCLOOP_NVP(clear_own_footprint_now));
    a->Visit(OCCLOOP_NVP(project_candidate));
  }

  /// @throws std::invalid_argument naming the first bad field and its value
  ///   ("GateConfig.max_speed_mps must be > 0, got -1").
  void Validate() const;
};

/// One check's outcome.
struct GateCheck {
  bool passed = true;
  double first_failure_s = -1.0;  ///< tau of the first failing sample; -1 when passed
  std::string detail;             ///< what failed ("agent veh3", "column (i=101, j=97) of grid t+1.0 s", ...)
};

struct GateResult {
  bool accepted = false;
  std::string reason;              ///< "" when accepted, else "nan", "collision", "offroad", "infeasible"
  double first_failure_s = -1.0;   ///< tau of the failure that gave `reason`; -1 when accepted
  GateCheck occupancy, agents, drivable, kinematics;
  double check_time_us = 0.0;      ///< wall time of Check (not part of determinism)
};

/// Outcome of one pose at one time (CheckPose).
enum class PoseVerdict { kFree, kOccupied, kAgentCollision, kOffroad };

/// Not copyable (holds per-decision maps); movable.
class SafetyGate {
 public:
  /// @throws std::invalid_argument when config does not validate.
  explicit SafetyGate(GateConfig config = {});

  /// Takes the decision's context: ego pose and speed, time, perceived agents
  /// and occupancy (input.perceived may be null: no agents, no occupancy),
  /// the map (props, drivable area). Builds the height maps. Copies the
  /// agents and builds from the occupancy (neither needs to outlive the
  /// call); the map is borrowed and must outlive the gate's later calls.
  /// @throws std::invalid_argument when input.map is null.
  void Prepare(const PlannerInput& input);

  /// Checks a candidate in the ego frame of the prepared decision.
  /// @throws std::logic_error before Prepare.
  GateResult Check(const Trajectory& candidate) const;

  /// The per-sample test for one world pose of the rear axle at tau seconds
  /// after the decision (occupancy, agents+props, drivable as configured),
  /// with the ego box grown by inflate_m on every side (the fallback keeps a
  /// clearance so that its sampled trajectory still passes Check).
  PoseVerdict CheckPose(const Pose2& X_WE, double tau_s, std::string* detail = nullptr, double inflate_m = 0.0) const;

  /// Kinematic check alone (check 4); independent of Prepare except the current speed.
  GateCheck CheckKinematics(const Trajectory& candidate, double current_speed_mps) const;

  const GateConfig& config() const { return config_; }
  const Pose2& X_WE_decision() const { return X_WE_; }
  double speed_mps() const { return speed_mps_; }
  double t_decision_s() const { return t_s_; }
  const std::vector<HeightMap>& height_maps() const { return height_maps_; }
  const StaticMap* map() const { return map_; }

 private:
  const HeightMap* GridFor(double tau_s) const;
  // The spatial checks of one ego box at tau, for CheckPose and Check: true
  // on a failure, with *detail (when not null) naming it: the blocked column
  // of the grid at tau, the first agent or prop (moved to tau) it overlaps,
  // the first corner off the drivable area (false without a map).
  bool Occupied(const Box& ego, double tau_s, std::string* detail) const;
  bool HitsAgent(const Box& ego, double tau_s, std::string* detail) const;
  bool Offroad(const Box& ego, std::string* detail) const;

  GateConfig config_;
  bool prepared_ = false;
  Pose2 X_WE_;
  double speed_mps_ = 0.0;
  double t_s_ = 0.0;
  const StaticMap* map_ = nullptr;  ///< borrowed: the episode's map outlives the decision
  std::vector<HeightMap> height_maps_;
  struct MovingBox {
    std::string id;
    Box box_W;
    Vec2 v_W;
    double radius_m;
  };
  std::vector<MovingBox> obstacles_;  ///< agents (moving) then props (v = 0)
};

/// Ego-frame poses of a trajectory at tau (position PositionAt, heading of
/// travel, the previous heading when the step is < 1 mm); shared with the fallback.
std::vector<Pose2> SampleTrajectory(const Trajectory& trajectory, double dt_s);

}  // namespace occloop
