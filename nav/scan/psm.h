// Polar Scan Matching (Diosi & Kleeman, IROS 2005 / IJRR 2007), as seed 000
// (Tungadi et al.) uses it: the pose of a current scan C relative to a
// reference scan R, both PolarScans (nav/scan/polar_scan.h).
//
// Each iteration projects the current scan into the reference's polar frame
// with the current estimate (ProjectScan), then alternates
//   - orientation: the bearing shift minimising the mean absolute range
//     difference (a correlation search over +-orientation_window, refined by a
//     parabola through the best three shifts), applied as a rotation about the
//     reference origin;
//   - translation: weighted least squares on the range residuals
//     dr_j = r_R(j) - r_C'(j), Jacobian row [cos b_j, sin b_j] (Diosi's
//     approximation), weight c^2 / (c^2 + dr_j^2), residuals over the current
//     cut-off ignored. The cut-off and c shrink over the iterations.
// until both steps are small for two rounds in a row.
// Settling: the weights and the cut-off make the fit switch a few bins in and
// out near its answer, and a match can cycle there with steps of a few
// millimetres until max_iterations. When the last `settle_steps` translation
// steps all stayed below `settle_translation_m` and `settle_rotation_rad`,
// such a match counts as converged (its other checks still apply). Reason:
// on ACES two of the four steps PSM refused on every noise draw ended like
// that even when started from the corrected poses themselves (last steps
// 2.4 mm / 1.4 mrad and 1.7 mm / 0.1 mrad, within 4 cm and 0.01 rad of
// them), and became odometry fallbacks with 0.1 rad of slack in the graph.
// Default 4 steps within 5 mm and 5 mrad (0 turns it off): ACES maps better
// on average, the EKF alone too (docs/slam.md, "PSM settling" and the
// section after it).
//
// Orientation hypotheses (an addition to Diosi & Kleeman). From a guess
// 0.5 m and 20 degrees off, the first orientation search compares range
// profiles still distorted by the translation error, and its best shift can
// be a wrong heading that the rest of the descent settles into: of 500 such
// pairs (`omnimerge bench psm`, seeds 1 and 7) 5-6 ended 11-45 degrees off,
// all but one (which failed a translation step) at 17-40 % overlap, where
// the correct matches overlap 79 % or more. So a match that fails or
// overlaps less than `retry_below_overlap` is run again from the first
// search's other local minima (up to `orientation_hypotheses` - 1, lowest
// correlation first, each taken as the heading and the descent started with
// translation), and the answer that is ok with the most bins matched is
// kept; a good first answer costs nothing more. Measured: 98.8-99.0 % -> 99.8 % of those pairs within 2 cm and 0.5
// degrees (docs/BENCHMARKS.md, "Orientation hypotheses"). The default is for
// a match without a guess. Every matcher of the system has one and runs with
// one heading: the SLAM's from odometry or the filter's prediction
// (nav/slam/ekf_slam.h: three cost 1.18x on MIT, relations 0.02713 ->
// 0.02718 m), the validation of a place match from its heading bin
// (nav/merge/online_mapper.h: the same merges on 36 datasets at 1.5x the
// time).
//
// Covariance. Read as: the least-squares covariance s^2 (J^T W J)^-1 of the
// final fit, with the exact polar Jacobian of a range at fixed bearing on a
// surface whose bearing-slope is r' (J_j = [u_j - (r'/r) u_perp_j, -r'],
// u = bearing unit vector), s^2 the weighted residual variance, inflated by
// `covariance_scale` (residuals of neighbouring beams are correlated) and
// floored. Corridor heuristic (seed 000's reference [26], "large along the
// corridor, small across it"), read as: when the translational information
// is nearly rank one (smallest/largest eigenvalue < corridor_ratio), the
// variance along the weak eigenvector is replaced by corridor_sigma_m^2 and the
// covariance rebuilt, so an EKF fusing the match trusts it only across the
// corridor.
//
// Failure is an answer: PsmMatch::ok is false and `why` says what went wrong
// (too few points, no convergence, poor residual, too little overlap, a
// correction larger than allowed).
#pragma once

#include <Eigen/Core>
#include <string>

#include "nav/scan/polar_scan.h"

