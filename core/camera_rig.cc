#include "core/camera_rig.h"

#include <stdexcept>

namespace occloop {

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

PinholeIntrinsics PinholeIntrinsics::Scaled(int new_width, int new_height) const {
  if (new_width <= 0 || new_height <= 0 || width <= 0 || height <= 0) {
    throw std::invalid_argument("PinholeIntrinsics::Scaled needs positive sizes, got " + std::to_string(new_width) +
                                "x" + std::to_string(new_height) + " from " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  PinholeIntrinsics out;
  out.fx = fx * sx;
  out.fy = fy * sy;
  out.cx = cx * sx;
  out.cy = cy * sy;
  out.width = new_width;
  out.height = new_height;
  return out;
}

CameraRig CameraRig::Scaled(int width, int height) const {
  CameraRig out = *this;
  for (auto& c : out.cameras) c.intrinsics = c.intrinsics.Scaled(width, height);
  return out;
}

Eigen::Matrix3d CameraRotationInEgo(double yaw_rad, double pitch_rad) {
  // Camera axes expressed in a forward-looking ego-aligned frame:
  // x_C = -y_E (right), y_C = -z_E (down), z_C = +x_E (forward).
  Eigen::Matrix3d R_base;
  R_base.col(0) = Vec3(0, -1, 0);
  R_base.col(1) = Vec3(0, 0, -1);
  R_base.col(2) = Vec3(1, 0, 0);
  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(pitch_rad, Vec3::UnitY()).toRotationMatrix();
  return RotZ(yaw_rad) * pitch * R_base;
}

CameraRig NuScenesRig() {
  struct Row {
    const char* name;
    double x, y, z, yaw_deg, fx, cx, cy;
  };
  // Typical nuScenes calibrated_sensor values (scene-0061), rounded.
  const Row rows[] = {
      {"CAM_FRONT", 1.70, 0.02, 1.51, 0.0, 1266.4, 816.3, 491.5},
      {"CAM_FRONT_RIGHT", 1.55, -0.49, 1.50, -55.0, 1260.8, 807.9, 495.3},
      {"CAM_BACK_RIGHT", 1.03, -0.48, 1.56, -110.0, 1259.5, 807.3, 501.2},
      {"CAM_BACK", 0.03, 0.00, 1.57, 180.0, 809.2, 829.2, 481.8},
      {"CAM_BACK_LEFT", 1.04, 0.48, 1.56, 110.0, 1256.7, 792.1, 492.8},
      {"CAM_FRONT_LEFT", 1.52, 0.49, 1.51, 55.0, 1272.6, 826.6, 479.8},
  };
  CameraRig rig;
  for (const Row& r : rows) {
    CameraSpec c;
    c.name = r.name;
    c.intrinsics = {r.fx, r.fx, r.cx, r.cy, 1600, 900};
    c.X_EC = Isometry3::Identity();
    c.X_EC.linear() = CameraRotationInEgo(r.yaw_deg * kPi / 180.0);
    c.X_EC.translation() = Vec3(r.x, r.y, r.z);
    rig.cameras.push_back(c);
  }
  return rig;
}

Isometry3 LidarTopInEgo() {
  Isometry3 X = Isometry3::Identity();
  X.translation() = Vec3(0.94, 0.0, 1.84);
  return X;
}

}  // namespace occloop
