// Differential-drive kinematics shared by every source that knows poses but
// not wheel distances (CARMEN logs, the Pioneer's SIP packets).
#pragma once

#include <cmath>

#include "robot/pose2.h"

namespace omnimerge {

struct WheelDistances {
  double left_m = 0;   // m, signed (negative backwards)
  double right_m = 0;  // m
};

// The left/right wheel travel of a base with wheel separation `wheel_base_m`
// moving from X_OA to X_OB along one circular arc (exact for a constant-
// curvature step, the usual assumption between two odometry samples). The
// arc length is chord * (dtheta/2) / sin(dtheta/2), signed by whether the
// chord points along the mid-step heading.
WheelDistances WheelDistancesBetween(const Pose2& X_OA, const Pose2& X_OB, double wheel_base_m);

// One odometry step in the frame of its start: `ds_m` along the mid-step
// heading, turned `dth_rad` (the midpoint rule the EKF's prediction and its
// Jacobians use; for a step of dth the chord is shorter by a factor
// sin(dth/2) / (dth/2), under 1e-4 for the 0.03 rad of a 10 Hz step).
inline Pose2 MidHeadingStep(double ds_m, double dth_rad) {
  return {ds_m * std::cos(0.5 * dth_rad), ds_m * std::sin(0.5 * dth_rad), dth_rad};
}

}  // namespace omnimerge
