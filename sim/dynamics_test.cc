// Base dynamics: acceleration limits, no tunnelling, slip and stall on contact.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/simple_geometry.h"
#include "sim/sim_robot.h"

namespace omnimerge::sim {
namespace {

// A 10 x 4 m room: the east wall's inner face at x = 5.
std::shared_ptr<const SimModel> Room(SimOptions options = {}) {
  options.lasers = false;
  auto m = SimModel::Create(BoxRoomGeometry({-5, -2, 5, 2}), RobotDescription{}, options);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *m;
}

// Largest x any footprint corner reaches (m).
double FrontX(const Pose2& X_WB, const BaseSpec& b) {
  double best = -1e9;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      best = std::max(best, (X_WB * Point2{sx * b.length_m / 2, sy * b.width_m / 2}).x);
    }
  }
  return best;
}

TEST(BaseDynamics, AccelerationLimitAndTopSpeed) {
  auto model = Room();
  SimulatedRobot robot(model, {-4, 0, 0});
  ASSERT_TRUE(robot.base().Send({.linear_mps = 1e6}).ok());  // absurd: clamped to 1.2 m/s
  for (int i = 0; i < 50; ++i) robot.Step();                // 0.5 s at 1 m/s^2
  EXPECT_NEAR(robot.state().base.vx, 0.5, 0.011);
  EXPECT_NEAR(robot.ground_truth().x, -4 + 0.5 * 1.0 * 0.25, 0.01);
  for (int i = 0; i < 150; ++i) robot.Step();
  EXPECT_NEAR(robot.state().base.vx, 1.2, 1e-3);
  EXPECT_NEAR(robot.ground_truth().y, 0, 1e-4);
  EXPECT_FALSE(robot.state().base.slip_left || robot.state().base.slip_right);
}

TEST(BaseDynamics, NeverPassesThroughAWallAtMaximumOrAbsurdSpeed) {
  const BaseSpec b;
  for (double cmd : {1.2, 1e3, 1e9, -1e9}) {
    auto model = Room();
    SimulatedRobot robot(model, {3.5, 0.3, cmd > 0 ? 0.2 : 3.14159 - 0.2});
    ASSERT_TRUE(robot.base().Send({.linear_mps = std::abs(cmd), .angular_radps = cmd}).ok());
    for (int i = 0; i < 800; ++i) {
      robot.Step();
      ASSERT_LT(FrontX(robot.ground_truth(), b), 5.0 + 1e-3) << "cmd " << cmd << " step " << i;
    }
    EXPECT_TRUE(std::isfinite(robot.ground_truth().x));
  }
  // Continuous collision itself: the body thrown at 200 m/s (far beyond any
  // command) at a 0.1 m thick wall stops at its face.
  auto model = Room();
  SimulatedRobot robot(model, {0, 0, 0});
  SimState s = robot.state();
  s.base.vx = 200;
  robot.SetState(s);
  for (int i = 0; i < 20; ++i) {
    robot.Step();
    ASSERT_LT(FrontX(robot.ground_truth(), b), 5.0 + 1e-3) << "step " << i;
  }
}

TEST(BaseDynamics, PushingAWallSpinsTheWheelsSoOdometrySlips) {
  auto model = Room({.odometry = {.noise = false}});
  SimulatedRobot robot(model, {4.0, 0, 0});
  ASSERT_TRUE(robot.base().Send({.linear_mps = 0.5}).ok());
  for (int i = 0; i < 300; ++i) robot.Step();  // reaches the wall after ~1.5 s, pushes 1.5 s
  const double x_wall = robot.ground_truth().x;
  const double odo_wall = robot.state().odometry.X_OB.x;
  EXPECT_TRUE(robot.state().base.in_contact);
  for (int i = 0; i < 100; ++i) robot.Step();  // 1 s pushing
  EXPECT_TRUE(robot.state().base.slip_left && robot.state().base.slip_right);
  EXPECT_NEAR(robot.ground_truth().x, x_wall, 0.005);                 // the base stays put
  EXPECT_NEAR(robot.state().odometry.X_OB.x - odo_wall, 0.5, 0.01);   // the encoders count 0.5 m
}

TEST(BaseDynamics, WeakMotorsStallInsteadOfSlipping) {
  auto model = Room({.odometry = {.noise = false}, .dynamics = {.motor_max_force_n = 10}});
  SimulatedRobot robot(model, {4.0, 0, 0});
  ASSERT_TRUE(robot.base().Send({.linear_mps = 0.5}).ok());
  for (int i = 0; i < 300; ++i) robot.Step();
  const double odo = robot.state().odometry.X_OB.x;
  for (int i = 0; i < 100; ++i) robot.Step();
  EXPECT_TRUE(robot.state().base.stall_left && robot.state().base.stall_right);
  EXPECT_NEAR(robot.state().odometry.X_OB.x, odo, 0.005);  // a stalled wheel does not turn
}

TEST(BaseDynamics, NoiseFreeOdometryFollowsTheTruthInFreeMotion) {
  auto model = Room({.odometry = {.noise = false}});
  SimulatedRobot robot(model, {-3, 0, 0.5});
  ASSERT_TRUE(robot.base().Send({.linear_mps = 0.4, .angular_radps = 0.6}).ok());
  for (int i = 0; i < 500; ++i) robot.Step();
  const Pose2 truth = Pose2{-3, 0, 0.5}.Between(robot.ground_truth());
  const Pose2 odo = robot.state().odometry.X_OB;
  EXPECT_LT(TranslationDistance(truth, odo), 1e-4);
  EXPECT_LT(RotationDistance(truth, odo), 1e-4);
}

}  // namespace
}  // namespace omnimerge::sim
