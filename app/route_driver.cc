#include "app/route_driver.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omnimerge::app {

RouteDriver::RouteDriver(std::vector<Point2> route, bool loop, const RouteDriverOptions& options)
    : route_(std::move(route)), loop_(loop), o_(options) {
  if (loop_ && !route_.empty()) route_.push_back(route_.front());
}

void RouteDriver::StartNearest(const Point2& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < route_.size(); ++i) {
    const double d = std::hypot(route_[i].x - p.x, route_[i].y - p.y);
    if (d < best) {
      best = d;
      next_ = i;
    }
  }
}

VelocityCommand RouteDriver::Command(const Pose2& X_WB, double front_clearance_m) {
  VelocityCommand cmd;
  while (next_ < route_.size() &&
         std::hypot(route_[next_].x - X_WB.x, route_[next_].y - X_WB.y) < o_.waypoint_radius_m) {
    ++next_;
    best_distance_ = 1e18;
    calls_without_progress_ = 0;
  }
  if (next_ >= route_.size()) return cmd;
  // Give up on a waypoint the robot cannot get closer to (blocked).
  const double d = std::hypot(route_[next_].x - X_WB.x, route_[next_].y - X_WB.y);
  if (d < best_distance_ - 0.1) {
    best_distance_ = d;
    calls_without_progress_ = 0;
  } else if (++calls_without_progress_ > o_.give_up_calls) {
    ++next_;
    ++skipped_;
    best_distance_ = 1e18;
    calls_without_progress_ = 0;
    if (next_ >= route_.size()) return cmd;
  }
  const Point2 target = route_[next_];
  const Pose2 X_BW = X_WB.Inverse();
  const Point2 t_B = X_BW * target;
  const double heading_error = std::atan2(t_B.y, t_B.x);
  const double dist = std::hypot(t_B.x, t_B.y);
  if (front_clearance_m < o_.stop_distance_m) {
    // Blocked: back off slowly while turning towards the target.
    cmd.linear_mps = 0.0;
    cmd.angular_radps = std::copysign(o_.max_angular_radps * 0.5, heading_error);
    return cmd;
  }
  if (std::abs(heading_error) > 0.8) {
    cmd.angular_radps = std::copysign(o_.max_angular_radps * 0.6, heading_error);
    return cmd;
  }
  const double l = std::max(o_.lookahead_m, 1e-3);
  const double curvature = 2 * t_B.y / (std::min(dist, l) * std::min(dist, l) + 1e-9);
  const double slow = std::clamp(front_clearance_m / 1.0, 0.3, 1.0) *
                      std::clamp(1.0 - std::abs(heading_error) / 1.2, 0.3, 1.0);
  cmd.linear_mps = o_.cruise_mps * slow * std::min(1.0, dist / 0.3 + 0.3);
  cmd.angular_radps = std::clamp(curvature * cmd.linear_mps, -o_.max_angular_radps, o_.max_angular_radps);
  return cmd;
}

double FrontClearance(const LaserScan& scan, double half_width_rad) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const double a = scan.BeamAngle(i);
    if (std::abs(a) <= half_width_rad && std::isfinite(scan.ranges[i])) {
      best = std::min<double>(best, scan.ranges[i]);
    }
  }
  return best;
}

}  // namespace omnimerge::app
