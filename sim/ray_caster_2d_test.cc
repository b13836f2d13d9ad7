#include "sim/ray_caster_2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/rng.h"
#include "sim/simple_geometry.h"

namespace omnimerge::sim {
namespace {

// Random segments in a 20 x 20 m square (the oracle's input).
std::vector<worlds::Segment2> RandomSegments(uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<worlds::Segment2> s;
  for (int i = 0; i < n; ++i) {
    const Point2 a{rng.Uniform() * 20 - 10, rng.Uniform() * 20 - 10};
    const double len = 0.05 + 2 * rng.Uniform(), ang = 2 * std::numbers::pi * rng.Uniform();
    s.push_back({a, {a.x + len * std::cos(ang), a.y + len * std::sin(ang)}, i});
  }
  // Axis-aligned and grid-aligned ones too (cell boundaries at multiples of 0.5).
  s.push_back({{-3, 1.0}, {3, 1.0}, n});
  s.push_back({{2.5, -4}, {2.5, 4}, n + 1});
  return s;
}

void ExpectSame(const RayHit& got, const RayHit& want, const char* what) {
  ASSERT_EQ(got.hit(), want.hit()) << what;
  if (want.hit()) {
    EXPECT_NEAR(got.distance, want.distance, 1e-9) << what;
  }
}

TEST(SegmentGrid, CastRayMatchesBruteForce) {
  const SegmentGrid grid(RandomSegments(1, 300), {.cell_size_m = 0.5});
  Rng rng(2);
  for (int i = 0; i < 5000; ++i) {
    // Origins inside and outside the grid, all headings, several ranges.
    const Point2 o{rng.Uniform() * 30 - 15, rng.Uniform() * 30 - 15};
    const double h = 2 * std::numbers::pi * rng.Uniform() - std::numbers::pi;
    const double r = i % 3 == 0 ? 40.0 : 4.0 * rng.Uniform();
    ExpectSame(grid.CastRay(o, h, r), grid.CastRayBruteForce(o, h, r), "CastRay");
  }
  // Axis-parallel rays along cell boundaries.
  for (double h : {0.0, std::numbers::pi / 2, std::numbers::pi, -std::numbers::pi / 2}) {
    for (double y = -5; y <= 5; y += 0.5) {
      ExpectSame(grid.CastRay({-12, y}, h, 30), grid.CastRayBruteForce({-12, y}, h, 30), "axis");
      ExpectSame(grid.CastRay({y, y}, h, 30), grid.CastRayBruteForce({y, y}, h, 30), "axis2");
    }
  }
}

TEST(SegmentGrid, CastFanMatchesBruteForceForUrgAndFullCircleFans) {
  const SegmentGrid grid(RandomSegments(3, 400), {.cell_size_m = 0.5});
  Rng rng(4);
  const FanTable urg(-2.0862138, 2 * std::numbers::pi / 1024, 682);
  const FanTable full(-std::numbers::pi, 2 * std::numbers::pi / 360, 360);
  SegmentGrid::Scratch scratch;
  std::vector<RayHit> hits;
  for (int i = 0; i < 200; ++i) {
    const Pose2 X_WF{rng.Uniform() * 20 - 10, rng.Uniform() * 20 - 10,
                     2 * std::numbers::pi * rng.Uniform() - std::numbers::pi};
    const FanTable& fan = i % 2 ? urg : full;
    const double r = i % 4 == 0 ? 30.0 : 4.0;
    grid.CastFan(X_WF, fan, r, &scratch, &hits);
    ASSERT_EQ(static_cast<int>(hits.size()), fan.size());
    for (int k = 0; k < fan.size(); ++k) {
      const double h = X_WF.theta + fan.angle_min + k * fan.angle_increment;
      ExpectSame(hits[k], grid.CastRayBruteForce({X_WF.x, X_WF.y}, h, r), "CastFan");
    }
  }
}

TEST(SegmentGrid, BackFaceCullingChangesNothingFromFreeSpace) {
  // Oriented outlines (solid on the left): a room with two boxes inside.
  const std::vector<Box2> boxes = {{1, 1, 2, 1.5}, {-2, -1, -1.2, 0.3}};
  const auto segments = BoxRoomGeometry({-4, -3, 5, 3}, 2.5, boxes).slice(0.3);
  const SegmentGrid plain(segments), culled(segments, {.cull_back_faces = true});
  const FanTable urg(-2.0862138, 2 * std::numbers::pi / 1024, 682);
  Rng rng(8);
  SegmentGrid::Scratch scratch;
  std::vector<RayHit> hits;
  int tested = 0;
  while (tested < 100) {
    const Pose2 X_WF{rng.Uniform() * 9 - 4, rng.Uniform() * 6 - 3, 6.28 * rng.Uniform() - 3.14};
    bool inside = false;
    for (const Box2& b : boxes) inside |= X_WF.x >= b.x0 && X_WF.x <= b.x1 && X_WF.y >= b.y0 && X_WF.y <= b.y1;
    if (inside) continue;
    ++tested;
    culled.CastFan(X_WF, urg, 6.0, &scratch, &hits);
    for (int k = 0; k < urg.size(); ++k) {
      const double h = X_WF.theta + urg.angle_min + k * urg.angle_increment;
      ExpectSame(hits[k], plain.CastRayBruteForce({X_WF.x, X_WF.y}, h, 6.0), "culled fan");
      ExpectSame(culled.CastRay({X_WF.x, X_WF.y}, h, 6.0), plain.CastRay({X_WF.x, X_WF.y}, h, 6.0),
                 "culled ray");
    }
  }
}

TEST(SegmentGrid, IncidenceAndEmptyGrid) {
  const SegmentGrid grid({{{1, -1}, {1, 1}, 0}});
  const RayHit h = grid.CastRay({0, 0}, 0, 10);
  ASSERT_TRUE(h.hit());
  EXPECT_DOUBLE_EQ(h.distance, 1.0);
  EXPECT_NEAR(grid.IncidenceCos(h.segment, 0), 1.0, 1e-12);
  EXPECT_NEAR(grid.IncidenceCos(h.segment, std::numbers::pi / 3), 0.5, 1e-12);
  EXPECT_FALSE(grid.CastRay({0, 0}, std::numbers::pi, 10).hit());
  EXPECT_FALSE(grid.CastRay({0, 0}, 0, 0.5).hit());  // beyond max range
  const SegmentGrid empty;
  EXPECT_FALSE(empty.CastRay({0, 0}, 0, 10).hit());
}

}  // namespace
}  // namespace omnimerge::sim
