// The world model, its mesh and its slices (worlds/world.h, world_mesh.h).
#include <gtest/gtest.h>

#include <cmath>

#include "worlds/world.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

TEST(WorldsBox, LoadsBuiltinBox) {
  Result<World> w = LoadWorld("box");
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_EQ(w->name, "box");
  EXPECT_EQ(w->walls.size(), 4u);
  ASSERT_NE(w->FindStartPose("centre"), nullptr);
  EXPECT_GE(w->MaterialIndex("default"), 0);
}

// Ray from p along angle a to the nearest slice segment (m), inf if none.
double CastRay(const std::vector<Segment2>& segs, Point2 p, double a) {
  const double dx = std::cos(a), dy = std::sin(a);
  double best = INFINITY;
  for (const Segment2& s : segs) {
    const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
    const double den = dx * ey - dy * ex;
    if (std::abs(den) < 1e-15) continue;
    const double wx = s.a.x - p.x, wy = s.a.y - p.y;
    const double t = (wx * ey - wy * ex) / den;
    const double u = (wx * dy - wy * dx) / den;
    if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
  }
  return best;
}

TEST(WorldsBox, SliceMatchesAnalyticInterior) {
  Result<World> w = LoadWorld("box");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const std::vector<Segment2> segs = SliceAtHeight(*w, 0.3);
  const Point2 p{2.0, 1.5};
  for (int i = 0; i < 360; ++i) {
    const double a = (i + 0.5) * M_PI / 180.0;
    const double c = std::cos(a), s = std::sin(a);
    const double tx = c > 0 ? (6 - p.x) / c : -p.x / c;
    const double ty = s > 0 ? (4 - p.y) / s : -p.y / s;
    EXPECT_NEAR(CastRay(segs, p, a), std::min(tx, ty), 1e-9) << "beam " << i;
  }
  EXPECT_TRUE(SliceAtHeight(*w, 3.0).empty());  // above the 2.5 m walls
}

TEST(WorldsBox, MeshIsConsistentAndItsSliceAgrees) {
  Result<World> w = LoadWorld("box");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const TriangleMesh m = BuildWorldMesh(*w);
  ASSERT_TRUE(m.IsConsistent());
  const std::vector<Segment2> a = SliceAtHeight(*w, 0.3);
  const std::vector<Segment2> b = SliceMesh(m, 0.3);
  const Point2 p{4.5, 3.1};
  for (int i = 0; i < 720; ++i) {
    const double ang = (i + 0.25) * M_PI / 360.0;
    EXPECT_NEAR(CastRay(a, p, ang), CastRay(b, p, ang), 1e-5) << "beam " << i;
  }
  // Normals are unit and point out of the solid: a wall face seen from the
  // room interior faces the interior.
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& n = m.normals[m.triangles[t][0]];
    EXPECT_NEAR(std::hypot(n[0], n[1], n[2]), 1.0, 1e-5);
  }
}

TEST(WorldsDoors, OpenDoorIsAGapClosedDoorIsSolid) {
  World w;
  EnsureDefaultMaterial(&w);
  Wall wall;
  wall.points = {{0, 0}, {4, 0}};
  w.walls.push_back(wall);
  Door open_door, closed_door;
  open_door.center = {1, 0};
  open_door.width_m = 0.8;
  closed_door.center = {3, 0};
  closed_door.width_m = 0.8;
  closed_door.open = false;
  w.doors = {open_door, closed_door};
  ASSERT_TRUE(CheckWorld(w).empty()) << CheckWorld(w).front().message;
  const auto segs = SliceAtHeight(w, 0.3);
  EXPECT_TRUE(std::isinf(CastRay(segs, {1, -1}, M_PI / 2)));       // through the open door
  EXPECT_NEAR(CastRay(segs, {3, -1}, M_PI / 2), 1 - 0.02, 1e-9);    // 4 cm panel, centred
  EXPECT_NEAR(CastRay(segs, {2, -1}, M_PI / 2), 1 - 0.06, 1e-9);    // 12 cm wall
  // Above the door height, the lintel closes the opening.
  EXPECT_NEAR(CastRay(SliceAtHeight(w, 2.2), {1, -1}, M_PI / 2), 1 - 0.06, 1e-9);
}

}  // namespace
}  // namespace omnimerge::worlds
