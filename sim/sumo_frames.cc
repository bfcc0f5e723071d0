#include "sim/sumo_frames.h"

namespace occloop {

Box BoxFromSumoFront(double front_x, double front_y, double sumo_angle_deg, double length_m, double width_m,
                     double height_m) {
  const double yaw = YawFromSumoAngleDeg(sumo_angle_deg);
  Box b;
  b.center = Vec3(front_x - 0.5 * length_m * std::cos(yaw), front_y - 0.5 * length_m * std::sin(yaw), 0.5 * height_m);
  b.yaw = yaw;
  b.length = length_m;
  b.width = width_m;
  b.height = height_m;
  return b;
}

Pose2 EgoPoseFromSumoFront(double front_x, double front_y, double sumo_angle_deg, double ego_length_m) {
  const double yaw = YawFromSumoAngleDeg(sumo_angle_deg);
  const double back = kEgoRearAxleToCenter_m + 0.5 * ego_length_m;
  return {front_x - back * std::cos(yaw), front_y - back * std::sin(yaw), yaw};
}

Vec2 SumoFrontFromEgoPose(const Pose2& X_WE, double ego_length_m) {
  return X_WE * Vec2(kEgoRearAxleToCenter_m + 0.5 * ego_length_m, 0.0);
}

}  // namespace occloop
