// 1,000-run statistical test of the odometry error model (seed 000), through
// the whole simulated robot: drift statistics against the analytic variances
// in sim/odometry_model.h, with tolerances from the sampling distribution.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/odometry_model.h"
#include "sim/simple_geometry.h"
#include "sim/sim_robot.h"

namespace omnimerge::sim {
namespace {

constexpr int kRuns = 1000;

// Two-sided bounds on s^2 / sigma^2 for n samples at about 1e-4 false alarm
// (z = 3.9), from the chi-square distribution of (n - 1) s^2 / sigma^2 via
// the Wilson-Hilferty approximation.
std::pair<double, double> VarianceRatioBounds(int n) {
  const double k = n - 1, z = 3.9, a = 2.0 / (9 * k);
  return {std::pow(1 - a - z * std::sqrt(a), 3), std::pow(1 - a + z * std::sqrt(a), 3)};
}

struct Stats {
  double sum = 0, sum2 = 0;
  int n = 0;
  void Add(double x) { sum += x, sum2 += x * x, ++n; }
  double mean() const { return sum / n; }
  double var() const { return (sum2 - n * mean() * mean()) / (n - 1); }
};

void ExpectVariance(const Stats& s, double expected, const char* what) {
  const auto [lo, hi] = VarianceRatioBounds(s.n);
  EXPECT_GT(s.var() / expected, lo) << what << ": sample " << s.var() << " vs " << expected;
  EXPECT_LT(s.var() / expected, hi) << what << ": sample " << s.var() << " vs " << expected;
  EXPECT_NEAR(s.mean(), 0.0, 4 * std::sqrt(expected / s.n)) << what << " mean";
}

std::shared_ptr<const SimModel> Open(const SimOptions& base) {
  SimOptions o = base;
  o.lasers = false;
  auto m = SimModel::Create(BoxRoomGeometry({-50, -50, 50, 50}), RobotDescription{}, o);
  OM_CHECK(m.ok());
  return *m;
}

TEST(OdometryModel, StraightRunDriftMatchesTheConfiguredWheelNoise) {
  // Cruise at 1 m/s for 2 s (already at speed, so every step is alike).
  const SimOptions options{.odometry = {.sigma_left = 0.006, .sigma_right = 0.004}};
  const double v = 1.0, b = RobotDescription{}.base.wheel_base_m;
  const int steps = 200;
  Stats along, lateral, heading;
  double D = 0;
  const auto model = Open(options);
  for (int run = 0; run < kRuns; ++run) {
    SimulatedRobot robot(model, {0, 0, 0}, 1000 + run);
    SimState s = robot.state();
    s.base.vx = s.base.v_ref = s.base.cmd_v = v;
    robot.SetState(s);
    for (int i = 0; i < steps; ++i) robot.Step();
    const Pose2 truth = robot.ground_truth();
    const Pose2 odo = robot.state().odometry.X_OB;
    along.Add(odo.x - truth.x);
    lateral.Add(odo.y - truth.y);
    heading.Add(NormalizeAngle(odo.theta - truth.theta));
    D = truth.x;
  }
  ASSERT_NEAR(D, v * steps * 0.01, 1e-3);
  const double q = 0.006 * 0.006 + 0.004 * 0.004;  // m^2 per m, both wheels
  ExpectVariance(along, q * D / 4, "along-track");
  ExpectVariance(heading, q * D / (b * b), "heading");
  // Lateral: y = (d / b) sum_k e_k (N - k + 1/2), e_k of variance q d.
  const double d = D / steps;
  double sum = 0;
  for (int k = 1; k <= steps; ++k) sum += (steps - k + 0.5) * (steps - k + 0.5);
  ExpectVariance(lateral, q * d * d * d / (b * b) * sum, "lateral");
}

TEST(OdometryModel, TurnOnTheSpotMatchesWheelPlusSeparationNoise) {
  const SimOptions options{.odometry = {.sigma_left = 0.005, .sigma_right = 0.005,
                                        .sigma_separation = 0.02}};
  const double w = 1.5, b = RobotDescription{}.base.wheel_base_m;
  const int steps = 200;  // 3 rad
  Stats heading;
  double A = 0;
  const auto model = Open(options);
  for (int run = 0; run < kRuns; ++run) {
    SimulatedRobot robot(model, {0, 0, 0}, 5000 + run);
    SimState s = robot.state();
    s.base.omega = s.base.w_ref = s.base.cmd_w = w;
    robot.SetState(s);
    double turned = 0;
    for (int i = 0; i < steps; ++i) {
      const double before = robot.ground_truth().theta;
      robot.Step();
      turned += NormalizeAngle(robot.ground_truth().theta - before);
    }
    heading.Add(NormalizeAngle(robot.state().odometry.X_OB.theta - robot.ground_truth().theta));
    A = turned;
  }
  ASSERT_NEAR(A, w * steps * 0.01, 1e-3);
  const double q = 2 * 0.005 * 0.005;
  ExpectVariance(heading, q * A / (2 * b) + 0.02 * 0.02 * A, "heading");
}

TEST(OdometryModel, SystematicBiasShowsAsTheAnalyticHeadingError) {
  const SimOptions options{.odometry = {.bias_left = 0.02, .noise = false}};
  SimulatedRobot robot(Open(options), {0, 0, 0});
  SimState s = robot.state();
  s.base.vx = s.base.v_ref = s.base.cmd_v = 1.0;
  robot.SetState(s);
  for (int i = 0; i < 100; ++i) robot.Step();
  // dtheta = (dR - 1.02 dL) / b per step, dL = dR = 1 m in total.
  EXPECT_NEAR(robot.state().odometry.X_OB.theta, -0.02 * 1.0 / 0.33, 1e-4);
}

// A separation 20 % over the effective one turns every heading increment
// 1 / 0.8 = 1.25 times too far, and the wheel distances the messages carry
// say so to a reader with the nominal separation; their mean (the travel)
// is untouched.
TEST(OdometryModel, SeparationBiasReachesTheReportedWheelDistances) {
  const OdometryNoise n{.bias_separation = -0.2, .noise = false};
  const double b = RobotDescription{}.base.wheel_base_m;
  OdometryState s;
  Rng rng(1);
  for (int i = 0; i < 50; ++i) AddWheelTravel(n, b, 0.003, 0.007, &rng, &s);  // 0.5 m, 0.2 / b rad
  const double turned = 50 * 0.004 / b;
  EXPECT_NEAR(s.X_OB.theta, 1.25 * turned, 1e-12);
  EXPECT_NEAR((s.right_m - s.left_m) / b, s.X_OB.theta, 1e-12);
  EXPECT_NEAR(0.5 * (s.left_m + s.right_m), 0.25, 1e-12);
}

}  // namespace
}  // namespace omnimerge::sim
