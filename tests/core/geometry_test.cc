#include "core/geometry.h"

#include <gtest/gtest.h>

#include "core/box.h"
#include "core/camera_rig.h"
#include "core/trajectory.h"

namespace occloop {
namespace {

TEST(Geometry, SumoAngleToYaw) {
  EXPECT_NEAR(YawFromSumoAngleDeg(0.0), kPi / 2, 1e-12);    // north
  EXPECT_NEAR(YawFromSumoAngleDeg(90.0), 0.0, 1e-12);       // east
  EXPECT_NEAR(YawFromSumoAngleDeg(180.0), -kPi / 2, 1e-12); // south
  EXPECT_NEAR(std::abs(YawFromSumoAngleDeg(270.0)), kPi, 1e-12);
  for (double a : {0.0, 33.0, 90.0, 181.0, 359.0}) EXPECT_NEAR(SumoAngleDegFromYaw(YawFromSumoAngleDeg(a)), a, 1e-9);
}

TEST(Geometry, PoseCompositionAndInverse) {
  const Pose2 X_WA(3.0, -2.0, 0.7), X_AB(1.0, 4.0, -1.9);
  const Pose2 X_WB = X_WA * X_AB;
  const Vec2 p_B(0.3, -0.8);
  const Vec2 a = X_WB * p_B, b = X_WA * (X_AB * p_B);
  EXPECT_NEAR((a - b).norm(), 0.0, 1e-12);
  const Pose2 I = X_WB * X_WB.Inverse();
  EXPECT_NEAR(I.x, 0.0, 1e-12);
  EXPECT_NEAR(I.y, 0.0, 1e-12);
  EXPECT_NEAR(I.yaw, 0.0, 1e-12);
  const Pose2 back = Pose2::FromIsometry3(X_WB.ToIsometry3(1.5));
  EXPECT_NEAR(back.yaw, X_WB.yaw, 1e-12);
}

TEST(Geometry, PolylineProjection) {
  const Polyline2 line({{0, 0}, {10, 0}, {10, 10}});
  EXPECT_DOUBLE_EQ(line.length_m(), 20.0);
  const auto pr = line.Project({5, 1});
  EXPECT_NEAR(pr.s_m, 5.0, 1e-12);
  EXPECT_NEAR(pr.lateral_m, 1.0, 1e-12);
  const auto pr2 = line.Project({11, 5});
  EXPECT_NEAR(pr2.s_m, 15.0, 1e-12);
  EXPECT_NEAR(pr2.lateral_m, -1.0, 1e-12);
  EXPECT_NEAR(line.HeadingAt(15.0), kPi / 2, 1e-12);
  EXPECT_THROW(Polyline2({{0, 0}}), std::invalid_argument);
}

TEST(Box, EgoBoxCentreAheadOfRearAxle) {
  const Box b = EgoBox(Pose2(10, 5, kPi / 2));
  EXPECT_NEAR(b.center.x(), 10.0, 1e-12);
  EXPECT_NEAR(b.center.y(), 5.0 + kEgoRearAxleToCenter_m, 1e-12);
  const auto c = b.Corners2();
  EXPECT_NEAR(c[0].y(), 5.5 + kEgoLength_m / 2, 1e-12);  // front-left is north-west
  EXPECT_NEAR(c[0].x(), 10.0 - kEgoWidth_m / 2, 1e-12);
}

TEST(CameraRig, FrontCameraLooksForward) {
  const CameraRig rig = NuScenesRig();
  ASSERT_EQ(rig.cameras.size(), 6u);
  EXPECT_EQ(rig.cameras[0].name, "CAM_FRONT");
  // The optical axis (camera z) points along ego +x for the front camera, -x for the back.
  const Vec3 z_front = rig.cameras[0].X_EC.linear().col(2);
  EXPECT_NEAR(z_front.x(), 1.0, 1e-12);
  const Vec3 z_back = rig.cameras[3].X_EC.linear().col(2);
  EXPECT_NEAR(z_back.x(), -1.0, 1e-12);
  // Camera y (down) is ego -z.
  EXPECT_NEAR(rig.cameras[1].X_EC.linear().col(1).z(), -1.0, 1e-12);
  const CameraRig small = rig.Scaled(800, 450);
  EXPECT_NEAR(small.cameras[0].intrinsics.fx, rig.cameras[0].intrinsics.fx / 2, 1e-12);
}

TEST(Trajectory, ConstantVelocityAndWorld) {
  const Trajectory t = ConstantVelocityTrajectory(10.0);
  EXPECT_NEAR(t.p_E[5].x(), 30.0, 1e-12);
  EXPECT_NEAR(t.PositionAt(0.25).x(), 2.5, 1e-12);
  const auto w = t.ToWorld(Pose2(1, 2, kPi / 2));
  EXPECT_NEAR(w[1].x, 1.0, 1e-12);
  EXPECT_NEAR(w[1].y, 12.0, 1e-12);
  EXPECT_NEAR(w[1].yaw, kPi / 2, 1e-12);
  const Trajectory turn = ConstantVelocityTrajectory(5.0, 0.2);
  EXPECT_GT(turn.p_E[5].y(), 0.0);
  EXPECT_NEAR(turn.p_E[5].norm(), 2 * 25.0 * std::sin(0.3), 1e-9);  // chord of the arc
}

}  // namespace
}  // namespace occloop
