#include "robot/pose2.h"

#include <cstdio>
#include <numbers>

namespace omnimerge {

double NormalizeAngle(double angle) {
  if (!std::isfinite(angle)) return angle;
  constexpr double kTwoPi = 2 * std::numbers::pi;
  double a = std::fmod(angle, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

Pose2 Pose2::operator*(const Pose2& X_BC) const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {x + c * X_BC.x - s * X_BC.y, y + s * X_BC.x + c * X_BC.y,
          NormalizeAngle(theta + X_BC.theta)};
}

Point2 Pose2::operator*(const Point2& p_B) const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {x + c * p_B.x - s * p_B.y, y + s * p_B.x + c * p_B.y};
}

Pose2 Pose2::Inverse() const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {-c * x - s * y, s * x - c * y, NormalizeAngle(-theta)};
}

std::string Pose2::ToString() const {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.3f, %.3f, %.2f deg)", x, y,
                theta * 180.0 / std::numbers::pi);
  return buf;
}

double TranslationDistance(const Pose2& a, const Pose2& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

double RotationDistance(const Pose2& a, const Pose2& b) {
  return std::abs(NormalizeAngle(a.theta - b.theta));
}

}  // namespace omnimerge
