// How well a map's scans agree with each other at their poses: a measure of a
// trajectory that needs no reference. For every pair of scans whose poses
// overlap (close in position and heading, and neither scan's beams toward the
// other's origin stopped short of it: two sides of a wall are not compared),
// each point of one scan is placed in the other's frame and its distance to
// the other scan's surface taken: to the nearest point, or to the line
// joining that point to a neighbouring point of the same segment when that is
// nearer (point-to-line, as in Censi's PL-ICP). Points further than `max_point_distance_m` from the other scan are
// not scored (what one scan saw and the other did not). A pair's figure is the
// median over both scans' scored points; the map's the mean over its pairs,
// and the same over its loop pairs (scans far apart along the path).
//
// Why: the corrected benchmark logs' poses are a SLAM result too. Scoring the
// estimate and the corrected poses on the same scan pairs says which of them
// the scans support (docs/slam.md, "The floor of the absolute error"). With
// exact poses the figure is the range noise's: for Gaussian noise sigma on
// both scans, 0.54-0.83 sigma (0.674 sigma to an exact surface, 0.826 sigma to
// a line through two noisy points; the nearer of two lines pulls it lower),
// less where the median filter smooths the ranges.
#pragma once

#include <vector>

#include "nav/scan/polar_scan.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/trajectory.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct MapConsistencyOptions {
  double pair_max_distance_m = 2.5;   // m, scans paired when their base poses are this close ...
  double pair_max_turn_rad = 0.8;     // rad, ... and turned by at most this ...
  double pair_blocked_m = 0.3;        // m, ... and no beam toward the other ends this much short of it
  double max_point_distance_m = 0.3;  // m, points further from the other scan are not scored
  int min_points = 20;                // points, a pair with fewer scored points is left out
  double loop_min_path_m = 10;        // m, of path between a pair's two poses: a loop pair

  Status Validate() const;
};

struct OverlappingPair {
  int a = 0, b = 0;   // scan indices, a < b
  bool loop = false;  // loop_min_path_m or more of path apart
};

struct PairConsistency {
  int a = 0, b = 0;
  int points = 0;       // scored, of both scans
  double median_m = 0;  // m, median point-to-surface distance
  bool loop = false;    // the OverlappingPair's
};

struct MapConsistency {
  std::vector<PairConsistency> pairs;  // scored, in the order of the pairs asked for
  int pairs_left_out = 0;              // fewer than min_points scored, or a pose not finite
  int loop_pairs = 0;
  double mean_median_m = 0;       // m, mean of the pairs' medians (0 without pairs)
  double loop_mean_median_m = 0;  // m, the same over the loop pairs
};

// The overlapping pairs of `scans` at base poses X_MB (the criteria above), in
// order of a then b, loop pairs by the path along X_MB; scans with a
// non-finite pose take part in none (nor in the path). Blocked: the bin of
// one scan toward the other's polar origin and both its neighbours hold
// readings that end more than pair_blocked_m short of it (outside the field
// of view, or with no reading there, nothing is known and the pair is kept).
// Errors: sizes differ, a null scan, bad options.
Result<std::vector<OverlappingPair>> OverlappingScanPairs(const std::vector<const PolarScan*>& scans,
                                                          const std::vector<Pose2>& X_MB,
                                                          const MapConsistencyOptions& options = {});

// `scans[k]` (polar origin placed in the base by its X_BS) at base pose
// X_MB[k]; `pairs` from OverlappingScanPairs, of these poses or another
// trajectory's (to score two trajectories on the same pairs). Errors: sizes
// differ, a null scan, a pair index out of range, bad options.
Result<MapConsistency> EvaluateMapConsistency(const std::vector<const PolarScan*>& scans,
                                              const std::vector<Pose2>& X_MB, const std::vector<OverlappingPair>& pairs,
                                              const MapConsistencyOptions& options = {});

// A map's reference scans placed for scoring: `slam.references()` at the
// poses of `poses` (a trajectory of slam's nodes, one pose per node) of the
// nodes they were taken at; not finite where there is none. Stamps in s.
struct PlacedScans {
  std::vector<const PolarScan*> scans;  // into slam.references()
  std::vector<Pose2> X_MB;
  std::vector<double> stamp_s;
};
PlacedScans ReferenceScansAt(const EkfSlam& slam, const std::vector<TimedPose>& poses);

// The estimate against a reference trajectory (a corrected log's, say): the
// map's reference scans at `estimate`'s poses and at `reference`'s (the pose
// paired with the scan's node by PairInTime, nav/slam/trajectory.h, within
// max_dt_s, else not finite),
// both scored on the pairs the scans overlap in at the reference's poses:
// which of the two the scans agree with better. `reference` sorted by stamp.
struct ReferenceConsistency {
  PlacedScans estimate, reference;
  int pairs = 0;                           // asked for (the reference's)
  MapConsistency at_estimate, at_reference;
};
Result<ReferenceConsistency> CompareWithReference(const EkfSlam& slam, const std::vector<TimedPose>& estimate,
                                                  const std::vector<TimedPose>& reference,
                                                  const MapConsistencyOptions& options = {}, double max_dt_s = 0.05);

}  // namespace omnimerge::nav
