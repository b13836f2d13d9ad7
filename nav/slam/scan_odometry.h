// Scan-matched odometry: the motion between consecutive scans measured by
// PSM (nav/scan/psm.h).
//
// Why not just start PSM from wheel odometry: in CARMEN logs the odometry
// pose attached to a scan can be stale (the same pose for several scans, then
// one jump: the MIT CSAIL log has such drop-outs of up to 1 s and 50 degrees)
// and its rotation can be scaled wrongly. A match started from a stale or
// jumped guess either fails or converges to the guess's side, and one such
// step turns the whole map. So each step is matched from several guesses:
//   - the wheel-odometry increment (rotation multiplied by `odometry_rotation_scale`),
//   - the previous scan-matched increment (constant velocity),
//   - no motion,
// and the accepted match with the smallest residual is kept, among those the
// odometry allows (see "Selection" below for how they are weighed when
// `select_by_odometry`): when the odometry is trusted (this step and the one before
// it report motion; a stale run reports none and then jumps), a match further
// from the odometry increment than `odometry_gate_m + odometry_gate_fraction *
// |odometry translation|` or `odometry_gate_rad + odometry_gate_fraction *
// |odometry rotation|` is refused, unless PSM started from the odometry
// itself ended outside that gate too (then the odometry was wrong, as at the
// MIT log's jumps, and the best match overall, the smallest residual from any
// start, is kept). Reason: with 1 m between scans (the
// subsampled Intel and ACES logs) a corridor matched as "no motion" overlaps
// the previous scan more, and fits better, than the true 1 m step, which the
// odometry gets within 5 cm; the residual alone picked the wrong one in 15 % of
// the steps. The gate is wide enough for the MIT log's step rotations
// over-reported by 25 % (its lagging odometry, not its wheels: turn_scale.h).
// Selection (`select_by_odometry`, on by default, off for the EKF that feeds
// the pose graph in LaserLogSlamOptions): of the matches inside the gate the one minimising
// (residual / `select_residual_sigma_m`)^2 + (distance from the odometry /
// (`select_odometry_sigma_m` + `select_odometry_fraction` * step))^2 wins, the
// most probable one under a residual likelihood and a weak odometry prior.
// Reason: the smallest residual alone picked corridor steps 0.3-0.5 m short,
// overlapping 25-40 %, that fit better than the true 1 m step while the
// odometry was within 5-15 cm (ACES with noisy odometry: 36 of 439 steps
// more than 0.15 m or 0.03 rad off, 17 with the prior, from the same PSM
// matches; pose-graph figures in docs/slam.md).
// When the odometry is trusted (`spread_guesses`) and the step is long (at
// least `spread_min_step_m` or `spread_min_turn_rad`; or no match landed in
// the gate), PSM also starts from 6 poses around it: turned by
// +-(`spread_rotation_rad` + `spread_fraction` of the turn), and moved by
// +-(`spread_translation_m` + `spread_fraction` of the step) along either
// axis; their matches outside the gate count only where the odometry's own
// start ended outside it too, like the others. (Before, they did not count
// there at all: on Intel with three times the noise, odometry 0.5 m short of a
// 1 m step, PSM from no motion landed 2 m off the true step with a residual of
// 0.046 m while a spread start landed 3 cm off it with 0.012 m, and the 2 m
// one was taken; graph 0.0445 -> 0.0360 m, the 17 inputs of docs/slam.md
// unchanged. Test: OdometryHalfAStepShortIsOverruledByTheStartThatFindsTheStep.)
// Short steps (dense logs)
// are left alone: spreading them too made FR079 1.6x slower for nothing. Reason:
// a big turn over a metre of travel (the subsampled logs) has a basin the
// three guesses miss, and PSM from the true pose finds a residual half as
// large (the biased-odometry draws: ACES steps more than 0.15 m or 0.03 rad
// off 37 -> 31 of 439, summed heading error 1.46 -> 0.69 rad; Intel 75 -> 53
// of 909; with the prior below).
// Wide turns: when the odometry is trusted, turns at least `wide_turn_min_rad`
// and no match has landed in its gate after the spread starts, PSM also starts
// from the odometry turned by +-k * `wide_turn_rad` (k = 1..`wide_turns`), and
// their matches count only inside the gate. Reason: a big turn whose odometry is
// half a radian off lies outside the orientation search of every start above
// (ACES with twice the noise of the tests' generator, draw 2, step 168 -> 169:
// odometry -1.92 rad, the corrected poses -1.37 rad; from the odometry turned by
// 0.6-0.9 rad PSM lands 0.02-0.12 m and at most 0.02 rad from the true step).
// The step was the odometry fallback, 0.55 rad wrong, and the first loop
// stayed 9.7 m open (graph, 9.70 -> 0.91 m rms against the corrected poses).
// Counted outside the gate too, as spread starts are, they changed which match
// won three ACES x3 steps where the odometry's own start went astray, and that
// map went 0.63 -> 0.80 m rms. Smaller turns are left alone: counted outside the
// gate too and at every turn, they took the MIT graph from 0.0277 to 0.185 m.
// In a corridor PSM cannot measure the motion along it (its covariance says
// so, psm.h); the step then is fused (information form) with a translation
// prior with `corridor_prior_sigma_m` per axis and no information on the
// rotation: the previous step (constant velocity), or the odometry increment
// when there is none or when the odometry is trusted and the previous step
// is outside its gate (the robot changed speed: after turning on the spot,
// constant velocity said "no motion" for a 0.9 m step on Intel). (The trusted
// odometry increment as the prior for every corridor step was tried: the MIT
// EKF went from 0.0325 to 0.050 m, Intel and ACES did not change; measured
// again after a622eba, 0.0281 -> 0.0388 m; under the pose graph, ACES draws
// 1-60 0.183 -> 0.205 m.) Short steps are another matter
// (`corridor_prior_odometry_below_m`: kGraphCorridorPriorOdometryBelowM,
// 0.4 m, for the pose graph and the EKF that feeds it, LaserLogSlamOptions):
// the previous step as the prior has no pull back, so on a dense log down a
// long corridor, where most steps are corridor steps, each leans on the one
// before and the speed wanders. A
// simulated 78 m corridor with doors, driven at 3.7 cm a scan, came out
// 0.8-1.4 m short in the graph (the odometry itself 1.2 % short), 0.01-0.11
// m with the odometry as the prior of its short steps (docs/slam.md, "Down a
// long corridor").
// Bridging an outlier scan: when the winner's mean residual and the previous
// step's both exceed `bridge_residual_m` (ref fits neither neighbour), cur is
// also matched against the scan before ref, from the chained steps, two
// previous steps, the chained odometry and no motion. When that match fits
// clearly better (residual below `bridge_ratio` times the winner's; inside
// the odometry gate of both steps when the odometry is trusted), the step
// becomes (previous step)^-1 * (that match): the bad scan ref is then the only
// pose misplaced, not every pose after it. Reason: FR079 scan 4089 fits
// neither neighbour (mean residual 0.047 m both ways) while 4088 to 4090 fits
// at 0.017 m; chained, the step 4089 -> 4090 turned the map by 0.15 rad, and
// the EKF kept that turn (1.9 m off at the next revisit). Measured (EKF): FR079
// 0.070-0.078 -> 0.030-0.035 m over five noise draws (one step bridged of
// 4790), the 14,371-scan FR079 x 3 log 0.098 -> 0.039 m (3 bridged); nothing
// bridged on MIT or Intel, 0-2 steps on ACES (0.1 mm); the pose graph's
// figures move by 0.2 mm or less. A test on this step's residual alone (over
// 0.02 m) bridged 12 Intel steps across big turns, where a pair two scans
// apart fits a smaller common part better, and one draw's EKF went 0.056 ->
// 0.115 m.
// Fewer points: when the odometry is trusted and no start gave a match the
// gate allows (refused, or refused near the odometry), the same starts run
// again through PSM needing only `sparse_min_points` points and
// `sparse_min_overlap` overlap; a match counts only inside the gate and with a
// mean residual of `sparse_max_residual_m` at most (below PSM's own bound:
// on few points a poor fit is less likely the step). Reason: a metre-long
// step down a corridor 1.3 m wide (the subsampled Intel log's last ten
// metres) leaves the walls the previous scan saw beside it behind the laser's
// 180 degrees; PSM keeps 18-29 points for the translation or 22 % overlap
// (it needs 30 and 25 %) and refuses, though its answer is within 0.12 m and
// 0.035 rad of the corrected poses. As fallbacks, eight such steps in a row
// were a hinge that matches to a look-alike place 4.7 m away bent: the tail
// 5.8 m off, the map 0.70 m rms. Over 30 draws of the tests' generator the Intel graph
// went from 5 maps over 0.4 m rms (0.45-0.70) to none (0.08-0.11 m); ACES
// stayed as it was (mean 0.273 -> 0.277 m, 1 -> 2 over 0.4 m). Without the
// residual bound ACES had 6 over 0.4 m: its four such steps (doorways) fit
// at 0.033-0.057 m and the graph settled elsewhere. The bound was 0.04 m
// then; it is 0.05 m since the graph's ungated run (pose_graph.h): ACES steps
// 154 -> 155 and 160 -> 161 (overlap 25 % and 21 %, within 1.5 cm of the
// corrected step) fit at 0.043-0.045 m and were fallbacks on every draw.
// Measured (docs/slam.md, "The sparse retry's residual bound"): ACES draws
// 1-60 0.199 -> 0.191 m, all five biases better, the EKF alone on ACES
// 0.394 -> 0.361 m, but ACES at twice the noise 0.603 -> 0.620 m (draw 18
// 0.31 -> 0.81 m: the end junction open); Intel, FR079 and MIT within 3 mm.
// Test: LongStepsDownANarrowCorridorAreMatchedOnFewerPoints.
// When no guess gives an accepted match, or none the odometry allows while
// PSM from the odometry ended near it (refused for overlap, say), the step
// is the odometry increment, `matched` false, with the
// wheel-error covariance inflated by `trusted_fallback_inflation` when the
// odometry is trusted and by `fallback_inflation` when not. (Measured on the
// subsampled Intel log with noisy odometry: with one factor of 100 for both,
// about 3 % of the steps became free hinges that wrong observations turned by
// up to 2.8 rad; graph 0.081 m, with 4 for trusted odometry 0.065 m.)
// Free space (`free_space_filter`): once a step is chosen, the points either
// scan saw through with the other placed by it (SeenThrough, polar_scan.h:
// `free_space_margin_m` + `free_space_margin_rel` of the range nearer than
// the other's readings) are dropped, when there are `free_space_min_bins`,
// and PSM matches again from the step; its answer replaces the step when
// accepted (inside the odometry gate when trusted). Those points are things
// that moved (on ACES a person keeps pace with the robot along a corridor) or
// structure the pose places wrong. Only for scans of one laser at their
// polar origin (combined scans see nothing through, polar_scan.h). Measured
// (ATE RMSE against the corrected poses, the tests' generator): ACES graph,
// draws 1-30 mean / median 0.246 / 0.230 -> 0.224 / 0.200 m, draws 31-60
// (drawn after the setting was chosen) 0.276 / 0.259 -> 0.238 / 0.226 m,
// twice the noise draws 1-20 1.008 / 0.281 -> 0.751 / 0.276 m; Intel draws
// 1-20 0.089 -> 0.088 m; FR079 and MIT within 1 mm. Off for the EKF alone
// (LaserLogSlamOptions says why: MIT). Steps more than 0.15 m or 0.03 rad off on
// ACES draws 1-4: 89 -> 77 of 1756. Margins 0.2 and 0.5 m were worse
// (medians 0.213 and 0.252 m on draws 1-30). Not kept (medians on the same
// draws): marking whole segments instead of points (0.238 m), a re-match
// only where the whole scans agree better at its answer (0.238 m), or only
// of points seen through at the odometry's pose too (0.239 m; draw 6 lost a
// loop). Known risk,
// seen in synthetic corridors whose walls say little along them: where the
// chosen step is wrong, the points seen through are the structure that says
// so, and the re-match settles further into the wrong step (a person keeping
// pace 1.8 m ahead with 0.5 m steps: 3 of 24 layouts 0.13-0.18 -> 0.35-0.38 m
// off, while 3 others went 0.02-0.12 -> 0.003-0.03 m). The test's door
// corridor (APersonKeepingPaceDownADoorCorridorIsMostlyDroppedForTheBetter)
// measures it: 7 of 24 layouts more than 1 cm better, 1 worse (0.19 -> 0.29
// m). Refusing a re-match that lands further from the trusted odometry than
// the step (plus 2 or 5 cm) refuses that one, but ACES draws 1-60 went 0.1830
// -> 0.1882 / 0.1887 m (26 draws worse at 5 cm): its gains move away from
// the odometry's 5-15 cm errors too. Not kept.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "nav/scan/psm.h"

