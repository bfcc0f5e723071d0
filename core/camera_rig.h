// The six-camera nuScenes rig as data (docs/architecture.md). Camera frames are OpenCV
// (x right, y down, z forward); X_EC is the camera pose in the ego frame.
#pragma once

#include <string>
#include <vector>

#include "core/geometry.h"

namespace occloop {

struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  Eigen::Matrix3d K() const;
  /// Intrinsics for the same camera at another resolution.
  PinholeIntrinsics Scaled(int new_width, int new_height) const;
};

struct CameraSpec {
  std::string name;  ///< "CAM_FRONT", ...
  PinholeIntrinsics intrinsics;
  Isometry3 X_EC = Isometry3::Identity();
};

struct CameraRig {
  std::vector<CameraSpec> cameras;
  /// The same rig with every camera's intrinsics scaled to width x height.
  CameraRig Scaled(int width, int height) const;
};

/// The nuScenes rig at 1600 x 900, cameras in the order CAM_FRONT,
/// CAM_FRONT_RIGHT, CAM_BACK_RIGHT, CAM_BACK, CAM_BACK_LEFT, CAM_FRONT_LEFT.
/// Extrinsics and focal lengths are those of a typical nuScenes calibration.
CameraRig NuScenesRig();

/// Rotation from a camera looking along ego +x (yawed by `yaw_rad` about ego z,
/// pitched down by `pitch_rad`) to the ego frame, for an OpenCV camera frame.
Eigen::Matrix3d CameraRotationInEgo(double yaw_rad, double pitch_rad = 0.0);

/// The simulated roof lidar (LIDAR_TOP) pose in the ego frame.
Isometry3 LidarTopInEgo();

}  // namespace occloop
