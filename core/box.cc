#include "core/box.h"

#include <iomanip>
#include <sstream>

namespace occloop {

std::array<Vec2, 4> Box::Corners2() const {
  const Pose2 X(center.x(), center.y(), yaw);
  const double hl = 0.5 * length, hw = 0.5 * width;
  return {X * Vec2(hl, hw), X * Vec2(-hl, hw), X * Vec2(-hl, -hw), X * Vec2(hl, -hw)};
}

Box Box::TransformedBy(const Pose2& X_AB) const {
  Box out = *this;
  const Vec2 c = X_AB * Vec2(center.x(), center.y());
  out.center = Vec3(c.x(), c.y(), center.z());
  out.yaw = WrapAngle(yaw + X_AB.yaw);
  return out;
}

std::string Box::DebugString() const {
  std::ostringstream os;
  os << std::setprecision(17) << "Box{center=(" << center.x() << ", " << center.y() << ", " << center.z()
     << "), yaw=" << yaw << ", length=" << length << ", width=" << width << ", height=" << height << "}";
  return os.str();
}

Box EgoBox(const Pose2& X_WE) {
  Box b;
  const Vec2 c = X_WE * Vec2(kEgoRearAxleToCenter_m, 0.0);
  b.center = Vec3(c.x(), c.y(), 0.5 * kEgoHeight_m);
  b.yaw = X_WE.yaw;
  b.length = kEgoLength_m;
  b.width = kEgoWidth_m;
  b.height = kEgoHeight_m;
  return b;
}

}  // namespace occloop