namespace omnimerge::nav {

// m: under the pose graph (its steps and the EKF that feeds it), corridor
// steps shorter than this take the trusted odometry as their prior (above).
inline constexpr double kGraphCorridorPriorOdometryBelowM = 0.4;

struct ScanOdometryOptions {
  PsmOptions psm = {.orientation_hypotheses = 1};  // starts from odometry or the graph: one heading (ekf_slam.h)
  double odometry_rotation_scale = 1.0;   // factor applied to the odometry rotation of a guess
  double corridor_prior_sigma_m = 0.1;    // m, per axis, the prior fused into corridor steps
  double corridor_prior_odometry_below_m = 0;  // m; that prior is the trusted odometry step where it is
                                               // shorter than this (else the previous step; 0 = never)
  double fallback_inflation = 100.0;      // odometry covariance factor when no match is accepted ...
  double trusted_fallback_inflation = 4.0;  // ... and when the odometry is trusted
  double fallback_sigma_xy_m = 0.05;      // m, at least this for a fallback step ...
  double fallback_sigma_theta_rad = 0.05; // rad
  double odometry_gate_m = 0.25;          // m, a match may differ from trusted odometry by this ...
  double odometry_gate_rad = 0.2;         // rad ...
  double odometry_gate_fraction = 0.3;    // ... plus this fraction of the odometry step
  bool select_by_odometry = true;         // inside the gate the winner minimises (see above; false: the residual)
  double select_residual_sigma_m = 0.02;  // m, (residual / this)^2 ...
  double select_odometry_sigma_m = 0.03;  // m, ... + (distance from the odometry / (this ...
  double select_odometry_fraction = 0.1;  // ... + this fraction of the odometry step))^2
  bool spread_guesses = true;             // 6 more starts around trusted odometry, see above
  double spread_rotation_rad = 0.05;      // rad, turned either way by this ...
  double spread_translation_m = 0.1;      // m, or moved along either axis by this ...
  double spread_fraction = 0.1;           // ... plus this fraction of the odometry turn / step
  double spread_min_step_m = 0.4;         // m, spread only steps this long ...
  double spread_min_turn_rad = 0.25;      // rad, ... or turns this large (or with no match in the gate)
  int wide_turns = 2;                     // a big turn with no match in the gate: starts turned by
                                          // +-k * wide_turn_rad, k = 1..wide_turns (0 = none) ...
  double wide_turn_rad = 0.35;            // rad (PSM's orientation search spans about this either way) ...
  double wide_turn_min_rad = 0.5;         // rad, ... where the odometry turns at least this
  int sparse_min_points = 15;             // bins; a trusted step with no accepted match is tried again
                                          // with PSM needing only this many (0 = off) ...
  double sparse_min_overlap = 0.15;       // ... and this overlap, inside the odometry gate only, ...
  double sparse_max_residual_m = 0.05;    // m, ... fitting to this mean residual at most
  bool bridge_outliers = true;            // match across a scan that fits badly, see above
  double bridge_residual_m = 0.03;        // m, a step and the one before both fit worse: checked ...
  double bridge_ratio = 0.7;              // ... and bridged when the scan before fits this much better
  bool free_space_filter = true;          // re-match without the points the other scan saw through
  double free_space_margin_m = 0.3;       // m, how far nearer than the other scan's reading ...
  double free_space_margin_rel = 0.05;    // ... plus this fraction of the range
  int free_space_min_bins = 3;            // bins seen through (both scans) before a re-match

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("psm", psm, "polar scan matching");
    v("odometry_rotation_scale", odometry_rotation_scale, "factor");
    v("corridor_prior_sigma", corridor_prior_sigma_m, "m");
    v("corridor_prior_odometry_below", corridor_prior_odometry_below_m, "m");
    v("fallback_inflation", fallback_inflation, "factor");
    v("trusted_fallback_inflation", trusted_fallback_inflation, "factor");
    v("fallback_sigma_xy", fallback_sigma_xy_m, "m");
    v("fallback_sigma_theta", fallback_sigma_theta_rad, "rad");
    v("odometry_gate", odometry_gate_m, "m");
    v("odometry_gate_rotation", odometry_gate_rad, "rad");
    v("odometry_gate_fraction", odometry_gate_fraction, "fraction of the step");
    v("select_by_odometry", select_by_odometry, "bool");
    v("select_residual_sigma", select_residual_sigma_m, "m");
    v("select_odometry_sigma", select_odometry_sigma_m, "m");
    v("select_odometry_fraction", select_odometry_fraction, "fraction of the step");
    v("spread_guesses", spread_guesses, "bool");
    v("spread_rotation", spread_rotation_rad, "rad");
    v("spread_translation", spread_translation_m, "m");
    v("spread_fraction", spread_fraction, "fraction of the step");
    v("spread_min_step", spread_min_step_m, "m");
    v("spread_min_turn", spread_min_turn_rad, "rad");
    v("wide_turns", wide_turns, "starts each way");
    v("wide_turn", wide_turn_rad, "rad");
    v("wide_turn_min", wide_turn_min_rad, "rad");
    v("sparse_min_points", sparse_min_points, "bins");
    v("sparse_min_overlap", sparse_min_overlap, "fraction");
    v("sparse_max_residual", sparse_max_residual_m, "m");
    v("bridge_outliers", bridge_outliers, "bool");
    v("bridge_residual", bridge_residual_m, "m");
    v("bridge_ratio", bridge_ratio, "fraction of the residual");
    v("free_space_filter", free_space_filter, "bool");
    v("free_space_margin", free_space_margin_m, "m");
    v("free_space_margin_rel", free_space_margin_rel, "fraction of range");
    v("free_space_min_bins", free_space_min_bins, "bins");
  }
};

