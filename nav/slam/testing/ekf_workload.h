// Benchmark helper, not library code (header-only, never compiled into
// omnimerge::nav): the EKF workload that `omnimerge bench ekf` times and the
// Google Benchmark in bench/ekf_bench.cc profiles, in one place so both
// measure the same filter and the same updates.
#pragma once

#include <Eigen/Core>
#include <random>

#include "nav/slam/ekf_slam.h"

namespace omnimerge::nav::testing {

// R of every benchmark observation: (1 cm)^2, (1 cm)^2, 1e-5 rad^2.
inline Eigen::Matrix3d BenchObservationCovariance() { return Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal(); }

// A filter of `landmarks` reference scans along a straight path (one per
// 0.1 m wheel step, 0.5 m ahead of the robot); `active` references for
// compressed updates (0 = full updates).
inline Result<EkfSlam> StraightPathFilter(int landmarks, int active = 0) {
  EkfSlamOptions o;
  o.active_max_references = active;
  OM_ASSIGN_OR_RETURN(EkfSlam slam, EkfSlam::Create(o));
  for (int i = 0; i < landmarks; ++i) {
    slam.Predict(0.1, 0.1005);
    slam.AppendLandmark(Pose2{0.5, 0.1, 0.02}, BenchObservationCovariance(), ReferenceScan{});
  }
  return slam;
}

// One update of reference i with its predicted pose plus seeded noise per
// axis from N (the caller's, so its cached draws carry over: 1 cm in the
// benchmarks; accepted: the gate is 1e9); the prediction after it, which
// keeps the covariance from collapsing, is the caller's.
inline bool NoisyUpdate(EkfSlam& slam, int i, std::mt19937& rng, std::normal_distribution<double>& N) {
  const Pose2 z = slam.landmark_pose(i).Between(slam.robot_pose()).Inverse();
  return slam.Update(i, Pose2{z.x + N(rng), z.y + N(rng), z.theta}, BenchObservationCovariance(), 1e9);
}

// The reference the k-th update of a drive back along the path observes: one
// of the 3 around a point that moves one reference per 4 updates, as a robot
// re-observing its neighbourhood does (wraps on long runs).
inline int LocalReference(int landmarks, int k, std::mt19937& rng) {
  const int back = (k / 4 + static_cast<int>(rng() % 3)) % landmarks;
  return landmarks - 1 - back;
}

}  // namespace omnimerge::nav::testing
