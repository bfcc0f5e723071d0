#include "planner/trajectory_projection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace occloop {
namespace {

// A straight trajectory along +x at a constant speed.
Trajectory Straight(double speed_mps) {
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) t.p_E[k] = Vec2(speed_mps * kKeyframeDt_s * (k + 1), 0.0);
  return t;
}

// A circle of the given curvature, tangent to +x at the origin, driven at a constant speed.
Trajectory Arc(double speed_mps, double curvature_per_m) {
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const double s = speed_mps * kKeyframeDt_s * (k + 1), phi = s * curvature_per_m;
    t.p_E[k] = Vec2(std::sin(phi) / curvature_per_m, (1.0 - std::cos(phi)) / curvature_per_m);
  }
  return t;
}

TEST(TrajectoryProjection, LeavesAFeasibleCandidateAsItIs) {
  const Trajectory t = Straight(8.0);
  const ProjectionResult r = ProjectToKinematicLimits(t, 8.0, GateConfig{});
  EXPECT_FALSE(r.changed);
  for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_EQ(r.trajectory.p_E[k], t.p_E[k]);
}

TEST(TrajectoryProjection, LimitsTheFirstSegmentsAccelerationFromTheCurrentSpeed) {
  const GateConfig limits;
  // From rest to 4 m/s in the first 0.5 s: the gate's first acceleration is
  // (4 - 0) / 0.25 s = 16 m/s^2 > 4.
  const Trajectory t = Straight(4.0);
  ASSERT_FALSE(SafetyGate(limits).CheckKinematics(t, 0.0).passed);
  const ProjectionResult r = ProjectToKinematicLimits(t, 0.0, limits);
  ASSERT_TRUE(r.changed);
  EXPECT_TRUE(SafetyGate(limits).CheckKinematics(r.trajectory, 0.0).passed);
  // Hand value: v_1 = 0 + 0.98 * 4 m/s^2 * 0.25 s = 0.98 m/s, so p_1 = 0.49 m on the x axis.
  EXPECT_NEAR(r.trajectory.p_E[0].x(), 0.49, 1e-12);
  for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_NEAR(r.trajectory.p_E[k].y(), 0.0, 1e-12);
  // Still accelerating towards the planned speed, never beyond it.
  for (int k = 1; k < kHorizonWaypoints; ++k) {
    const double seg = (r.trajectory.p_E[k] - r.trajectory.p_E[k - 1]).norm();
    EXPECT_GE(seg, (r.trajectory.p_E[0]).norm() - 1e-12);
    EXPECT_LE(seg, 4.0 * kKeyframeDt_s + 1e-12);
  }
}

// The direction of segment k (from p_(k-1), the origin for k = 0, to p_k).
double SegmentHeading(const Trajectory& t, int k) {
  const Vec2 d = t.p_E[k] - (k == 0 ? Vec2::Zero() : t.p_E[k - 1]);
  return std::atan2(d.y(), d.x());
}

TEST(TrajectoryProjection, RetimesAlongTheCandidatesOwnPath) {
  const GateConfig limits;
  // A gentle left arc (0.05 /m) at 6 m/s, planned from 2 m/s: the first
  // acceleration is (6 - 2) / 0.25 s = 16 m/s^2.
  const Trajectory t = Arc(6.0, 0.05);
  ASSERT_FALSE(SafetyGate(limits).CheckKinematics(t, 2.0).passed);
  const ProjectionResult r = ProjectToKinematicLimits(t, 2.0, limits);
  ASSERT_TRUE(r.changed);
  EXPECT_TRUE(SafetyGate(limits).CheckKinematics(r.trajectory, 2.0).passed);
  for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_NEAR(SegmentHeading(r.trajectory, k), SegmentHeading(t, k), 1e-12);
  // Hand value: v_1 = 2 + 0.98 * 4 * 0.25 = 2.98 m/s, a first segment of 1.49 m.
  EXPECT_NEAR(r.trajectory.p_E[0].norm(), 1.49, 1e-12);
}

TEST(TrajectoryProjection, LeavesATurnTooTightForTheCurvatureLimitToTheGate) {
  const GateConfig limits;  // 0.2 /m
  const Trajectory t = Arc(3.0, 0.25);
  ASSERT_FALSE(SafetyGate(limits).CheckKinematics(t, 3.0).passed);
  const ProjectionResult r = ProjectToKinematicLimits(t, 3.0, limits);
  EXPECT_FALSE(r.changed);
  for (int k = 0; k < kHorizonWaypoints; ++k) EXPECT_EQ(r.trajectory.p_E[k], t.p_E[k]);
}

TEST(TrajectoryProjection, ReturnsANonFiniteCandidateUnchangedForTheGateToReject) {
  Trajectory t = Straight(4.0);
  t.p_E[2].x() = std::numeric_limits<double>::quiet_NaN();
  const ProjectionResult r = ProjectToKinematicLimits(t, 0.0, GateConfig{});
  EXPECT_FALSE(r.changed);
  EXPECT_TRUE(std::isnan(r.trajectory.p_E[2].x()));
}

TEST(TrajectoryProjection, RejectsInvalidLimits) {
  GateConfig limits;
  limits.max_accel_mps2 = -1.0;
  EXPECT_THROW(ProjectToKinematicLimits(Straight(4.0), 0.0, limits), std::invalid_argument);
}

}  // namespace
}  // namespace occloop
