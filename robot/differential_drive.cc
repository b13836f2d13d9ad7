#include "robot/differential_drive.h"

#include <cmath>

namespace omnimerge {

WheelDistances WheelDistancesBetween(const Pose2& X_OA, const Pose2& X_OB, double wheel_base_m) {
  const double dth = NormalizeAngle(X_OB.theta - X_OA.theta);
  const double dx = X_OB.x - X_OA.x, dy = X_OB.y - X_OA.y;
  const double chord = std::hypot(dx, dy);
  const double half = 0.5 * dth;
  double arc = std::fabs(half) < 1e-9 ? chord : chord * half / std::sin(half);
  const double mid = X_OA.theta + half;
  if (dx * std::cos(mid) + dy * std::sin(mid) < 0) arc = -arc;
  return {arc - half * wheel_base_m, arc + half * wheel_base_m};
}

}  // namespace omnimerge
