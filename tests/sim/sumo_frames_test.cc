#include "sim/sumo_frames.h"

#include <gtest/gtest.h>

#include "sim/traffic_sim.h"

namespace occloop {
namespace {

TEST(SumoFrames, EastHeadingVehicleCentreIsHalfALengthBehindTheFront) {
  // SUMO angle 90 deg = heading east; front bumper at (10, 2).
  const Box b = BoxFromSumoFront(10.0, 2.0, 90.0, 4.0, 1.8, 1.5);
  EXPECT_NEAR(b.center.x(), 8.0, 1e-12);
  EXPECT_NEAR(b.center.y(), 2.0, 1e-12);
  EXPECT_NEAR(b.center.z(), 0.75, 1e-12);
  EXPECT_NEAR(b.yaw, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(b.length, 4.0);
  EXPECT_DOUBLE_EQ(b.width, 1.8);
}

TEST(SumoFrames, NorthAndSouthWestHeadings) {
  // SUMO 0 deg = north: yaw +pi/2, the centre is south of the front.
  Box b = BoxFromSumoFront(0.0, 0.0, 0.0, 4.0, 2.0, 1.0);
  EXPECT_NEAR(b.yaw, kPi / 2, 1e-12);
  EXPECT_NEAR(b.center.x(), 0.0, 1e-12);
  EXPECT_NEAR(b.center.y(), -2.0, 1e-12);
  // SUMO 225 deg = south-west: yaw -3pi/4; centre 2 m back towards north-east.
  b = BoxFromSumoFront(0.0, 0.0, 225.0, 4.0, 2.0, 1.0);
  EXPECT_NEAR(b.yaw, -3 * kPi / 4, 1e-12);
  EXPECT_NEAR(b.center.x(), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(b.center.y(), std::sqrt(2.0), 1e-12);
}

TEST(SumoFrames, EgoRearAxleIsCentreOffsetPlusHalfLengthBehindFront) {
  // Ego heading east, front at (100, -4.8): rear axle 0.5 + 4.084/2 = 2.542 m behind.
  const Pose2 X = EgoPoseFromSumoFront(100.0, -4.8, 90.0);
  EXPECT_NEAR(X.x, 100.0 - 2.542, 1e-12);
  EXPECT_NEAR(X.y, -4.8, 1e-12);
  EXPECT_NEAR(X.yaw, 0.0, 1e-12);
  const Vec2 f = SumoFrontFromEgoPose(Pose2(1.0, 2.0, kPi / 2));
  EXPECT_NEAR(f.x(), 1.0, 1e-12);
  EXPECT_NEAR(f.y(), 2.0 + 2.542, 1e-12);
  // EgoBox centre agrees with BoxFromSumoFront for the ego's size.
  const Box from_front = BoxFromSumoFront(100.0, -4.8, 90.0, kEgoLength_m, kEgoWidth_m, kEgoHeight_m);
  const Box ego = EgoBox(X);
  EXPECT_NEAR((from_front.center - ego.center).norm(), 0.0, 1e-12);
}

TEST(SumoClasses, VehicleClassesMapToOcc3d) {
  EXPECT_EQ(Occ3dClassFromSumo("passenger", "car", ""), Occ3dClass::kCar);
  EXPECT_EQ(Occ3dClassFromSumo("truck", "t", ""), Occ3dClass::kTruck);
  EXPECT_EQ(Occ3dClassFromSumo("trailer", "semi", ""), Occ3dClass::kTrailer);
  EXPECT_EQ(Occ3dClassFromSumo("bus", "b", ""), Occ3dClass::kBus);
  EXPECT_EQ(Occ3dClassFromSumo("coach", "b", ""), Occ3dClass::kBus);
  EXPECT_EQ(Occ3dClassFromSumo("motorcycle", "m", ""), Occ3dClass::kMotorcycle);
  EXPECT_EQ(Occ3dClassFromSumo("moped", "m", ""), Occ3dClass::kMotorcycle);
  EXPECT_EQ(Occ3dClassFromSumo("bicycle", "bike", ""), Occ3dClass::kBicycle);
  EXPECT_EQ(Occ3dClassFromSumo("truck", "Construction_digger", ""), Occ3dClass::kConstructionVehicle);
  EXPECT_EQ(Occ3dClassFromSumo("passenger", "x", "construction_vehicle"), Occ3dClass::kConstructionVehicle);
  EXPECT_EQ(Occ3dClassFromSumo("delivery", "van", ""), Occ3dClass::kCar);
}

}  // namespace
}  // namespace occloop

namespace occloop {
namespace {

TEST(GroupWarnings, SameKindIsCountedOnceWithItsFirstExample) {
  const std::vector<std::string> in = {
      "Warning: Actuated phase 2 of tls 'J4' has no controlling detector.",
      "Warning: Vehicle 'v7' performs emergency braking on lane 'A0B0_0' with decel=9.0, wished=4.5, time=12.30.",
      "Warning: Actuated phase 3 of tls 'cluster_1_2' has no controlling detector.",
      "Warning: Actuated phase 0 of tls 'J9' has no controlling detector.",
      "Warning: Teleporting vehicle 'v3'; waited too long (jam), lane='B0C0_1', time=40.00.",
  };
  const std::vector<std::string> out = GroupWarnings(in);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0], in[0] + " (3 messages of this kind)");
  EXPECT_EQ(out[1], in[1]);
  EXPECT_EQ(out[2], in[4]);
  EXPECT_TRUE(GroupWarnings({}).empty());
}

}  // namespace
}  // namespace occloop
