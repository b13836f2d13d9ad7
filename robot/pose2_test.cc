#include "robot/pose2.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace omnimerge {
namespace {

constexpr double kTol = 1e-12;
constexpr double kPi = std::numbers::pi;

void ExpectNear(const Pose2& a, const Pose2& b, double tol = kTol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(NormalizeAngle(a.theta - b.theta), 0.0, tol);
}

Pose2 RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(-10, 10), th(-kPi, kPi);
  return {xy(rng), xy(rng), th(rng)};
}

TEST(NormalizeAngle, WrapsIntoHalfOpenInterval) {
  EXPECT_NEAR(NormalizeAngle(3 * kPi), kPi, kTol);
  EXPECT_NEAR(NormalizeAngle(-kPi), kPi, kTol);
  EXPECT_NEAR(NormalizeAngle(-3 * kPi / 2), kPi / 2, kTol);
  EXPECT_NEAR(NormalizeAngle(0.25), 0.25, kTol);
  for (double a = -20; a < 20; a += 0.37) {
    const double n = NormalizeAngle(a);
    EXPECT_GT(n, -kPi);
    EXPECT_LE(n, kPi);
    EXPECT_NEAR(std::sin(n), std::sin(a), 1e-9);
    EXPECT_NEAR(std::cos(n), std::cos(a), 1e-9);
  }
}

TEST(Pose2, ComposeMatchesHandComputation) {
  const Pose2 X_AB{1, 2, kPi / 2};
  const Pose2 X_BC{3, 0, kPi / 2};
  // C is 3 m along B's x axis, which points along A's y axis.
  ExpectNear(X_AB * X_BC, {1, 5, kPi});
  const Point2 p_A = X_AB * Point2{1, 0};
  EXPECT_NEAR(p_A.x, 1, kTol);
  EXPECT_NEAR(p_A.y, 3, kTol);
}

TEST(Pose2, GroupAxiomsHoldOnRandomPoses) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 a = RandomPose(rng), b = RandomPose(rng), c = RandomPose(rng);
    ExpectNear((a * b) * c, a * (b * c), 1e-9);     // associativity
    ExpectNear(a * a.Inverse(), Pose2::Identity(), 1e-9);
    ExpectNear(a.Inverse() * a, Pose2::Identity(), 1e-9);
    ExpectNear(a * Pose2::Identity(), a, 1e-12);
    ExpectNear(a * a.Between(b), b, 1e-9);            // X_AB * X_BC = X_AC
    ExpectNear(a.Between(b), b.Between(a).Inverse(), 1e-9);
    // Points: (a * b) p = a (b p)
    const Point2 p{1.5, -0.5};
    const Point2 q1 = (a * b) * p, q2 = a * (b * p);
    EXPECT_NEAR(q1.x, q2.x, 1e-9);
    EXPECT_NEAR(q1.y, q2.y, 1e-9);
  }
}

TEST(Pose2, DistancesAndFiniteness) {
  EXPECT_NEAR(TranslationDistance({0, 0, 0}, {3, 4, 1}), 5, kTol);
  EXPECT_NEAR(RotationDistance({0, 0, kPi - 0.1}, {0, 0, -kPi + 0.1}), 0.2, 1e-12);
  EXPECT_TRUE(Pose2{}.IsFinite());
  EXPECT_FALSE((Pose2{std::nan(""), 0, 0}).IsFinite());
}

}  // namespace
}  // namespace omnimerge
