// Oriented 3D boxes standing on the ground plane (yaw only), as nuScenes
// annotates agents: centre (box centre, not the ground contact point), yaw,
// and size length (along heading) x width x height.
#pragma once

#include <array>
#include <string>

#include "core/geometry.h"

namespace occloop {

struct Box {
  Vec3 center = Vec3::Zero();  ///< box centre in the frame the box is expressed in
  double yaw = 0.0;            ///< rad, counter-clockwise from the frame's x axis
  double length = 0.0;         ///< m, along the heading
  double width = 0.0;          ///< m
  double height = 0.0;         ///< m

  /// The footprint corners, counter-clockwise starting front-left.
  std::array<Vec2, 4> Corners2() const;
  /// The box's planar pose (centre, yaw).
  Pose2 pose2() const { return {center.x(), center.y(), yaw}; }
  /// Re-expresses a box given in frame B in frame A (planar transform, z kept).
  Box TransformedBy(const Pose2& X_AB) const;
  /// Full-precision description, pasteable into a test (FCL habit).
  std::string DebugString() const;
};

// ---- The ego vehicle: nuScenes' car (Renault Zoe) ----
constexpr double kEgoLength_m = 4.084;
constexpr double kEgoWidth_m = 1.85;
constexpr double kEgoHeight_m = 1.6;
/// The ego frame's origin is the rear-axle centre; the box centre lies this
/// far ahead of it (the figure ST-P3's collision protocol uses, docs/metrics.md).
constexpr double kEgoRearAxleToCenter_m = 0.5;
constexpr double kEgoWheelbase_m = 2.588;

/// The ego's box in world given the ego (rear-axle) pose X_WE.
Box EgoBox(const Pose2& X_WE);

}  // namespace occloop
