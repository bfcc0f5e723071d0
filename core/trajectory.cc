#include "core/trajectory.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace occloop {

bool Trajectory::AllFinite() const {
  return std::all_of(p_E.begin(), p_E.end(), [](const Vec2& p) { return p.allFinite(); });
}

std::array<Pose2, kHorizonWaypoints> Trajectory::ToWorld(const Pose2& X_WE) const {
  std::array<Pose2, kHorizonWaypoints> out;
  Vec2 prev = Vec2::Zero();
  double heading_E = 0.0;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const Vec2 d = p_E[k] - prev;
    if (d.norm() > 1e-3) heading_E = std::atan2(d.y(), d.x());
    const Vec2 p_W = X_WE * p_E[k];
    out[k] = Pose2(p_W.x(), p_W.y(), WrapAngle(X_WE.yaw + heading_E));
    prev = p_E[k];
  }
  return out;
}

Vec2 Trajectory::PositionAt(double tau_s) const {
  tau_s = std::clamp(tau_s, 0.0, kHorizon_s);
  const double u = tau_s / kKeyframeDt_s;
  const int k = std::min(static_cast<int>(std::floor(u)), kHorizonWaypoints - 1);
  const Vec2 a = k == 0 ? Vec2::Zero() : p_E[k - 1];
  const Vec2 b = p_E[k];
  const double s = std::clamp(u - k, 0.0, 1.0);
  return a + s * (b - a);
}

std::string Trajectory::DebugString() const {
  std::ostringstream os;
  os << std::setprecision(17) << "Trajectory{";
  for (int k = 0; k < kHorizonWaypoints; ++k) os << (k ? ", " : "") << "(" << p_E[k].x() << ", " << p_E[k].y() << ")";
  os << "}";
  return os.str();
}

Trajectory ConstantVelocityTrajectory(double speed_mps, double yaw_rate_rps) {
  Trajectory t;
  for (int k = 0; k < kHorizonWaypoints; ++k) {
    const double tau = (k + 1) * kKeyframeDt_s;
    if (std::abs(yaw_rate_rps) < 1e-6) {
      t.p_E[k] = Vec2(speed_mps * tau, 0.0);
    } else {
      const double r = speed_mps / yaw_rate_rps;
      const double th = yaw_rate_rps * tau;
      t.p_E[k] = Vec2(r * std::sin(th), r * (1.0 - std::cos(th)));
    }
  }
  return t;
}

}  // namespace occloop
