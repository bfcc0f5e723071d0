// Conversions between SUMO's vehicle reference (front-bumper centre, angle in
// degrees clockwise from north) and occloop's frames (box centre / rear axle,
// yaw counter-clockwise from east). docs/architecture.md: converted once, here.
#pragma once

#include "core/box.h"
#include "core/geometry.h"

namespace occloop {

/// The box of a SUMO vehicle or person whose front-bumper centre is at
/// (front_x, front_y) (world, m), heading sumo_angle_deg, with the given size.
/// The box centre lies length/2 behind the front bumper; z = height/2.
Box BoxFromSumoFront(double front_x, double front_y, double sumo_angle_deg, double length_m, double width_m,
                     double height_m);

/// The ego's rear-axle pose X_WE from SUMO's front-bumper position and angle,
/// for an ego of length ego_length_m (box centre kEgoRearAxleToCenter_m ahead
/// of the rear axle, front bumper a further length/2).
Pose2 EgoPoseFromSumoFront(double front_x, double front_y, double sumo_angle_deg, double ego_length_m = kEgoLength_m);

/// Inverse of EgoPoseFromSumoFront: SUMO's front-bumper point for X_WE.
Vec2 SumoFrontFromEgoPose(const Pose2& X_WE, double ego_length_m = kEgoLength_m);

}  // namespace occloop
