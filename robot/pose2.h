// Planar rigid transform X_AB = (x, y, theta): frame B expressed in frame A.
//
// Composition follows the frame names: X_AC = X_AB * X_BC. theta is kept in
// (-pi, pi] after every operation.
#pragma once

#include <cmath>
#include <string>

namespace omnimerge {

// Wraps an angle to (-pi, pi]. rad -> rad.
double NormalizeAngle(double angle);

struct Point2 {
  double x = 0;  // m
  double y = 0;  // m
  bool operator==(const Point2&) const = default;
};

struct Pose2 {
  double x = 0;      // m, origin of B in A
  double y = 0;      // m
  double theta = 0;  // rad, heading of B's x axis in A, (-pi, pi]

  static Pose2 Identity() { return {}; }

  // X_AB * X_BC = X_AC.
  Pose2 operator*(const Pose2& X_BC) const;
  // X_AB * p_B = p_A.
  Point2 operator*(const Point2& p_B) const;
  // X_AB.Inverse() = X_BA.
  Pose2 Inverse() const;
  // X_AB.Between(X_AC) = X_BC (= X_AB^-1 * X_AC).
  Pose2 Between(const Pose2& X_AC) const { return Inverse() * X_AC; }

  bool IsFinite() const {
    return std::isfinite(x) && std::isfinite(y) && std::isfinite(theta);
  }
  bool operator==(const Pose2&) const = default;
  std::string ToString() const;  // "(x, y, theta_deg deg)"
};

// Translation distance |t| (m) and absolute rotation (rad) between two poses.
double TranslationDistance(const Pose2& a, const Pose2& b);
double RotationDistance(const Pose2& a, const Pose2& b);

}  // namespace omnimerge
