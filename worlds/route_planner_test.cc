#include "worlds/route_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "worlds/generator.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

double Clearance(const std::vector<Segment2>& segs, const Point2& p) {
  double best = 1e9;
  for (const Segment2& s : segs) best = std::min(best, DistanceToSegment(s, p));
  return best;
}

// Every point of the tour keeps the robot's radius from every solid: the
// waypoints come from free cells (clearance >= radius + margin at the cell
// centre) joined by straight runs that RDP kept within one cell of the free
// path, so the true clearance may fall short of radius + margin by at most
// one cell diagonal.
void ExpectTourClear(const World& w, const Tour& tour, const RoutePlannerOptions& o) {
  std::vector<Segment2> segs;
  for (double z : o.heights_m) {
    const std::vector<Segment2> s = SliceAtHeight(w, z);
    segs.insert(segs.end(), s.begin(), s.end());
  }
  const double floor_m = o.robot_radius_m + o.margin_m - o.cell_m * std::sqrt(2.0) - 1e-6;
  for (double s = 0; s <= tour.length_m; s += 0.05) {
    const Pose2 p = PointAlong(tour.waypoints, s);
    ASSERT_GE(Clearance(segs, {p.x, p.y}), floor_m) << w.name << " at s = " << s << " m (" << p.x << ", " << p.y << ")";
  }
  for (size_t i = 1; i < tour.waypoints.size(); ++i) {
    const double gap = std::hypot(tour.waypoints[i].x - tour.waypoints[i - 1].x,
                                  tour.waypoints[i].y - tour.waypoints[i - 1].y);
    EXPECT_LE(gap, o.waypoint_spacing_m + 1e-9);
  }
}

TEST(RoutePlanner, FloorTourVisitsEveryOpenRoomAndSkipsTheSealedLab) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const RoutePlannerOptions o;
  Result<Tour> tour = PlanTour(*w, {17.5, 4}, o);
  ASSERT_TRUE(tour.ok()) << tour.status().message();
  EXPECT_EQ(tour->unreachable, std::vector<std::string>{"high-voltage lab"});
  EXPECT_EQ(tour->regions.size(), w->regions.size() - 1);
  EXPECT_EQ(tour->regions.front(), "lab G10");  // the start's own region is nearest
  // The regions ReachableRegions (an independent flood fill) finds are the toured ones.
  std::vector<std::string> reachable = ReachableRegions(*w, {17.5, 4}, o.robot_radius_m + o.margin_m);
  std::vector<std::string> toured = tour->regions;
  std::sort(reachable.begin(), reachable.end());
  std::sort(toured.begin(), toured.end());
  EXPECT_EQ(toured, reachable);
  ExpectTourClear(*w, *tour, o);
}

TEST(RoutePlanner, GeneratedFloorsAreToured) {
  for (uint64_t seed : {3u, 11u, 29u}) {
    Result<World> w = LoadWorld("generated:" + std::to_string(seed));
    ASSERT_TRUE(w.ok()) << w.status().message();
    ASSERT_FALSE(w->start_poses.empty());
    const RoutePlannerOptions o;
    const Pose2 s = w->start_poses.front().X_WB;
    Result<Tour> tour = PlanTour(*w, {s.x, s.y}, o);
    ASSERT_TRUE(tour.ok()) << seed << ": " << tour.status().message();
    EXPECT_GE(tour->regions.size(), 2u) << seed;
    EXPECT_EQ(tour->regions.size() + tour->unreachable.size(), w->regions.size());
    ExpectTourClear(*w, *tour, o);
    // Same world, same tour.
    Result<Tour> again = PlanTour(*w, {s.x, s.y}, o);
    ASSERT_TRUE(again.ok());
    ASSERT_EQ(again->waypoints.size(), tour->waypoints.size());
    for (size_t i = 0; i < tour->waypoints.size(); ++i) {
      EXPECT_EQ(again->waypoints[i].x, tour->waypoints[i].x);
      EXPECT_EQ(again->waypoints[i].y, tour->waypoints[i].y);
    }
  }
}

TEST(RoutePlanner, StartInsideAWallIsAClearError) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok());
  Result<Tour> tour = PlanTour(*w, {12, 5}, RoutePlannerOptions{});  // the G15/G10 partition
  ASSERT_FALSE(tour.ok());
  EXPECT_NE(tour.status().message().find("not free"), std::string::npos) << tour.status().message();
  EXPECT_FALSE(LoadWorld("generated:x1").ok());
  EXPECT_FALSE(LoadWorld("generated:").ok());
}

TEST(Polyline, SubPolylineAndPointAlongAgree) {
  const std::vector<Point2> p{{0, 0}, {2, 0}, {2, 3}};
  EXPECT_DOUBLE_EQ(PolylineLength(p), 5);
  const Pose2 a = PointAlong(p, 3);
  EXPECT_DOUBLE_EQ(a.x, 2);
  EXPECT_DOUBLE_EQ(a.y, 1);
  EXPECT_NEAR(a.theta, M_PI / 2, 1e-12);
  const std::vector<Point2> sub = SubPolyline(p, 1, 4);
  ASSERT_EQ(sub.size(), 3u);
  EXPECT_DOUBLE_EQ(PolylineLength(sub), 3);
  EXPECT_DOUBLE_EQ(sub.front().x, 1);
  EXPECT_DOUBLE_EQ(sub.back().y, 2);
}

}  // namespace
}  // namespace omnimerge::worlds
