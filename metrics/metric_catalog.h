// The metric catalog: every closed-loop metric declared once (name, unit,
// better direction, how a batch aggregates it, what it means), and the order
// in which each output shows them. Everything else reads these declarations:
// ClosedLoopMetrics::ToJson and the online occupancy scores write their keys
// from them (result.json), metrics/aggregate.h estimates the suite metrics
// (summary.json, the terminal tables, summary.csv), runner/ draws report.html's
// run columns and the scenario page's key metrics, and `occloop check`'s
// default metric is kCollisionRate. docs/metrics.md defines each metric;
// metrics/README.md says how to add one.
//
// Two kinds of entry, one namespace of names:
//   per-run fields (per_run): keys of result.json's "metrics" object;
//   suite metrics (aggregation != kNone): keys of summary.json's "metrics",
//     read from a per-run field (`source`, the metric itself when null).
// A per-run field can also be a suite metric of the same name
// (route_completion: the mean over runs of each run's route_completion).
#pragma once

#include <vector>

namespace occloop {

/// How a suite metric is estimated over the runs of a batch (metrics/aggregate.h).
enum class Aggregation {
  kNone,        ///< a per-run field only, not a suite metric
  kMean,        ///< mean over runs of the source (bool -> 0/1; runs where it is null are left out)
  kAtLeastOne,  ///< mean over runs of [source >= 1]
  kBelow,       ///< mean over runs of [source < threshold]; a null (never finite) source counts 0
  kPooled,      ///< sum(source) / sum(denominator) * scale over runs (the bootstrap resamples runs)
};

struct MetricDecl {
  const char* name;
  const char* unit;                        ///< "count", "m", "s", "fraction", "bool", ... ("-": none)
  bool higher_is_better;                   ///< summary.json's "higher_is_better"
  bool per_run;                            ///< a key of result.json's "metrics"
  Aggregation aggregation;                 ///< kNone: not in summary.json
  const MetricDecl* source;                ///< the per-run value aggregated; nullptr: this metric's own
  const MetricDecl* denominator;           ///< kPooled only
  double scale;                            ///< kPooled only
  double threshold;                        ///< kBelow only
  const char* description;
};

namespace metric {

/// A per-run field that is not aggregated.
constexpr MetricDecl Field(const char* name, const char* unit, bool higher_is_better, const char* description) {
  return {name, unit, higher_is_better, true, Aggregation::kNone, nullptr, nullptr, 1.0, 0.0, description};
}
/// A per-run field whose suite metric is its mean over runs.
constexpr MetricDecl MeanField(const char* name, const char* unit, bool higher_is_better, const char* description) {
  return {name, unit, higher_is_better, true, Aggregation::kMean, nullptr, nullptr, 1.0, 0.0, description};
}
/// A per-run ratio whose suite metric pools numerators and denominators over runs.
constexpr MetricDecl PooledField(const char* name, const char* unit, bool higher_is_better, const MetricDecl* num,
                                 const MetricDecl* den, double scale, const char* description) {
  return {name, unit, higher_is_better, true, Aggregation::kPooled, num, den, scale, 0.0, description};
}
/// A suite metric only, derived from a per-run field.
constexpr MetricDecl Suite(const char* name, const char* unit, bool higher_is_better, Aggregation aggregation,
                           const MetricDecl* source, double threshold, const char* description) {
  return {name, unit, higher_is_better, false, aggregation, source, nullptr, 1.0, threshold, description};
}

// --- Per-run fields of ClosedLoopMetrics::ToJson (metrics/closed_loop.h) ---
inline constexpr MetricDecl kCollisions = Field("collisions", "-", false, "every collision event (CollisionEvent::ToJson)");
inline constexpr MetricDecl kCollisionCount = Field("collision_count", "count", false, "collision events, all kinds");
inline constexpr MetricDecl kAtFaultCollisions = MeanField("at_fault_collisions", "count", false, "at-fault collision events");
inline constexpr MetricDecl kAtFaultPedestrianCollisions =
    Field("at_fault_pedestrian_collisions", "count", false, "at-fault events with a pedestrian");
inline constexpr MetricDecl kAtFaultVehicleCollisions =
    Field("at_fault_vehicle_collisions", "count", false, "at-fault events with a vehicle or two-wheeler");
inline constexpr MetricDecl kAtFaultStaticCollisions =
    Field("at_fault_static_collisions", "count", false, "at-fault events with a static prop");
inline constexpr MetricDecl kDistanceDriven = MeanField("distance_driven_m", "m", true, "path length of the rear axle");
inline constexpr MetricDecl kAtFaultCollisionsPer100km =
    PooledField("at_fault_collisions_per_100km", "1/100 km", false, &kAtFaultCollisions, &kDistanceDriven, 1e5,
                "at-fault collisions per 100 km driven");
inline constexpr MetricDecl kOffroad = Field("offroad", "bool", false, "at least one off-road episode (> 0.5 s)");
inline constexpr MetricDecl kOffroadEvents = Field("offroad_events", "count", false, "off-road episodes longer than 0.5 s");
inline constexpr MetricDecl kOffroadTime = Field("offroad_time_s", "s", false, "time with a corner off the drivable area");
inline constexpr MetricDecl kRouteLength = Field("route_length_m", "m", false, "length of the route");
inline constexpr MetricDecl kProgress = MeanField("progress_m", "m", true, "progress along the route");
inline constexpr MetricDecl kProgressRatio = MeanField("progress_ratio", "ratio", true, "progress over the expert's");
inline constexpr MetricDecl kRouteCompletion = MeanField("route_completion", "fraction", true, "share of the route driven");
inline constexpr MetricDecl kRedLightViolations = MeanField("red_light_violations", "count", false, "red lights run");
inline constexpr MetricDecl kMinTtc = Field("min_ttc_s", "s", true, "smallest time to collision (null: never on a collision course)");
inline constexpr MetricDecl kComfortable = Field("comfortable", "bool", true, "within nuPlan's comfort bounds");
inline constexpr MetricDecl kMaxAbsAccel = Field("max_abs_accel_mps2", "m/s^2", false, "largest |smoothed acceleration|");
inline constexpr MetricDecl kMaxAbsJerk = Field("max_abs_jerk_mps3", "m/s^3", false, "largest |jerk|");
inline constexpr MetricDecl kMaxAbsYawRate = Field("max_abs_yaw_rate_rps", "rad/s", false, "largest |yaw rate|");
inline constexpr MetricDecl kAde = MeanField("ade_m", "m", false, "mean displacement from the expert's log");
inline constexpr MetricDecl kFde = MeanField("fde_m", "m", false, "displacement from the expert's log at the end");
inline constexpr MetricDecl kDecisions = Field("decisions", "count", true, "planner decisions (2 Hz)");
inline constexpr MetricDecl kGateRejections = Field("gate_rejections", "count", false, "decisions the gate rejected");
inline constexpr MetricDecl kGateRejectionRate = PooledField("gate_rejection_rate", "fraction", false, &kGateRejections,
                                                             &kDecisions, 1.0, "gate rejections per decision");
inline constexpr MetricDecl kGateRejectionReasons = Field("gate_rejection_reasons", "-", false, "rejections per reason");
inline constexpr MetricDecl kFallbackSuccesses = Field("fallback_successes", "count", true, "rejections the fallback solved");
inline constexpr MetricDecl kFallbackSuccessRate =
    PooledField("fallback_success_rate", "fraction", true, &kFallbackSuccesses, &kGateRejections, 1.0,
                "fallback successes per gate rejection");
inline constexpr MetricDecl kEmergencyStops = MeanField("emergency_stops", "count", false, "decisions ending in an emergency stop");
inline constexpr MetricDecl kDrivingScore = MeanField("driving_score", "fraction", true, "completion times infraction penalties");
inline constexpr MetricDecl kDuration = Field("duration_s", "s", false, "episode time simulated");

// --- Online occupancy scores of model runs (runner/decision_sensors.h, runner/episode.cc) ---
inline constexpr MetricDecl kOccupancySamples = Field("occupancy_samples", "count", true, "keyframes scored at t");
inline constexpr MetricDecl kOccupancyMiou = MeanField("occupancy_miou", "fraction", true, "mIoU at t (mask_camera)");
inline constexpr MetricDecl kOccupancyIou = MeanField("occupancy_iou", "fraction", true, "geometric IoU at t (mask_camera)");
inline constexpr MetricDecl kForecastSamples = Field("forecast_samples", "count", true, "keyframes whose forecasts were scored");
inline constexpr MetricDecl kForecastMiou1s = MeanField("forecast_miou_1s", "fraction", true, "forecast mIoU at +1 s");
inline constexpr MetricDecl kForecastMiou2s = MeanField("forecast_miou_2s", "fraction", true, "forecast mIoU at +2 s");
inline constexpr MetricDecl kForecastMiou3s = MeanField("forecast_miou_3s", "fraction", true, "forecast mIoU at +3 s");
inline constexpr MetricDecl kForecastMiouAvg = MeanField("forecast_miou_avg", "fraction", true, "mean of the three horizons");
inline constexpr MetricDecl kForecastIouAvg = Field("forecast_iou_avg", "fraction", true, "forecast IoU, mean of the horizons");
inline constexpr MetricDecl kOccupancy = Field("occupancy", "-", true, "the confusion matrix at t (per-class IoU)");
inline constexpr MetricDecl kForecast = Field("forecast", "-", true, "the per-horizon confusion matrices");
inline constexpr MetricDecl kModelFailures = MeanField("model_failures", "count", false, "decisions where the model failed");

// --- Suite metrics derived from a per-run field ---
inline constexpr MetricDecl kCollisionRate = Suite("collision_rate", "fraction", false, Aggregation::kAtLeastOne,
                                                   &kAtFaultCollisions, 0.0, "runs with >= 1 at-fault collision");
inline constexpr MetricDecl kOffroadRate =
    Suite("offroad_rate", "fraction", false, Aggregation::kMean, &kOffroad, 0.0, "runs that went off-road");
inline constexpr MetricDecl kComfortRate =
    Suite("comfort_rate", "fraction", true, Aggregation::kMean, &kComfortable, 0.0, "comfortable runs");
inline constexpr MetricDecl kTtcViolationRate = Suite("ttc_violation_rate", "fraction", false, Aggregation::kBelow,
                                                      &kMinTtc, 0.95, "runs with min TTC < 0.95 s (nuPlan's bound)");

/// Every metric, each once. The suite metrics (aggregation != kNone) in this
/// order are summary.json's metric order for the terminal table and
/// SuiteComparisonTable.
inline constexpr const MetricDecl* kCatalog[] = {
    &kCollisionRate, &kAtFaultCollisions, &kAtFaultCollisionsPer100km, &kOffroadRate, &kProgress, &kProgressRatio,
    &kRouteCompletion, &kRedLightViolations, &kComfortRate, &kTtcViolationRate, &kAde, &kFde, &kGateRejectionRate,
    &kFallbackSuccessRate, &kEmergencyStops, &kDrivingScore, &kDistanceDriven, &kOccupancyMiou, &kOccupancyIou,
    &kForecastMiou1s, &kForecastMiou2s, &kForecastMiou3s, &kForecastMiouAvg, &kModelFailures,
    // Per-run fields only.
    &kCollisions, &kCollisionCount, &kAtFaultPedestrianCollisions, &kAtFaultVehicleCollisions,
    &kAtFaultStaticCollisions, &kOffroad, &kOffroadEvents, &kOffroadTime, &kRouteLength, &kMinTtc, &kComfortable,
    &kMaxAbsAccel, &kMaxAbsJerk, &kMaxAbsYawRate, &kDecisions, &kGateRejections, &kGateRejectionReasons,
    &kFallbackSuccesses, &kDuration, &kOccupancySamples, &kForecastSamples, &kForecastIouAvg, &kOccupancy, &kForecast};

// --- Where each output shows which metrics, in its order ---

/// summary.csv's metric columns (per-run fields, as result.json has them).
inline constexpr const MetricDecl* kCsvColumns[] = {
    &kAtFaultCollisions, &kCollisionCount, &kDistanceDriven, &kAtFaultCollisionsPer100km, &kOffroad, &kOffroadTime,
    &kProgress, &kProgressRatio, &kRouteCompletion, &kRedLightViolations, &kMinTtc, &kComfortable, &kAde, &kFde,
    &kDecisions, &kGateRejections, &kFallbackSuccesses, &kEmergencyStops, &kDrivingScore, &kDuration};

/// A column of the terminal's per-run table (runner/summary.h): a suite
/// metric's per-run value (summary.json "runs"[].values).
struct TerminalColumn {
  const MetricDecl* metric;
  const char* header;
  int width;      ///< right-aligned, one space before
  int precision;  ///< digits after the point for non-integers
};
inline constexpr TerminalColumn kTerminalRunColumns[] = {{&kAtFaultCollisions, "collide", 8, 0},
                                                         {&kProgressRatio, "progress", 9, 2},
                                                         {&kRouteCompletion, "completion", 10, 2},
                                                         {&kDrivingScore, "score", 7, 2},
                                                         {&kAde, "ADE m", 8, 2}};

/// The terminal's per-scenario-type table: suite means (3 digits).
inline constexpr const MetricDecl* kTerminalByTypeColumns[] = {&kCollisionRate, &kRouteCompletion, &kDrivingScore};

/// report.html's run table (per-run fields).
inline constexpr const MetricDecl* kReportRunColumns[] = {
    &kAtFaultCollisions, &kOffroad,        &kRouteCompletion, &kProgress,        &kDrivingScore,
    &kGateRejections,    &kEmergencyStops, &kAde,             &kOccupancyMiou,   &kOccupancyIou,
    &kForecastMiou1s,    &kForecastMiou2s, &kForecastMiou3s};

/// The scenario page's key metrics (per-run fields present in result.json).
inline constexpr const MetricDecl* kScenarioKeyMetrics[] = {
    &kRouteCompletion, &kDrivingScore,   &kProgress,      &kDistanceDriven,    &kCollisionCount,
    &kAtFaultCollisions, &kOffroadEvents, &kRedLightViolations, &kMinTtc,       &kComfortable,
    &kAde,             &kFde,            &kDecisions,     &kGateRejections,    &kFallbackSuccesses,
    &kEmergencyStops,  &kOccupancyMiou,  &kOccupancyIou,  &kForecastMiouAvg};

/// `occloop check`'s metric when none is given.
inline constexpr const MetricDecl* kDefaultCheckMetric = &kCollisionRate;

}  // namespace metric

/// The suite metrics of metric::kCatalog, in its order.
const std::vector<const MetricDecl*>& SuiteMetrics();

/// The catalog entry named `name`; nullptr when there is none.
const MetricDecl* FindMetric(const char* name);

/// The per-run field a suite metric reads (its source, or itself).
inline const MetricDecl& SourceOf(const MetricDecl& d) { return d.source != nullptr ? *d.source : d; }

}  // namespace occloop
