#include "robot/differential_drive.h"

#include <gtest/gtest.h>

#include <numbers>

namespace omnimerge {
namespace {

// The pose after driving wheel distances (l, r) on one arc from X_OA.
Pose2 Drive(const Pose2& X_OA, double l, double r, double b) {
  const double s = (l + r) / 2, dth = (r - l) / b;
  const double chord = std::fabs(dth) < 1e-12 ? s : 2 * s / dth * std::sin(dth / 2);
  return X_OA * Pose2{chord * std::cos(dth / 2), chord * std::sin(dth / 2), dth};
}

TEST(WheelDistancesBetween, InvertsArcMotion) {
  const double b = 0.33;
  const Pose2 start{1.0, -2.0, 0.7};
  for (const auto& [l, r] : {std::pair{0.1, 0.1}, {0.05, 0.12}, {-0.08, -0.02}, {0.2, -0.2}, {0.3, 0.1}}) {
    const WheelDistances w = WheelDistancesBetween(start, Drive(start, l, r, b), b);
    EXPECT_NEAR(w.left_m, l, 1e-12) << l << " " << r;
    EXPECT_NEAR(w.right_m, r, 1e-12) << l << " " << r;
  }
}

TEST(WheelDistancesBetween, TurnOnTheSpotMovesTheWheelsOppositely) {
  const WheelDistances w = WheelDistancesBetween({0, 0, 0}, {0, 0, std::numbers::pi / 2}, 0.33);
  EXPECT_NEAR(w.left_m, -0.33 * std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(w.right_m, 0.33 * std::numbers::pi / 4, 1e-12);
}

}  // namespace
}  // namespace omnimerge
