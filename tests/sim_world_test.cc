// The simulator on the built-in worlds (sim + worlds layers together): the
// 2D slice path and the Bullet mesh path agree on real world geometry, back-
// face culling changes no beam, and a robot driving the floor never ends up
// inside a wall.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/sim_robot.h"
#include "worlds/world_loader.h"

namespace omnimerge {
namespace {

TEST(SimWorld, FloorSlicePathAgreesWithBulletMeshAndCulling) {
  Result<worlds::World> world = worlds::LoadWorld("floor");
  ASSERT_TRUE(world.ok()) << world.status().message();
  auto culled = sim::SimModel::FromWorld(*world, RobotDescription{}, {.seed = 1});
  auto plain = sim::SimModel::FromWorld(*world, RobotDescription{}, {.seed = 1, .cull_back_faces = false});
  ASSERT_TRUE(culled.ok() && plain.ok());
  int compared = 0;
  for (const worlds::NamedPose& p : world->start_poses) {
    sim::SimulatedRobot a(*culled, p.X_WB), b(*plain, p.X_WB);
    for (int i = 0; i < 2; ++i) {
      std::vector<sim::BeamTruth> t2, t2plain, t3;
      a.CastLaser(i, false, &t2);
      b.CastLaser(i, false, &t2plain);
      a.CastLaser(i, true, &t3);
      for (size_t k = 0; k < t2.size(); ++k) {
        EXPECT_EQ(t2[k].distance, t2plain[k].distance) << p.name << " laser " << i << " beam " << k;
        const bool f2 = std::isfinite(t2[k].distance), f3 = std::isfinite(t3[k].distance);
        if (f2 != f3) {  // only at the range limit
          EXPECT_NEAR(std::min(t2[k].distance, t3[k].distance), 4.0, 1e-3) << p.name << " beam " << k;
          continue;
        }
        if (!f2) continue;
        EXPECT_NEAR(t2[k].distance, t3[k].distance, 1e-3) << p.name << " laser " << i << " beam " << k;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 3000);
}

TEST(SimWorld, DrivingTheFloorIntoWallsStaysInFreeSpace) {
  Result<worlds::World> world = worlds::LoadWorld("floor");
  ASSERT_TRUE(world.ok());
  auto model = sim::SimModel::FromWorld(*world, RobotDescription{}, {.seed = 2, .lasers = false});
  ASSERT_TRUE(model.ok());
  const sim::SegmentGrid grid((*model)->collision());
  sim::SimulatedRobot robot(*model, world->FindStartPose("corridor")->X_WB);
  // Full speed with a slow turn: bounces along walls for 20 s.
  ASSERT_TRUE(robot.base().Send({.linear_mps = 1.2, .angular_radps = 0.3}).ok());
  const BaseSpec b;
  for (int i = 0; i < 2000; ++i) {
    const Pose2 before = robot.ground_truth();
    robot.Step();
    // The footprint centre never crosses a wall between two steps.
    const Pose2 after = robot.ground_truth();
    const double d = std::hypot(after.x - before.x, after.y - before.y);
    if (d > 0) {
      const sim::RayHit h = grid.CastRay({before.x, before.y}, std::atan2(after.y - before.y, after.x - before.x), d);
      ASSERT_FALSE(h.hit()) << "crossed a wall at step " << i << " " << before.ToString();
    }
  }
  (void)b;
}

}  // namespace
}  // namespace omnimerge
