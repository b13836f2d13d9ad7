// The scenario harness's driver: follows a route of world-frame waypoints
// with pure pursuit on the simulator's ground truth, slows for turns, and
// stops and turns away when the front laser sees an obstacle too close.
// It stands in for the exploration of seed 000 (see app/scenario.h).
#pragma once

#include <vector>

#include "robot/measurements.h"

namespace omnimerge::app {

struct RouteDriverOptions {
  double cruise_mps = 0.4;          // m/s
  double lookahead_m = 0.6;         // m, pure-pursuit lookahead
  double waypoint_radius_m = 0.3;   // m, a waypoint counts as reached within this
  double max_angular_radps = 1.2;   // rad/s
  double stop_distance_m = 0.35;    // m, front clearance below which the robot turns in place
  int give_up_calls = 150;          // commands without 0.1 m of progress before a waypoint is skipped
};

class RouteDriver {
 public:
  RouteDriver(std::vector<Point2> route, bool loop, const RouteDriverOptions& options);
  // The command for ground-truth pose X_WB; `front_clearance_m` is the
  // smallest front-laser range within +-30 degrees (+inf when clear).
  VelocityCommand Command(const Pose2& X_WB, double front_clearance_m);
  // Skips ahead to the waypoint nearest p (for runs that start anywhere).
  void StartNearest(const Point2& p);
  bool Done() const { return next_ >= route_.size(); }
  size_t next_waypoint() const { return next_; }

 private:
  std::vector<Point2> route_;
  bool loop_;
  RouteDriverOptions o_;
  size_t next_ = 0;
  double best_distance_ = 1e18;  // m, closest approach to the current waypoint
  int calls_without_progress_ = 0;
  size_t skipped_ = 0;

 public:
  size_t skipped_waypoints() const { return skipped_; }
};

// Smallest finite range within +-half_width_rad of the laser's forward axis.
double FrontClearance(const LaserScan& scan, double half_width_rad);

}  // namespace omnimerge::app
