// libFuzzer target: the EKF SLAM (nav/slam/ekf_slam.h), with the options of
// a log's EKF alone, of the EKF that feeds the pose graph (then the graph
// too: nav/slam/pose_graph.h) or its defaults, fed a stream of
// odometry messages and scans built from arbitrary bytes, as a log, a robot
// or the simulator would feed it: stamps that repeat, go back or jump, wheel
// distances of any size (NaN included), one or two lasers, sweeping or not,
// scans of a 6 m x 4 m box room seen from the integrated pose (the tests'
// analytic room, nav/scan/testing/) or ranges of any value.
// Whatever comes in, the filter's state must stay finite and its covariance
// symmetric, and the graph's poses finite. Build and run with `make fuzz`.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

#include "nav/scan/testing/polygon_room.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/pose_graph.h"
#include "robot/differential_drive.h"

using omnimerge::Duration;
using omnimerge::LaserScan;
using omnimerge::Odometry;
using omnimerge::Pose2;
using omnimerge::Time;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace nav = omnimerge::nav;
  FuzzedDataProvider in(data, size);
  const int kind = in.ConsumeIntegralInRange<int>(0, 2);  // defaults, EKF alone, for the graph
  nav::EkfSlamOptions options = kind == 0 ? nav::EkfSlamOptions{} : nav::LaserLogSlamOptions(kind == 2);
  options.wait_for_odometry = in.ConsumeBool();
  if (in.ConsumeBool()) options.lasers = {"laser_front"};
  auto slam = nav::EkfSlam::Create(options);
  if (!slam.ok()) __builtin_trap();

  static const nav::testing::PolygonRoom kBox = nav::testing::Corridor(6, 4);
  Time t = Time::FromSeconds(100);
  Pose2 X_WB{0.5, 0.2, 0.1};  // the base in the room, integrated from the odometry fed
  Pose2 X_OB;                 // ... and as the odometry says
  for (int k = 0; k < 60 && in.remaining_bytes() > 0; ++k) {
    t += Duration::FromNanoseconds(in.ConsumeIntegralInRange<int64_t>(-50'000'000, 300'000'000));
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: {  // odometry: a small plausible step, or any two doubles
        Odometry o;
        o.stamp = t;
        if (in.ConsumeBool()) {
          o.left_m = in.ConsumeFloatingPointInRange<double>(-0.05, 0.1);
          o.right_m = in.ConsumeFloatingPointInRange<double>(-0.05, 0.1);
        } else {
          o.left_m = in.ConsumeFloatingPoint<double>();
          o.right_m = in.ConsumeFloatingPoint<double>();
        }
        const double ds = 0.5 * (o.left_m + o.right_m), dth = (o.right_m - o.left_m) / 0.33;
        if (std::isfinite(ds) && std::isfinite(dth) && std::fabs(ds) < 1 && std::fabs(dth) < 1) {
          const Pose2 step = omnimerge::MidHeadingStep(ds, dth);
          X_WB = X_WB * step;
          X_OB = X_OB * step;
        }
        o.X_OB = X_OB;
        slam->AddOdometry(o);
        break;
      }
      default: {  // a scan of one of the two lasers
        const bool rear = in.ConsumeIntegralInRange<int>(0, 3) == 0;
        LaserScan s;
        s.stamp = t;
        s.X_BL = rear ? Pose2{-0.1, 0, std::numbers::pi} : Pose2{0.1, 0, 0};
        s.angle_min = -2.086f;
        s.angle_increment = 0.0061359f;
        s.range_min = 0.02f;
        s.range_max = 5.6f;
        s.time_increment = in.ConsumeBool() ? 9.77e-5f : 0.f;
        const bool room = in.ConsumeIntegralInRange<int>(0, 7) != 0;
        s.ranges.resize(in.ConsumeBool() ? 682 : in.ConsumeIntegralInRange<size_t>(1, 700));
        const Pose2 X_WL = X_WB * s.X_BL;
        for (size_t i = 0; i < s.ranges.size(); ++i) {
          const float r = room ? static_cast<float>(kBox.Cast({X_WL.x, X_WL.y}, X_WL.theta + s.BeamAngle(i)))
                               : in.ConsumeFloatingPoint<float>();
          s.ranges[i] = std::isnan(r) || r < 0 || r > s.range_max ? LaserScan::kNoReturn : r;
        }
        slam->AddScan(rear ? "laser_rear" : "laser_front", s);
      }
    }
  }
  slam->EndOfInput();
  const Eigen::VectorXd x = slam->state();
  const Eigen::MatrixXd P = slam->covariance();
  if (!x.allFinite() || !P.allFinite()) __builtin_trap();
  if (!(P - P.transpose()).isZero(1e-6 * (1 + P.cwiseAbs().maxCoeff()))) __builtin_trap();
  if (kind == 2) {
    auto graph = nav::OptimizePoseGraph(*slam);
    if (graph.ok()) {
      for (const auto& p : graph->poses) {
        if (!p.pose.IsFinite()) __builtin_trap();
      }
    }
  }
  return 0;
}
