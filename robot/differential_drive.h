// Differential-drive kinematics shared by every source that knows poses but
// not wheel distances (CARMEN logs, the Pioneer's SIP packets).
#pragma once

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

}  // namespace omnimerge
