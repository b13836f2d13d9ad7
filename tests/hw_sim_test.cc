// The whole laser path of a real robot, with the simulator standing in for
// the world: simulated URG-04LX scans -> URG emulator speaking SCIP 2.0 on a
// pseudo-terminal -> the real driver. What the driver delivers must equal what
// the simulator produced, within the 1 mm of the SCIP encoding, beam for beam,
// with the same beam geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>

#include "hw/urg_driver.h"
#include "hw/urg_emulator.h"
#include "sim/sim_robot.h"
#include "worlds/world_loader.h"

namespace omnimerge {
namespace {

TEST(HwSim, SimulatedScansThroughEmulatorAndDriverArriveUnchanged) {
  auto world = worlds::LoadWorld("floor");
  ASSERT_TRUE(world.ok()) << world.status().message();
  auto model = sim::SimModel::FromWorld(*world, RobotDescription{}, {.seed = 5});
  ASSERT_TRUE(model.ok()) << model.status().message();
  sim::SimulatedRobot robot(*model, Pose2{6, 5.8, 0.3});
  ASSERT_TRUE(robot.base().Send({Time(), 0.3, 0.2}).ok());

  std::mutex mu;
  std::map<int64_t, LaserScan> produced;  // emulator scan index -> simulated scan
  auto source = [&](int64_t index, double) {
    std::lock_guard<std::mutex> lock(mu);
    for (int k = 0; k < 5; ++k) robot.Step();  // the robot moves between scans
    LaserScan s = robot.SimulateScan(0);      // front laser
    produced[index] = s;
    return s.ranges;
  };
  hw::UrgEmulatorOptions eo;
  eo.scan_period_s = 0.02;
  auto emu = hw::UrgEmulator::Start(eo, source);
  ASSERT_TRUE(emu.ok()) << emu.status().message();
  hw::UrgOptions o;
  o.port = (*emu)->device_path();
  o.X_BL = {0.17, 0, 0};
  o.reply_timeout_s = 1.0;
  o.scan_timeout_s = 1.0;
  hw::UrgDriver driver(o);
  ASSERT_TRUE(driver.Connect().ok()) << driver.stats().last_error;

  int compared = 0;
  for (int n = 0; n < 12; ++n) {
    auto r = driver.ReadScan(Duration::FromSeconds(2));
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(r->has_value()) << "timed out";
    const LaserScan& got = **r;
    int64_t index = -1;
    for (const hw::SentScan& s : (*emu)->sent()) {
      if (s.timestamp_ms == driver.last_sensor_ms()) index = s.index;
    }
    ASSERT_GE(index, 0);
    std::lock_guard<std::mutex> lock(mu);
    const LaserScan& want = produced.at(index);
    ASSERT_EQ(got.ranges.size(), want.ranges.size());
    EXPECT_NEAR(got.angle_min, want.angle_min, 1e-6);
    EXPECT_NEAR(got.angle_increment, want.angle_increment, 1e-7);
    for (size_t i = 0; i < want.ranges.size(); ++i) {
      if (std::isinf(want.ranges[i])) {
        EXPECT_TRUE(std::isinf(got.ranges[i])) << "beam " << i;
      } else {
        EXPECT_NEAR(got.ranges[i], want.ranges[i], 0.0005 + 1e-6) << "beam " << i;  // mm encoding
      }
    }
    ++compared;
  }
  EXPECT_TRUE(driver.Stop().ok());
  EXPECT_EQ(compared, 12);
  EXPECT_EQ(driver.stats().corrupted, 0);
}

}  // namespace
}  // namespace omnimerge