struct ScanStep {
  Pose2 X_PC;            // current base in the previous scan's base (m, rad)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of (x m, y m, theta rad)
  bool matched = false;  // false: odometry fallback
  int guess = -1;        // which guess won: 0 odometry, 1 constant velocity, 2 no motion, 3-8 spread,
                         // then the wide turns
  bool odometry_trusted = false;  // the odometry gate and corridor prior applied
  double residual_m = 0; // m, PSM's mean |range residual| of the winner
  bool corridor = false; // PSM's corridor heuristic fired (the prior was fused in Step)
  double overlap = 0;    // PSM's matched fraction of the smaller scan's valid bins
  bool bridged = false;  // matched against the scan before ref (ref fit badly), see above
  bool sparse = false;   // matched by the retry with fewer points (sparse_min_points), see above
  int seen_through = 0;  // bins dropped for the free-space re-match (0: none was made)
};

// A PSM match as a step (matched, its pose, covariance, residual, overlap).
ScanStep StepFromMatch(const PsmMatch& m);

// What the step matcher minimises over the accepted matches inside the
// odometry gate when `select_by_odometry` (header): (residual / sigma_r)^2 +
// (distance from the odometry step `odom` / its sigma)^2.
double StepSelectionScore(const ScanStep& match, const Pose2& odom, const ScanOdometryOptions& options);

