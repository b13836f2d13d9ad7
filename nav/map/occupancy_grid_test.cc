#include "nav/map/occupancy_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace omnimerge::nav {
namespace {

// Exact 360-degree scan of the inside of an axis-aligned box [0,W] x [0,H].
LaserScan BoxScan(const Pose2& X_WB, double W, double H) {
  LaserScan s;
  s.angle_min = static_cast<float>(-std::numbers::pi);
  s.angle_increment = static_cast<float>(2 * std::numbers::pi / 720);
  s.range_max = 10;
  for (int i = 0; i < 720; ++i) {
    const double a = X_WB.theta + s.BeamAngle(i);
    const double dx = std::cos(a), dy = std::sin(a);
    double t = 1e9;
    if (dx > 1e-12) t = std::min(t, (W - X_WB.x) / dx);
    if (dx < -1e-12) t = std::min(t, -X_WB.x / dx);
    if (dy > 1e-12) t = std::min(t, (H - X_WB.y) / dy);
    if (dy < -1e-12) t = std::min(t, -X_WB.y / dy);
    s.ranges.push_back(static_cast<float>(t));
  }
  return s;
}

TEST(OccupancyGrid, WallsOccupiedInteriorFree) {
  GridOptions o;
  o.max_range_m = 8;
  const std::vector<Pose2> poses = {{2, 1.5, 0}, {4, 2.5, 1}, {3, 2, -2}};
  std::vector<LaserScan> scans;
  for (const Pose2& p : poses) scans.push_back(BoxScan(p, 6, 4));
  const OccupancyGrid g = OccupancyGrid::FromScans(poses, scans, o);
  // Interior points well inside are free, wall points occupied (within a cell).
  EXPECT_EQ(g.AtPoint(3.0, 2.0), OccupancyGrid::Cell::kFree);
  EXPECT_EQ(g.AtPoint(1.0, 1.0), OccupancyGrid::Cell::kFree);
  int occupied_on_wall = 0, checked = 0;
  for (double x = 0.5; x < 5.5; x += 0.25, ++checked) {
    occupied_on_wall += g.AtPoint(x, 4.0 + 0.01) == OccupancyGrid::Cell::kOccupied ||
                        g.AtPoint(x, 4.0 - 0.01) == OccupancyGrid::Cell::kOccupied;
  }
  EXPECT_GE(occupied_on_wall, checked - 1);
  EXPECT_EQ(g.AtPoint(3.0, 6.0), OccupancyGrid::Cell::kUnknown);  // outside the box
}

TEST(AcceptanceIndex, OneForIdenticalMapsAndFallsWithMisalignment) {
  GridOptions o;
  o.max_range_m = 8;
  const std::vector<Pose2> poses = {{2, 1.5, 0}, {4, 2.5, 1}};
  std::vector<LaserScan> scans;
  for (const Pose2& p : poses) scans.push_back(BoxScan(p, 6, 4));
  const OccupancyGrid truth = OccupancyGrid::FromScans(poses, scans, o);
  EXPECT_DOUBLE_EQ(CompareGrids(truth, truth).acceptance_index, 1.0);
  double previous = 1.0;
  int64_t disagree = 0;
  for (double shift : {0.1, 0.3, 0.6}) {
    std::vector<Pose2> wrong = poses;
    for (Pose2& p : wrong) p.x += shift;
    const OccupancyGrid est = OccupancyGrid::FromScans(wrong, scans, o);
    const MapAgreement m = CompareGrids(est, truth);
    EXPECT_LT(m.acceptance_index, previous) << shift;
    previous = m.acceptance_index;
    disagree = m.disagree;
  }
  // Shifted 0.6 m along x, the two 4 m walls at x = 0 and x = 6 (2 x 80
  // cells) land in the other map's free space: at least that many disagree.
  EXPECT_GE(disagree, 160);
}

// A box room seen from poses in one map, and scans of the same room posed in
// that map's frame: correctly posed, the beam ends land on the grid's walls
// (contradiction near 0, up to the one-cell tolerance and grazing beams);
// posed 1.5 m off, the near walls fall inside space the grid saw as free.
TEST(MapConsistency, NearZeroWhenPosedRightLargeWhenOff) {
  GridOptions o;
  o.max_range_m = 8;
  const std::vector<Pose2> poses = {{1.5, 1.0, 0}, {2.5, 1.2, 0.5}, {4.0, 1.0, 2.0}};
  std::vector<LaserScan> scans;
  for (const Pose2& p : poses) scans.push_back(BoxScan(p, 8, 4));
  const OccupancyGrid grid = OccupancyGrid::FromScans(poses, scans, o);
  // Scans from the north-west of the same room.
  const std::vector<Pose2> other = {{1.0, 3.2, 0.3}, {2.0, 3.0, -1.0}};
  std::vector<LaserScan> other_scans;
  for (const Pose2& p : other) other_scans.push_back(BoxScan(p, 8, 4));
  const MapConsistency right = CheckMapConsistency(grid, other, other_scans);
  EXPECT_GT(right.occupied_hits, 500);
  EXPECT_LT(right.contradiction, 0.02);
  // Shifted by 1.5 m along the room, the west wall falls in free space.
  std::vector<Pose2> shifted = other;
  for (Pose2& p : shifted) p.x += 1.5;
  const MapConsistency wrong = CheckMapConsistency(grid, shifted, other_scans);
  EXPECT_GT(wrong.contradiction, 0.1);
  EXPECT_GT(wrong.free_hits, 100);
  // Nothing on known space: no evidence either way.
  const MapConsistency none = CheckMapConsistency(grid, {{50, 50, 0}}, {other_scans[0]});
  EXPECT_EQ(none.occupied_hits + none.free_hits, 0);
  EXPECT_EQ(none.contradiction, 0);
}

TEST(GridOptions, RejectsNonsense) {
  EXPECT_FALSE((GridOptions{.resolution_m = 0}).Validate().ok());
  EXPECT_FALSE((GridOptions{.log_odds_miss = 0.1f}).Validate().ok());
  EXPECT_TRUE(GridOptions{}.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::nav
