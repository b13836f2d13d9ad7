// Trajectories as text, and the relations metric of Kümmerle et al. 2009
// ("On measuring the accuracy of SLAM algorithms", Autonomous Robots 27(4)).
//
// Trajectory file, version 1 (docs/slam.md):
//   # omnimerge-trajectory 1
//   # stamp_s x_m y_m theta_rad          (any number of further '#' lines)
//   <stamp_s> <x_m> <y_m> <theta_rad>     one line per pose, stamps increasing
// stamp_s is the source clock in seconds (%.6f), X_MB in the map frame.
//
// Relations file (as shipped with the benchmark logs): one relation per line,
//   t1 t2 dx dy dz roll pitch yaw
// the pose of the robot at t2 in its frame at t1 (m, rad). The metric, read
// as in the paper's absolute form: for each relation, the estimated relative
// pose d = X(t1)^-1 X(t2) from the trajectory poses nearest in time, the error
// e = d*^-1 d against the reference d*, and the mean and standard deviation of
// |e.t| (m) and |e.theta| (deg) over all relations.
#pragma once

#include <string>
#include <vector>

#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::nav {

inline constexpr int kTrajectoryVersion = 1;

struct TimedPose {
  double stamp_s = 0;  // s, source clock
  Pose2 pose;          // X_MB
};

// The pose of `poses` (sorted by stamp) nearest to t (s), nullptr when none
// is within max_dt_s.
const TimedPose* NearestInTime(const std::vector<TimedPose>& poses, double t, double max_dt_s);

// For each pose of `estimate`, the index in `reference` of its pair (-1: none
// within max_dt_s); both sorted by stamp, poses on one stamp in the order
// they were recorded. The pose nearest in time, except where stamps repeat:
// when the estimate has k poses on one stamp and the reference k poses on
// that same stamp, they pair in order, the first with the first. (Logs whose
// stamps are printed too coarsely, 1.13486e+09, hold hundreds of scans on
// one stamp; nearest in time paired them all with the first of them.) Runs
// of different lengths on one stamp cannot be told apart that way and pair
// nearest in time as before.
std::vector<int> PairInTime(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& reference,
                            double max_dt_s);

std::string FormatTrajectory(const std::vector<TimedPose>& poses);
// Errors name the file and line: missing or newer version, bad numbers,
// decreasing stamps.
Result<std::vector<TimedPose>> ParseTrajectory(const std::string& text, const std::string& source);

// A ground-truth trajectory from another tool, one pose per line, '#' lines
// and blank lines ignored, every line with the same number of columns:
//   stamp_s x_m y_m theta_rad                       (4 columns, a 2D pose)
//   stamp_s x_m y_m z_m qx qy qz qw                 (8 columns, the TUM RGB-D format)
// The TUM pose is read as its projection on the plane: x, y and the yaw of
// the quaternion (z about the vertical; the quaternion need not be unit
// length, it is normalised). Stable-sorted by stamp. Errors name the file
// and line: another column count, a field that is not a finite number, a
// zero quaternion, no pose at all.
Result<std::vector<TimedPose>> ParsePlainTrajectory(const std::string& text, const std::string& source);

struct Relation {
  double t1 = 0, t2 = 0;  // s
  Pose2 delta;            // X_{t1 t2}
};
// Errors name the file and line.
Result<std::vector<Relation>> ReadRelations(const std::string& path);

struct RelationsError {
  int relations = 0;   // evaluated
  int skipped = 0;     // no trajectory pose within max_dt of t1 or t2
  int ambiguous = 0;   // t1 or t2 on a stamp several poses share (a coarsely stamped log): which of
                       // them the relation means cannot be told, so it is not evaluated
  double translational_error_mean = 0;  // m
  double translational_error_std = 0;   // m
  double rotational_error_mean_deg = 0; // deg
  double rotational_error_std_deg = 0;  // deg
  double translational_error_max = 0;   // m
  double translational_error_sq_mean = 0;  // m^2 (the paper's squared form)
};

// `poses` sorted by stamp. Errors: no relation could be evaluated (each was
// skipped or ambiguous).
Result<RelationsError> EvaluateRelations(const std::vector<TimedPose>& poses,
                                         const std::vector<Relation>& relations,
                                         double max_dt_s = 0.05);

// Absolute trajectory error against a reference trajectory (a corrected log's
// poses, say): each estimated pose is paired with a reference pose by
// PairInTime (nearest in time, within max_dt; in order on repeated stamps), the estimate's frame M is aligned to the
// reference's frame R by the rigid motion X_RM that minimises the summed
// squared position error (closed form: the rotation from the centred points'
// summed dot and cross products, then the translation between the centroids;
// Umeyama 1991 without scale, in 2D), and the position errors
// |X_RM * p_M - p_R| are reported. The relations metric above sees each
// relation's two poses only; a map bent between them, with every relation
// locally right, shows here.
struct AbsoluteTrajectoryError {
  int poses = 0;              // paired
  int skipped = 0;            // estimated poses with no reference pose within max_dt, or not finite
  double rmse_m = 0;          // m, root mean square position error after alignment
  double mean_m = 0;          // m
  double max_m = 0;           // m
  double rotation_rmse_deg = 0;  // deg, of the heading after alignment
  Pose2 X_RM;                 // the alignment: estimate frame M in reference frame R
};

// Both sorted by stamp. Errors: fewer than 2 paired poses, or paired
// reference positions all in one spot (no rotation to align).
Result<AbsoluteTrajectoryError> EvaluateAbsoluteTrajectory(const std::vector<TimedPose>& estimate,
                                                           const std::vector<TimedPose>& reference,
                                                           double max_dt_s = 0.05);

}  // namespace omnimerge::nav