// Holds the previous step (constant velocity) and whether the previous
// odometry increment was stale; one matcher per scan sequence.
class ScanStepMatcher {
 public:
  explicit ScanStepMatcher(const ScanOdometryOptions& options);
  // Best match of cur against ref (the scan before it) from the guesses
  // above; `odom_X_PC` is the wheel-odometry increment and `odom_cov` its
  // covariance (x, y, theta).
  ScanStep Step(const PolarScan& ref, const PolarScan& cur, const Pose2& odom_X_PC,
                const Eigen::Matrix3d& odom_cov);
  // One PSM match from one guess (also used for loop closures); nullopt when
  // PSM rejects it.
  std::optional<ScanStep> MatchFrom(const PolarScan& ref, const PolarScan& cur,
                                    const Pose2& guess) const;
  const ScanOdometryOptions& options() const { return options_; }

 private:
  bool WithinOdometryGate(const Pose2& odom, const Pose2& X_PC) const;
  // The free-space re-match (see above); replaces *step when it is accepted.
  void RematchInFreeSpace(const PolarScan& ref, const PolarScan& cur, bool trusted, const Pose2& odom,
                          ScanStep* step) const;
  // The outlier bridge; nullopt when this step does not apply.
  std::optional<ScanStep> Bridge(const PolarScan& cur, const ScanStep& step, const Pose2& odom,
                                 bool trusted) const;

  ScanOdometryOptions options_;
  PolarScanMatcher psm_;
  PolarScanMatcher sparse_psm_;     // psm_ with sparse_min_points and sparse_min_overlap
  std::optional<Pose2> last_step_;  // the previous matched step; none after a fallback
  Eigen::Matrix3d last_step_cov_ = Eigen::Matrix3d::Identity();  // its covariance
  double last_residual_m_ = 0;      // m, its PSM mean residual
  Pose2 last_odom_;                 // the previous odometry increment
  bool last_odometry_stale_ = false;
  std::optional<PolarScan> last_ref_, last_cur_;  // the previous call's scans (for the bridge)
};

}  // namespace omnimerge::nav