namespace omnimerge::nav {

struct PsmOptions {
  int max_iterations = 40;              // iterations (orientation and translation each count)
  double orientation_window_rad = 0.35; // rad, first search window (+-); later ones shrink
  double initial_cutoff_m = 1.0;        // m, residual cut-off at the start
  double final_cutoff_m = 0.15;         // m, cut-off the annealing ends at
  double stop_translation_m = 0.001;    // m, step below which translation has converged
  double stop_rotation_rad = 0.001;     // rad, step below which orientation has converged
  int settle_steps = 4;                 // last translation steps that must all stay below ... (0 = off)
  double settle_translation_m = 0.005;  // m, ... this and ...
  double settle_rotation_rad = 0.005;   // rad, ... this for a match still cycling at max_iterations
  int joint_from_iteration = 5;         // translation steps from here on also refine rotation
  int min_points = 30;                  // matched bins needed
  double min_overlap = 0.25;            // matched fraction of the smaller scan's valid bins
  double max_mean_residual_m = 0.08;    // m, mean |dr| over inliers above which a match is poor
  double max_correction_m = 1.5;        // m, largest allowed move from the initial guess
  double max_correction_rad = 0.8;      // rad
  // Orientation hypotheses (header): a match that fails or overlaps less
  // than `retry_below_overlap` is tried again from up to
  // `orientation_hypotheses` - 1 other headings of the first orientation
  // search; the answer that is ok with the most bins matched is kept. 1 = off.
  int orientation_hypotheses = 3;       // headings tried at most
  double retry_below_overlap = 0.6;     // fraction of the smaller scan's valid bins
  // Covariance.
  double covariance_scale = 4.0;        // inflation of the least-squares covariance
  double min_sigma_xy_m = 0.005;        // m, floor per axis
  double min_sigma_theta_rad = 0.002;   // rad, floor
  double corridor_ratio = 0.02;         // eigenvalue ratio below which the scene is a corridor
  double corridor_sigma_m = 1.0;        // m, standard deviation along a corridor

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("max_iterations", max_iterations, "iterations");
    v("orientation_window", orientation_window_rad, "rad");
    v("initial_cutoff", initial_cutoff_m, "m");
    v("final_cutoff", final_cutoff_m, "m");
    v("stop_translation", stop_translation_m, "m");
    v("stop_rotation", stop_rotation_rad, "rad");
    v("settle_steps", settle_steps, "steps");
    v("settle_translation", settle_translation_m, "m");
    v("settle_rotation", settle_rotation_rad, "rad");
    v("joint_from_iteration", joint_from_iteration, "iteration");
    v("min_points", min_points, "bins");
    v("min_overlap", min_overlap, "fraction");
    v("max_mean_residual", max_mean_residual_m, "m");
    v("max_correction", max_correction_m, "m");
    v("max_correction_angle", max_correction_rad, "rad");
    v("orientation_hypotheses", orientation_hypotheses, "headings");
    v("retry_below_overlap", retry_below_overlap, "fraction");
    v("covariance_scale", covariance_scale, "factor");
    v("min_sigma_xy", min_sigma_xy_m, "m");
    v("min_sigma_theta", min_sigma_theta_rad, "rad");
    v("corridor_ratio", corridor_ratio, "eigenvalue ratio");
    v("corridor_sigma", corridor_sigma_m, "m");
  }
};

enum class PsmOutcome {
  kOk = 0,
  kBadInput,        // empty or non-finite input
  kTooFewPoints,    // fewer than min_points matched
  kNotConverged,    // max_iterations reached with steps still large
  kPoorResidual,    // converged, but mean residual or overlap out of bounds
  kTooLargeCorrection,  // converged far from the initial guess
};
const char* PsmOutcomeName(PsmOutcome outcome);

struct PsmMatch {
  PsmOutcome outcome = PsmOutcome::kBadInput;
  bool ok() const { return outcome == PsmOutcome::kOk; }
  std::string why;           // empty when ok
  Pose2 X_RC;                // base of the current scan in the base of the reference scan
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of (x m, y m, theta rad) of X_RC
  int iterations = 0;
  int matched = 0;           // bins used in the final fit
  double overlap = 0;        // matched / valid bins of the smaller scan
  double mean_residual_m = 0;  // m, mean |dr| of the final inliers
  bool corridor = false;     // the corridor heuristic fired
  Eigen::Vector2d corridor_axis = Eigen::Vector2d::Zero();  // unit, in R, when corridor
};

class PolarScanMatcher {
 public:
  // Invalid options make every Match() fail with kBadInput and the reason;
  // check options.Validate() first to report them up front.
  explicit PolarScanMatcher(const PsmOptions& options = {});
  const PsmOptions& options() const { return options_; }

  // Pose of `cur`'s base in `ref`'s base, starting from `X_RC_guess` (e.g.
  // odometry, or a place-recognition heading). Both scans must be on grids of
  // the same kind (a 360-degree scan matches 360-degree scans; single-laser
  // scans match scans of the same laser layout).
  PsmMatch Match(const PolarScan& ref, const PolarScan& cur,
                 const Pose2& X_RC_guess = Pose2::Identity()) const;

 private:
  PsmOptions options_;
  Status options_status_;
};

}  // namespace omnimerge::nav
