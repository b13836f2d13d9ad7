// URG-04LX model against an analytic box room, and the 2D path against Bullet.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/simple_geometry.h"
#include "sim/sim_robot.h"

namespace omnimerge::sim {
namespace {

constexpr Box2 kRoom{-1.0, -1.5, 6.0, 1.5};  // 7 x 3 m: far walls beyond the 4 m range

// Distance from p along (dx, dy) to the inside of the box room.
double AnalyticDistance(double px, double py, double dx, double dy, double* cos_inc) {
  double best = std::numeric_limits<double>::infinity();
  auto wall = [&](double t, double c) {
    if (t > 0 && t < best) best = t, *cos_inc = c;
  };
  if (dx > 0) wall((kRoom.x1 - px) / dx, std::abs(dx));
  if (dx < 0) wall((kRoom.x0 - px) / dx, std::abs(dx));
  if (dy > 0) wall((kRoom.y1 - py) / dy, std::abs(dy));
  if (dy < 0) wall((kRoom.y0 - py) / dy, std::abs(dy));
  return best;
}

std::shared_ptr<const SimModel> Model(const SimOptions& options) {
  auto m = SimModel::Create(BoxRoomGeometry(kRoom), RobotDescription{}, options);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *m;
}

TEST(Urg04lx, GeometryIsTheDatasheets) {
  const UrgOptions o;
  EXPECT_EQ(o.beams(), 682);
  EXPECT_DOUBLE_EQ(o.angle_increment() * 180 / std::numbers::pi, 0.3515625);
  // Beam of step 384 (index 340) looks along the laser's x axis.
  EXPECT_NEAR(o.angle_min() + (384 - 44) * o.angle_increment(), 0.0, 1e-15);
  EXPECT_NEAR(o.angle_min() * 180 / std::numbers::pi, -119.53125, 1e-12);
}

TEST(Urg04lx, BoxRoomEveryBeamWithin3SigmaAndNoReturnExactlyOutOfRange) {
  SimOptions options{.seed = 11};
  auto model = Model(options);
  const UrgOptions& u = options.laser;
  const double min_strength = std::cos(u.max_incidence_deg * std::numbers::pi / 180);
  int out_of_range = 0, grazing = 0, checked = 0;
  for (const Pose2& pose : {Pose2{0.5, 0.2, 0.3}, Pose2{2.0, -0.4, -2.5}, Pose2{1.0, 0.0, 0.0},
                            Pose2{2.5, -1.25, 0.05}}) {
    SimulatedRobot robot(model, pose);
    for (int i = 0; i < 2; ++i) {
      const LaserScan scan = robot.SimulateScan(i);
      ASSERT_EQ(scan.ranges.size(), 682u);
      const Pose2 X_WL = pose * robot.model().lasers()[i].X_BL;
      for (size_t k = 0; k < scan.ranges.size(); ++k) {
        const double a = X_WL.theta + scan.BeamAngle(k);
        double cos_inc = 0;
        const double r = AnalyticDistance(X_WL.x, X_WL.y, std::cos(a), std::sin(a), &cos_inc);
        const bool expect_none = r > u.range_max_m || cos_inc < min_strength;
        out_of_range += r > u.range_max_m;
        grazing += r <= u.range_max_m && cos_inc < min_strength;
        if (expect_none) {
          EXPECT_EQ(scan.ranges[k], LaserScan::kNoReturn) << "beam " << k << " r=" << r;
          continue;
        }
        ASSERT_TRUE(std::isfinite(scan.ranges[k])) << "beam " << k << " r=" << r;
        // 3 sigma of the configured noise, plus mm rounding and float storage.
        EXPECT_NEAR(scan.ranges[k], r, 3 * u.Sigma(r) + 0.0005 + 1e-6) << "beam " << k;
        ++checked;
      }
    }
  }
  EXPECT_GT(out_of_range, 100);  // the test exercises both cases
  EXPECT_GT(grazing, 0);
  EXPECT_GT(checked, 2000);
}

TEST(Urg04lx, NoiseStatisticsMatchTheConfiguredSigma) {
  // Sample standard deviation of (reading - truth) over many beams, against
  // the truncated-normal std sigma * sqrt(1 - 2 c phi(c) / (2 Phi(c) - 1)).
  SimOptions options{.seed = 5};
  options.laser.quantize_mm = false;
  auto model = Model(options);
  SimulatedRobot robot(model, {1.0, 0.0, 0.0});
  const Pose2 X_WL = robot.ground_truth() * robot.model().lasers()[0].X_BL;
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int s = 0; s < 40; ++s) {
    const LaserScan scan = robot.SimulateScan(0);
    for (size_t k = 0; k < scan.ranges.size(); ++k) {
      if (!std::isfinite(scan.ranges[k])) continue;
      const double a = X_WL.theta + scan.BeamAngle(k);
      double c;
      const double r = AnalyticDistance(X_WL.x, X_WL.y, std::cos(a), std::sin(a), &c);
      if (r + 0.1 > options.laser.range_max_m) continue;  // clamping zone
      const double z = (scan.ranges[k] - r) / options.laser.Sigma(r);
      sum += z, sum2 += z * z, ++n;
    }
  }
  const double c = 3.0;
  const double phi = std::exp(-0.5 * c * c) / std::sqrt(2 * std::numbers::pi);
  const double Phi2 = std::erf(c / std::sqrt(2.0));  // 2 Phi(c) - 1
  const double var = 1 - 2 * c * phi / Phi2;
  const double mean = sum / n, s2 = (sum2 - n * mean * mean) / (n - 1);
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(mean, 0.0, 4 * std::sqrt(var / n));
  EXPECT_NEAR(s2 / var, 1.0, 5 * std::sqrt(2.0 / (n - 1)) * 1.2);  // kurtosis of the truncated normal < normal
}

TEST(Urg04lx, BlackSurfacesAndTooCloseGiveNoReturn) {
  UrgOptions o;
  LaserScan scan;
  Rng rng(1);
  FillUrgScan(o, {{1.0, 1.0}, {1.0, 0.0}, {0.01, 1.0}, {4.0001, 1.0}, {3.9, 1.0}}, &rng, &scan);
  EXPECT_TRUE(std::isfinite(scan.ranges[0]));
  EXPECT_EQ(scan.ranges[1], LaserScan::kNoReturn);  // absorbing
  EXPECT_EQ(scan.ranges[2], LaserScan::kNoReturn);  // below 20 mm
  EXPECT_EQ(scan.ranges[3], LaserScan::kNoReturn);  // beyond the usable maximum
  EXPECT_LE(scan.ranges[4], 4.0f);                  // noise never reads beyond range_max
}

TEST(RayWorlds, TwoDimensionalAndBulletPathsAgreeWhenLevel) {
  auto model = Model({.seed = 3});
  for (const Pose2& pose : {Pose2{0.5, 0.2, 0.3}, Pose2{3.0, -0.7, 1.9}}) {
    SimulatedRobot robot(model, pose);
    for (int i = 0; i < 2; ++i) {
      std::vector<BeamTruth> a, b;
      robot.CastLaser(i, false, &a);
      robot.CastLaser(i, true, &b);
      ASSERT_EQ(a.size(), b.size());
      for (size_t k = 0; k < a.size(); ++k) {
        if (std::isfinite(a[k].distance) != std::isfinite(b[k].distance)) {
          // Only allowed right at the range limit (float rounding in Bullet).
          EXPECT_NEAR(std::min(a[k].distance, b[k].distance), 4.0, 1e-4) << k;
          continue;
        }
        if (!std::isfinite(a[k].distance)) continue;
        EXPECT_NEAR(a[k].distance, b[k].distance, 1e-4) << "laser " << i << " beam " << k;
        EXPECT_NEAR(a[k].strength, b[k].strength, 1e-4) << "laser " << i << " beam " << k;
      }
    }
  }
}

TEST(RayWorlds, TiltedBaseCastsIntoTheFloorAndWallsIn3D) {
  // Pitched 5 deg nose down: the front laser (0.30 m high) meets the floor at
  // about 0.30 / tan(5 deg) = 3.4 m ahead, before the wall 5.3 m away.
  auto model = Model({.seed = 3});
  SimulatedRobot robot(model, {0.5, 0.0, 0.0});
  const double pitch = 5 * std::numbers::pi / 180;
  robot.SetTilt(0, pitch);
  std::vector<BeamTruth> t;
  robot.CastLaser(0, true, &t);
  // Laser origin: base (0.5, 0, 0) + Ry(pitch) * (0.17, 0, 0.30).
  const double ox = 0.5 + 0.17 * std::cos(pitch) + 0.30 * std::sin(pitch);
  const double oz = -0.17 * std::sin(pitch) + 0.30 * std::cos(pitch);
  const int front = 340;
  EXPECT_NEAR(t[front].distance, oz / std::sin(pitch), 1e-3);
  // Pointing left (beam of +90 deg) stays level in the pitch plane: hits y = 1.5.
  const int left = front + 256;
  EXPECT_NEAR(t[left].distance, 1.5, 1e-3);
  (void)ox;
  // At 5 deg the floor is met at 85 deg incidence: too weak, no return.
  EXPECT_EQ(robot.SimulateScan(0).ranges[front], LaserScan::kNoReturn);
  // At 15 deg it returns, and SimulateScan takes the 3D path by itself.
  const double p15 = 15 * std::numbers::pi / 180;
  robot.SetTilt(0, p15);
  const double oz15 = -0.17 * std::sin(p15) + 0.30 * std::cos(p15);
  const double r15 = oz15 / std::sin(p15);
  EXPECT_NEAR(robot.SimulateScan(0).ranges[front], r15, 3 * 0.01 + 1e-3);
}

// With laser.sweep each beam is cast from where the base is at its time
// (stamp + k / (rate * steps_per_turn)), and the scan is delivered when its
// last beam is taken: driving at 0.5 m/s and turning at 0.8 rad/s, every
// exact reading is the room's distance from the laser at its beam's time,
// not at the stamp's (there a fifth or more of the beams are off by 5 mm).
TEST(Urg04lx, ASweepingScanCastsEachBeamWhereTheBaseIsAtItsTime) {
  SimOptions options{.seed = 3};
  options.laser.noise = false;
  options.laser.quantize_mm = false;
  options.laser.sweep = true;
  auto model = Model(options);
  ASSERT_EQ(model->sweep_steps(), 7);  // 681 beams x 97.66 us = 66.5 ms, delivered at the 7th 10 ms step
  struct Scans : SensorSink {
    const SimulatedRobot* robot = nullptr;
    std::vector<std::pair<Time, LaserScan>> got;  // delivery time, scan
    void AddScan(std::string_view id, const LaserScan& s) override {
      if (id == "laser_front") got.push_back({robot->Now(), s});
    }
    void AddImage(std::string_view, const OmniImage&) override {}
    void AddOdometry(const Odometry&) override {}
  } sink;
  SimulatedRobot robot(model, {0.0, -0.6, 0.0});
  sink.robot = &robot;
  ASSERT_TRUE(robot.base().Send({.linear_mps = 0.5, .angular_radps = 0.8}).ok());
  std::vector<Pose2> truth{robot.ground_truth()};  // per physics step
  while (robot.Now() < Time::FromSeconds(2.5)) {
    ASSERT_TRUE(robot.SpinUntil(robot.Now() + model->step(), sink).ok());
    truth.push_back(robot.ground_truth());
  }
  const Pose2 X_BL = model->lasers()[0].X_BL;
  int scans = 0;
  for (const auto& [delivered, scan] : sink.got) {
    EXPECT_EQ((delivered - scan.stamp).nanoseconds(), 70'000'000);
    EXPECT_FLOAT_EQ(scan.time_increment, static_cast<float>(0.1 / 1024));
    if (scan.stamp < Time::FromSeconds(1)) continue;  // the base at speed
    ++scans;
    int checked = 0, off_at_stamp = 0;
    const Pose2 X_WL0 = truth[scan.stamp.nanoseconds() / 10'000'000] * X_BL;
    for (size_t k = 0; k < scan.ranges.size(); ++k) {
      if (!std::isfinite(scan.ranges[k])) continue;
      const double u = (scan.stamp.seconds() + scan.BeamTime(k)) * 100;
      const size_t j = static_cast<size_t>(u);
      const double f = u - static_cast<double>(j);
      const Pose2 &a = truth[j], &b = truth[j + 1];
      const Pose2 X_WL = Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.theta + f * (b.theta - a.theta)} * X_BL;
      double c = 0;
      const double at = X_WL.theta + scan.BeamAngle(k), at0 = X_WL0.theta + scan.BeamAngle(k);
      const double r = AnalyticDistance(X_WL.x, X_WL.y, std::cos(at), std::sin(at), &c);
      const double r0 = AnalyticDistance(X_WL0.x, X_WL0.y, std::cos(at0), std::sin(at0), &c);
      EXPECT_NEAR(scan.ranges[k], r, 1e-4) << "beam " << k << " of the scan at " << scan.stamp.seconds();
      off_at_stamp += std::abs(scan.ranges[k] - r0) > 0.005;
      ++checked;
    }
    EXPECT_GT(checked, 400);
    EXPECT_GT(off_at_stamp, checked / 5);
  }
  EXPECT_GE(scans, 14);
  // A kidnap: the sweep's poses start again at the new pose, and a scan taken
  // at once casts every beam from there (none is interpolated from before).
  SimState kidnapped = robot.state();
  kidnapped.base.X_WB = {3.0, 0.5, 2.0};
  robot.SetState(kidnapped);
  ASSERT_EQ(robot.state().recent_X_WB, std::vector<Pose2>{kidnapped.base.X_WB});
  const LaserScan at_once = robot.SimulateScan(0);
  const Pose2 X_WL = kidnapped.base.X_WB * X_BL;
  int checked = 0;
  for (size_t k = 0; k < at_once.ranges.size(); ++k) {
    if (!std::isfinite(at_once.ranges[k])) continue;
    double c = 0;
    const double a = X_WL.theta + at_once.BeamAngle(k);
    EXPECT_NEAR(at_once.ranges[k], AnalyticDistance(X_WL.x, X_WL.y, std::cos(a), std::sin(a), &c), 1e-4) << k;
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

}  // namespace
}  // namespace omnimerge::sim
