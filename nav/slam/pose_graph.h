// Optional pose-graph back end (Ceres) over the EKF's evidence: one node per
// processed scan, edges from wheel odometry (consecutive nodes), from every
// accepted PSM match of a scan against a reference scan (the EKF's
// observations), from PSM between consecutive scans, and from loop closures
// found by PSM between reference scans that are near each other in the
// optimised graph but not in time. Each PSM edge uses the matcher's
// covariance; every edge has a Huber loss so one bad match cannot bend the map.
// Needs EkfSlamOptions::keep_scans for the scan-to-scan and loop edges.
#pragma once

#include <vector>

#include "nav/slam/ekf_slam.h"
#include "nav/slam/trajectory.h"

namespace omnimerge::nav {

struct PoseGraphOptions {
  bool consecutive_matches = true;   // PSM between consecutive scans
  double loop_radius_m = 2.0;        // m, reference pairs this close get a loop match
  int min_node_gap = 30;             // nodes; closer in time are not loop candidates
  int rounds = 2;                    // optimise, search loops, optimise again ...
  double huber_sigma = 3.0;          // residual (in sigmas) where the loss turns linear
  int max_iterations = 100;          // Ceres iterations per round
  double odometry_floor_var = 1e-6;  // m^2 / rad^2 added to odometry edges

  Status Validate() const;
};

struct PoseGraphResult {
  std::vector<TimedPose> poses;   // per node, X_MB
  int odometry_edges = 0, observation_edges = 0, consecutive_edges = 0, loop_edges = 0;
  int loop_candidates = 0;
  double final_cost = 0;
};

// Errors: invalid options, an EKF run with no nodes.
Result<PoseGraphResult> OptimizePoseGraph(const EkfSlam& slam, const PoseGraphOptions& options = {});

}  // namespace omnimerge::nav
