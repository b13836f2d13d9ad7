// Rigid alignment of estimated positions to ground truth, for judging maps.
#pragma once

#include <vector>

#include "robot/pose2.h"

namespace omnimerge::app {

// Least-squares rigid transform X_WM with X_WM * est[i] ~ gt[i] (2D Umeyama).
Pose2 AlignRigid(const std::vector<Point2>& est, const std::vector<Point2>& gt);
// RMS distance (m) between X_WM * est[i] and gt[i] for the aligning X_WM.
double AlignedRms(const std::vector<Point2>& est, const std::vector<Point2>& gt, Pose2* X_WM_out = nullptr);

}  // namespace omnimerge::app
