// The time base shared by every part (docs/architecture.md, "Time").
#pragma once

#include <chrono>

namespace occloop {

constexpr double kSimStep_s = 0.1;         ///< simulation step
constexpr double kKeyframeDt_s = 0.5;      ///< keyframe / decision period (2 Hz)
constexpr int kStepsPerKeyframe = 5;       ///< simulation steps per decision
constexpr int kHorizonWaypoints = 6;       ///< 6 waypoints at 0.5 s = 3 s
constexpr double kHorizon_s = 3.0;
constexpr int kDefaultHistoryKeyframes = 1;

/// Step index -> time, exact for the 0.1 s grid (avoids accumulating float error).
inline double StepToTime(long step) { return static_cast<double>(step) * kSimStep_s; }
inline long TimeToStep(double t_s) { return static_cast<long>(t_s / kSimStep_s + 0.5); }

/// Wall-clock seconds since `t0` (for timing.json and logs; never for results).
inline double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace occloop
