// Routes through a world for the scenario harness and the synthetic dataset
// generator: a tour that visits every region a disc robot can reach, on a
// clearance grid of the world's solid slices.
//
// Method: occupancy grid of cell_m cells from the slices at the base's
// collision heights; each cell's clearance (m, distance to the nearest
// segment, capped at max_clearance_m); free = clearance >= robot_radius_m +
// margin_m. Each reachable region is represented by its free cell of largest
// clearance (its "centre"); the tour goes greedily to the nearest unvisited
// centre (path cost, Dijkstra) along paths that prefer clearance (step cost
// length * (1 + clearance_weight / clearance)), then is thinned to waypoints
// at most waypoint_spacing_m apart. Deterministic: ties break by cell index.
#pragma once

#include <string>
#include <vector>

#include "robot/options.h"
#include "robot/pose2.h"
#include "robot/status.h"
#include "worlds/world.h"

namespace omnimerge::worlds {

struct RoutePlannerOptions {
  double cell_m = 0.1;                 // m, grid cell
  double robot_radius_m = 0.26;        // m (Pioneer P3-DX half width)
  double margin_m = 0.1;               // m, kept free beyond the radius
  double max_clearance_m = 1.5;        // m, clearance above this counts as this
  double clearance_weight_m = 0.3;     // m, how strongly paths keep to the middle
  double waypoint_spacing_m = 0.8;     // m, largest gap between waypoints
  std::vector<double> heights_m = {0.05, 0.20};  // m, slices the base collides with

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("cell", cell_m, "m");
    v("robot_radius", robot_radius_m, "m");
    v("margin", margin_m, "m");
    v("max_clearance", max_clearance_m, "m");
    v("clearance_weight", clearance_weight_m, "m");
    v("waypoint_spacing", waypoint_spacing_m, "m");
    v("heights", heights_m, "m");
  }
};

struct Tour {
  std::vector<Point2> waypoints;        // m, in W, from the start
  std::vector<std::string> regions;     // in visiting order
  std::vector<std::string> unreachable; // regions with no reachable free cell
  double length_m = 0;                  // m, along the waypoints
};

// A tour from `start` (m, in W) through every reachable region. Fails when
// the start itself is not free.
Result<Tour> PlanTour(const World& world, const Point2& start, const RoutePlannerOptions& options = {});

// Point at arc length s (m, clamped) along a polyline, and the direction of
// travel there (rad, in W).
Pose2 PointAlong(const std::vector<Point2>& polyline, double s_m);
// The part of a polyline between arc lengths s0 and s1 (m), ends interpolated.
std::vector<Point2> SubPolyline(const std::vector<Point2>& polyline, double s0_m, double s1_m);
double PolylineLength(const std::vector<Point2>& polyline);

}  // namespace omnimerge::worlds
