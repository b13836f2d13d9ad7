// Real Hokuyo URG-04LX scans (shared/data/laser/urg04lx-demo.carmen.log, no
// odometry): consecutive scans must match and chain into a sane, smooth
// trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <variant>

#include "nav/scan/psm.h"
#include "robot/carmen_log.h"

namespace omnimerge::nav {
namespace {

TEST(SlamUrg, ConsecutiveRealScansMatchIntoASmoothTrajectory) {
  auto log = ReadCarmenLog(std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log");
  ASSERT_TRUE(log.ok()) << log.status().message();
  std::vector<PolarScan> scans;
  for (const LogRecord& r : log->records) {
    if (const auto* s = std::get_if<LaserScan>(&r.data)) {
      auto p = PrepareScan(*s, ScanPrepOptions{.max_range_m = 5.6});
      ASSERT_TRUE(p.ok());
      scans.push_back(std::move(p).value());
    }
  }
  ASSERT_GT(scans.size(), 250u);
  EXPECT_EQ(scans.front().size(), 681);
  const PolarScanMatcher psm;
  Pose2 velocity;  // constant-velocity guess (no odometry in this log)
  Pose2 pose;
  int ok = 0, jerky = 0;
  double path = 0, turn = 0;
  for (size_t i = 1; i < scans.size(); ++i) {
    const PsmMatch m = psm.Match(scans[i - 1], scans[i], velocity);
    if (!m.ok()) continue;
    ++ok;
    // Sane: a hand-pushed or slow robot moves < 15 cm and < 15 degrees per scan.
    EXPECT_LT(std::hypot(m.X_RC.x, m.X_RC.y), 0.15) << "scan " << i;
    EXPECT_LT(std::abs(m.X_RC.theta), 15 * std::numbers::pi / 180) << "scan " << i;
    // Smooth: the step changes little from one scan to the next.
    if (TranslationDistance(m.X_RC, velocity) > 0.03 ||
        RotationDistance(m.X_RC, velocity) > 3 * std::numbers::pi / 180) {
      ++jerky;
    }
    velocity = m.X_RC;
    pose = pose * m.X_RC;
    path += std::hypot(m.X_RC.x, m.X_RC.y);
    turn += std::abs(m.X_RC.theta);
  }
  const int steps = static_cast<int>(scans.size()) - 1;
  EXPECT_GE(ok, steps * 97 / 100);
  EXPECT_LE(jerky, steps * 5 / 100);
  EXPECT_TRUE(pose.IsFinite());
  // The recording moves (it is a scan-matcher demo), so the chain is not
  // stuck at the origin.
  EXPECT_GT(path + turn, 0.5) << "path " << path << " m, turn " << turn << " rad";
  std::printf("urg demo: %d/%d matched, %d jerky, path %.2f m, turn %.2f rad, end %s\n", ok, steps,
              jerky, path, turn, pose.ToString().c_str());
}

}  // namespace
}  // namespace omnimerge::nav
