// EKF SLAM over reference scans (Tungadi et al., seed 000, Section III-A).
//
// State (Eq. 1) X = [theta_v, x_v, y_v, L_1, ..., L_n] with L_i = (x_Li, y_Li,
// phi_Li) the map-frame pose of reference scan i: the base pose where the scan
// was taken. A new reference scan is added about every `reference_spacing_m`
// of travel away from every reference matched at that step.
//
// Prediction: wheel odometry (left/right wheel distances per step) with the
// error model of seed 000's [15], read as additive white noise on the left and
// right wheel distances and on the wheel separation, each with a variance
// proportional to the distance of that step (so the variance of a path does
// not depend on how often odometry arrives).
//
// Observation (Eq. 2): the pose of reference frame L_i in the robot frame,
// measured by PSM (current scan against the stored reference scan, the
// state's prediction as the initial guess) and its covariance from the
// matcher. Updates are gated by the Mahalanobis distance of the innovation and
// use the Joseph form, evaluated in O(N^2) for the sparse H
// (P' = P - K M^T - M K^T + K S K^T, M = P H^T, which is (I-KH) P (I-KH)^T +
// K R K^T expanded), written symmetrically.
//
// Appending landmarks (Eqs. 14-17): AppendLandmark() adds a reference pose
// given as a measurement H relative to the robot with covariance R, with the
// cross-covariances D_L P_xv* of Eq. (15); new reference scans use it with
// H = identity. Map merging (a later issue) appends another map's reference
// scans through the same call.
//
// Loop closure: the caller (place recognition) proposes "the robot is near
// reference i, heading about h"; the next scan is matched against reference i
// from that guess, and only a match PSM accepts updates the filter
// (`loop_closures()` reports each attempt).
//
// Re-observation search (which references a scan is matched against), read
// as a gate on the predicted relative pose: reference i is a candidate when
// the distance of its predicted position from the robot, less
// `reobserve_radius_m` (the range at which PSM still matches two scans), is
// within `search_gate_sigma` standard deviations of that distance (variance
// u^T S_xy u, u the unit vector to it, S = H P H^T of Eq. 2), i.e. the robot
// may be within matching range given the state covariance, however far the
// estimate has drifted. Candidates are tried nearest (in those sigmas) first.
// A candidate whose predicted position is more than `grid_sigma_threshold_m`
// uncertain (largest standard deviation of S_xy) is matched from a grid of
// starts spanning +-search_gate_sigma sigmas of S_xy (spacing
// `grid_step_m`), PSM converging from about a metre; of the accepted matches
// overlapping the reference by at least `grid_min_overlap` the one with the
// largest overlap (then smallest residual) is gated by the innovation
// chi-square (`gate_chi2`), the filter's own consistency check. (From far
// starts PSM also converges to aliases, e.g. further along a corridor; they
// overlap less than the true pose, and the wide gate alone would let them in.)
// Free space: an observation whose two scans see through each other (more
// than `max_seen_through` of their points lie where the other's beams passed,
// SeenThroughFraction of nav/scan/polar_scan.h with the steps' free-space
// margins) is refused, as the pose graph refuses such loop matches
// (pose_graph.h has the distribution on true and wrong matches). Measured on
// the tests' generator: the EKF alone on ACES draws 1-20 0.566 / 0.414 ->
// 0.433 / 0.344 m ATE mean / median; Intel draws 1-10 0.126 -> 0.127 m; the
// graph on ACES draws 1-30 0.215 m both; MIT 0.0281 m (EKF) and 0.0272 m
// (graph) both.
// Unique loop re-observations (`unique_loop_reobservations`): a candidate
// at least `place.min_path_m` of path back (a loop) whose gate admits a pose
// `place.ambiguity_m` away (ambiguity_m^2 < gate_chi2 * largest eigenvalue
// of S_xy) is refused when its match has a rival (nav/slam/place_match.h:
// PSM started ambiguity_m off in any of 4 directions fits another pose about
// as well): there the gate cannot tell the place from a corridor's alias,
// and an EKF cannot take a wrong update back. Reason: on ACES (script draw
// 3) the robot, 8.6 m off after a loop, re-observed five references taken
// 9.5 m further along the same corridor; the filter took them, then the
// true closure at the start, and in the final map those five references,
// a metre apart each, lie within 1.6 m of one another (EKF 0.091 -> 0.050 m
// with the check; the other 16 inputs of docs/slam.md within -2.1 / +1.0
// mm). Off under the pose graph, whose observation edges are robust anyway
// (there Intel draw 4 lost 2.9 mm).
//
// Prediction from scan matching (`scan_prediction`): when on, wheel odometry
// only seeds the guesses and the prediction is the scan-matched step between
// consecutive scans with its covariance (nav/slam/scan_odometry.h: several
// guesses, so stale or jumping odometry, as in CARMEN logs, cannot turn the
// filter). Off (default) it is Eq. (3) with the wheel error model. With it,
// the newest reference taken at the previous scan, re-observed by this scan,
// is PSM of the same two scans the step was: fused twice, one measurement
// halves the step's variance. `skip_step_reference` leaves that one out
// (measured, EKF alone, docs/slam.md: ACES 0.057-0.121 -> 0.056-0.124 m, 4
// of 5 better, Intel's worst draws 0.055 -> 0.037 and 0.041 -> 0.035 m). On in
// LaserLogSlamOptions, off in LaserLogSlamOptions(for_pose_graph): the pose
// graph's robust observation edges use that second match as a second opinion
// (there, with it on: Intel's C++ draw 0.030 -> 0.050 m).
//
// Compressed updates (`active_max_references` > 0), after Guivant & Nebot
// 2001 ("Optimization of the simultaneous localization and map-building
// algorithm for real-time implementation", the compressed EKF), read as:
// the state splits into an active part A (the robot, the references observed
// or added since the last full update) and the passive rest B. Prediction and
// updates touch A only, so they run on P_AA, and what they would do to the
// rest is accumulated in three small terms relative to the covariance P0 at
// the last full update (A0 = the active blocks B was split from):
//   P_AB = Phi P0_{A0,B},  P_BB = P0_BB - P0_{B,A0} Psi P0_{A0,B},
//   x_B = x0_B + P0_{B,A0} theta,
// Phi <- (I - K_A H_A) Phi and Phi_v <- F Phi_v, Psi += (H Phi)^T S^-1 (H Phi),
// theta += (H Phi)^T S^-1 nu. A passive reference that is observed joins A
// at O(|A| |A0|) (its row of Phi is [-P0_{j,A0} Psi, I]); once A holds more
// than `active_max_references` references the terms are applied to the whole
// state (O(N^2 |A0|)) and A is the robot again. This is the full filter's
// algebra regrouped, not an approximation: the Joseph form on P_AA, the
// optimal-gain form on the cross terms (equal at the optimal gain), and
// the re-observation search reads each passive reference's current mean and
// covariance from the terms (a passive reference is ruled out without that
// when even 2 (H_v P_vv H_v^T + H_L P0_LL H_L^T), a bound of S, puts it beyond
// the gate; Psi only shrinks P_LL). Test: the compressed and the full filter
// agree to 1e-9 over random predictions, updates and new references.
//
// Place search (`place_search`, on in LaserLogSlamOptions for the EKF alone):
// seed 000's loop closure (place recognition proposes, PSM validates, the EKF
// updates) with a laser place signature in place of the omnidirectional
// image, for recorded logs that have no camera. Each new reference q (the
// robot is at it) is compared with the older references at least
// `place.min_path_m` of path back (nav/slam/place_match.h); the best
// candidates are matched by PSM "by first transforming the coordinate frame
// of the current reference scan to the matching reference scan" with the
// signature's heading (Section V of seed 000, read as: the start is the
// candidate's own pose turned by that heading, not the state's relative pose,
// which is metres off when a loop is found this way), and a match implying a
// correction beyond 1 m + 10 % of the path is refused. A match is a
// hypothesis, with its rivals (other poses PSM fits about as well: a
// corridor's aliases), not an update: at each of the next `place_checks`
// references every alternative predicts where the robot is, and PSM of the
// scan against the old reference nearest that (one of the 10 either side of
// the matched one) from the prediction must land there (`place.agree_m`,
// `place.agree_rad`). An alternative with `place_min_hits` such hits and
// `place_margin` more than any rival (none needed without rivals) is
// accepted: its latest landed match is the observation. One lone match is
// how aliases look; the neighbours of a true one agree (the pose graph's
// disambiguation, pose_graph.h, run forwards since the filter cannot wait
// for later scans).
// The accepted observation is an iterated EKF update (`place_iterations`)
// with the measurement trusted: after a long loop the filter's covariance is
// far too small (re-observations of nearby references are fused as
// independent; ACES after 170 m: position sigma 8 cm, error 12 m, d2 = 5e4),
// so a plain update stops part way (1.9 m and 0.14 rad short there). When
// d2 exceeds `gate_chi2`, R is scaled by gate_chi2 / d2 for this update, which
// for the mean is the same as inflating the prior by d2 / gate_chi2 (the
// correction is spread by the prior's correlations) while the covariance
// keeps its scale. Off in the library default (the online mapper's image
// place recognition proposes its loops) and under the pose graph, which runs
// its own place search.
// That trust has one exception: a place closure within
// `place_recent_path_m` (10 m) of path after an accepted one must pass
// `place_recent_gate_chi2` (1e3). The accepted closure has just tied the
// robot to the old map, so a second one that moves it tens of sigmas
// (metres) again is an alias, not the loop (the filter is overconfident,
// so the gate is 31 sigmas wide). Measured on a 78 m corridor with doors
// driven there, back and there again (docs/slam.md, "The EKF alone: an
// alias right after a place closure is refused"): seed 1 accepted aliases
// 1-17 m off right after true closures (d2 6e3-9e5), and its map ended
// 16.4 m short; with the gate 0.37 m.
//
// EkfSlam is a SensorSink: it runs unchanged on replayed logs, the simulator
// and hardware. Scans of the configured lasers are combined into one
// 360-degree scan when two are configured and both arrive.
//
// Two lasers that are not triggered together (two URG-04LX each on its own
// clock; a CARMEN log's front and rear lasers) scan from different poses when
// the robot moves. The pair is combined in the first laser's (`lasers[0]`,
// the primary) base frame at its stamp: the other scan's mounting is moved by
// the odometry between the two scans, X_BpL = (X_OBp^-1 X_OBs) X_BsL. Each
// scan's X_OB is read from the odometry integrated from the wheel distances
// in arrival order (the newest `kOdometryMarks` messages kept): inside a
// message's step, moved back from the step's end at the step's rates (the
// rates' line, below); after the newest message, moved on at its speed
// (within `kOdometryExtrapolationS` of it: a simulator or a robot sends
// odometry at 10 Hz, so a laser scanning between two messages has none of its
// own; a CARMEN log's laser lines carry theirs). A scan (or pair) whose last
// beam is after the newest message waits for the next one (from 1 ms to
// kOdometryExtrapolationS ahead; a scan arriving meanwhile releases it), its
// odometry held, so that it is read inside the step it was taken in. The pairing
// window is `pair_max_dt_s`, or half the primary laser's scan period where
// that is longer (slower lasers: a SICK at 5 Hz, the other laser scanning in
// between, is 0.1 s from both of its neighbours), at most `kMaxPairWindowS`.
// A primary scan waits for the other laser's next scan up to the window; the
// odometry that arrives meanwhile is held and applied after the combined
// scan, so the filter processes it at the primary's time and stamp (the
// stamps the relations of a CARMEN log are given on). A primary scan without
// a partner within the window either side is processed alone (`scans_alone`);
// a scan of the other laser without one is dropped (`scans_ignored`), and so
// is a broken one (no beams, bad geometry), its primary processed alone.
//
// Every scan (alone or a pair's two) is prepared with its ScanMotion
// (nav/scan/polar_scan.h): X_BB0 = X_OB_^-1 X_OB(stamp), where it was taken
// in the filter's base frame (the identity where the scan is stamped at the
// filter's last odometry message: the simulator, a CARMEN log's laser lines;
// not two URG-04LX on their own clocks), and the base's speed and turn rate
// over the sweep, with which a sweeping laser's beams (time_increment > 0)
// are put where the laser was at the stamp (docs/slam.md, "A laser that
// sweeps"). The rates are read from the odometry steps as a line through the
// mean rates of two consecutive steps, each at its step's middle time: the
// step that holds the sweep's middle and its neighbour on the side of the
// sweep's middle, where that has arrived, else on the other side (a base
// ramping its speed at constant acceleration has its step means on that
// line). Where the neighbour's rate is unknown (a step too short or too long,
// or none), the rates are the step's mean, constant over the sweep; and so
// after the newest message (docs/slam.md, "A base that ramps its speeds
// during the sweep"). Odometry faster than the laser (3 or more steps,
// kMinPoseFitSteps, over the sweep and half a sweep either side, as far as
// the odometry has arrived: 11 steps of 100 Hz odometry for a URG-04LX) has
// its rates fitted instead: distance along the path and heading at the
// steps' ends, s(t) = s0 + v t + a t^2 / 2 and likewise theta, by least
// squares. A 10 ms step's mean rate is as noisy as the odometry's stamps (2 ms
// off is 20 %) and its wheels over 2 mm, and a line through two such steps
// far more; the fit averages them (docs/slam.md, "Odometry faster than the
// laser"). 10 Hz odometry has 2 steps there and keeps the line.
// The rear scan of a pair is X_BB0p X_BpBs.
// The odometry's turns in all of this (the turn rate and its change, the
// turn of X_BB0 and of X_BpBs) are scaled by its turn scale, estimated from
// the scan-matched steps (nav/slam/turn_scale.h; with scan_prediction, when
// `calibrate_turn_scale`): a wheel separation off by 20 % turned the sweeps
// and the pairs by 25 % of their turn too much or too little (the simulated
// 3-lap drive, graph: heading 0.16 -> 0.086 degrees rms, 0.074 with exact
// turns; the pair 50 ms apart 0.13 -> 0.075, 0.061 exact; docs/slam.md, "The
// odometry's turn scale, estimated from the steps"). The prediction and the
// steps' odometry guess keep the odometry as it is (PSM corrects the turn of
// a step; on MIT a guess scaled by 0.8 changed the relations by 0.03 mm).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "nav/scan/psm.h"
#include "nav/slam/place_match.h"
#include "nav/slam/scan_odometry.h"
#include "nav/slam/trajectory.h"
#include "nav/slam/turn_scale.h"
#include "robot/sensor_sink.h"

namespace omnimerge::nav {

struct WheelNoise {
  double wheel_base_m = 0.33;        // m, nominal wheel separation
  double left_var_per_m = 1e-4;      // m^2 per m of left wheel travel
  double right_var_per_m = 1e-4;     // m^2 per m of right wheel travel
  double base_var_per_m = 4e-5;      // m^2 of wheel separation per m of travel
  double floor_var = 1e-10;          // m^2, added to each per step

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("wheel_base", wheel_base_m, "m");
    v("left_var_per_m", left_var_per_m, "m^2/m");
    v("right_var_per_m", right_var_per_m, "m^2/m");
    v("base_var_per_m", base_var_per_m, "m^2/m");
  }
};

struct EkfSlamOptions {
  std::vector<std::string> lasers = {"laser_front", "laser_rear"};  // used sensors; two = combined
  double pair_max_dt_s = 0.06;         // s, pairing window at least (see "Two lasers" above)
  bool wait_for_odometry = true;       // a scan after the newest odometry waits for the next message
                                       // (see "Two lasers"); false: processed as it arrives
  WheelNoise odometry;
  ScanPrepOptions prep;
  // Every match starts from the filter's prediction: one heading (psm.h,
  // "Orientation hypotheses"; three cost 1.18x on MIT, relations 0.02713 -> 0.02718 m).
  PsmOptions psm = {.orientation_hypotheses = 1};
  double reference_spacing_m = 0.7;    // m, new reference scan this far from matched ones
  double reference_rotation_rad = 0.9; // rad, ... or turned this much
  double reobserve_radius_m = 2.0;     // m, references this close (within the gate) are re-observed
  double search_gate_sigma = 3.0;      // sigmas of the predicted distance (0 = fixed radius only)
  double grid_sigma_threshold_m = 0.5; // m, above this predicted uncertainty a start grid is used
  double grid_step_m = 0.75;           // m, spacing of that grid
  int grid_max_starts = 49;            // starts at most per candidate (the grid is thinned to fit)
  double grid_min_overlap = 0.6;       // PSM overlap a grid match needs (fraction)
  bool scan_prediction = false;        // predict from scan-matched steps (wheel odometry seeds only)
  ScanOdometryOptions steps;           // for scan_prediction
  bool skip_step_reference = false;    // scan_prediction: the newest reference is not re-observed by the
                                       // scan right after the one it was taken at (see above)
  int max_matches_per_scan = 2;        // references matched per scan
  // Re-observing the same reference from almost the same pose gives errors
  // that are strongly correlated (same reference noise, same geometry); fusing
  // them as independent makes the filter overconfident. So a scan updates the
  // filter only after this much travel or turn since the last update.
  double update_min_travel_m = 0.25;   // m (0 = every scan)
  double update_min_rotation_rad = 0.25;  // rad
  double gate_chi2 = 16.27;            // innovation gate, chi-square 3 dof (99.9 %)
  double loop_gate_chi2 = 1e9;         // gate for caller-supplied loop closures (PSM validates)
  bool keep_scans = false;             // keep every processed scan (for the pose-graph back end)
  int active_max_references = 0;       // references; compressed updates with at most this many active
                                       // (see above; 0 = every update on the whole covariance)
  bool place_search = false;           // laser place signatures propose loop closures (see above)
  PlaceSearchOptions place;            // candidates, the match and its checks (nav/slam/place_match.h)
  int place_checks = 4;                // later references a place hypothesis is checked at ...
  int place_min_hits = 2;              // ... at least this many must land where it predicts ...
  int place_margin = 2;                // ... and this many more than for any rival
  int place_iterations = 10;           // iterated-EKF passes of a place closure (1 = plain EKF)
  double place_recent_path_m = 10.0;   // m; a place closure this soon after an accepted one ...
  double place_recent_gate_chi2 = 1e3; // ... must pass this gate (see above)
  bool unique_loop_reobservations = false;  // a loop re-observation the gate cannot tell from its
                                       // aliases must have none (see above; on in LaserLogSlamOptions
                                       // for the EKF alone)
  double max_seen_through = 0.15;      // fraction; an observation whose scans see through each other
                                       // more is refused (see above)
  bool calibrate_turn_scale = true;    // scan_prediction: the odometry's turns scaled by the turn scale
                                       // estimated from the steps, for the scans' motion (see above)
  TurnScaleOptions turn_scale;

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("lasers", lasers, "sensor ids");
    v("pair_max_dt", pair_max_dt_s, "s");
    v("wait_for_odometry", wait_for_odometry, "bool");
    v("odometry", odometry, "wheel error model");
    v("prep", prep, "scan preprocessing");
    v("psm", psm, "polar scan matching");
    v("reference_spacing", reference_spacing_m, "m");
    v("reference_rotation", reference_rotation_rad, "rad");
    v("reobserve_radius", reobserve_radius_m, "m");
    v("search_gate_sigma", search_gate_sigma, "sigmas");
    v("grid_sigma_threshold", grid_sigma_threshold_m, "m");
    v("grid_step", grid_step_m, "m");
    v("grid_max_starts", grid_max_starts, "starts");
    v("grid_min_overlap", grid_min_overlap, "fraction");
    v("scan_prediction", scan_prediction, "bool");
    v("steps", steps, "scan-matched steps");
    v("skip_step_reference", skip_step_reference, "bool");
    v("max_matches_per_scan", max_matches_per_scan, "references");
    v("update_min_travel", update_min_travel_m, "m");
    v("update_min_rotation", update_min_rotation_rad, "rad");
    v("gate_chi2", gate_chi2, "chi-square");
    v("loop_gate_chi2", loop_gate_chi2, "chi-square");
    v("keep_scans", keep_scans, "bool");
    v("active_max_references", active_max_references, "references");
    v("place_search", place_search, "bool");
    v("place", place, "place search");
    v("place_checks", place_checks, "references");
    v("place_min_hits", place_min_hits, "references");
    v("place_margin", place_margin, "references");
    v("place_iterations", place_iterations, "passes");
    v("place_recent_path", place_recent_path_m, "m");
    v("place_recent_gate", place_recent_gate_chi2, "chi2");
    v("unique_loop_reobservations", unique_loop_reobservations, "bool");
    v("calibrate_turn_scale", calibrate_turn_scale, "bool");
    v("turn_scale", turn_scale, "turn scale estimate");
  }
};

// The settings for recorded laser logs measured on the MIT CSAIL CARMEN log
// (docs/slam.md): prediction from scan-matched steps (rotation floor 0.005
// rad per step), observation floors 0.01 m and 0.004 rad (re-observations of
// nearby references are correlated; the default floors made the filter
// overconfident and gate out true loop closures), three matches per scan;
// compressed updates with at most 40 references active; the place search,
// skip_step_reference and unique_loop_reobservations. `for_pose_graph`: the
// EKF that feeds the pose graph keeps its scans and runs none of the three
// (the graph's observation edges are robust; with the uniqueness check Intel
// draw 4 lost 2.9 mm there): the graph has its own place search, which
// checks a match against the nodes on both sides (the EKF's closures as
// observation edges made ACES draw 3 0.043 -> 0.048 m), and its robust
// observation edges use the newest reference's match as a second opinion on
// the step (skipped, Intel's C++ draw 0.030 -> 0.050 m; docs/slam.md).
EkfSlamOptions LaserLogSlamOptions(bool for_pose_graph = false);

struct ReferenceScan {
  int index = 0;       // landmark index i (state rows 3 + 3i .. 5 + 3i)
  Time stamp;
  int node = -1;       // processed-scan index it was taken at (-1 when appended)
  PolarScan scan;      // polar origin in the reference base frame
  double path_m = std::numeric_limits<double>::quiet_NaN();  // m travelled when taken (NaN: appended)
};

// One processed scan: the trajectory and, for the graph back end, the evidence.
struct ScanNode {
  Time stamp;
  Pose2 X_MB;          // m, rad; filtered base pose after this scan's updates
  int anchor = -1;     // reference this scan was matched against nearest (or created; else the previous
                       // node's), -1 before the first
  Pose2 X_RB;          // m, rad; base in that reference's frame, as filtered after this scan's updates
  Pose2 X_OB;          // odometry pose at the scan (integrated from wheel distances)
  Eigen::Matrix3d odom_cov = Eigen::Matrix3d::Zero();  // of (x, y, theta) of the step from the previous node, in its frame
  std::optional<PolarScan> scan;  // only with keep_scans
};

struct ScanObservation {  // an accepted PSM match of node against reference
  int node = 0;
  int reference = 0;
  Pose2 X_RB;          // base at the node in the reference frame
  Eigen::Matrix3d covariance;  // of (x, y, theta) of X_RB
};

struct LoopClosureAttempt {
  int reference = 0;
  int node = 0;        // scan it was tried with
  bool accepted = false;
  std::string why;     // PSM or gate reason when rejected
};

struct EkfSlamStats {
  int64_t scans = 0, scans_ignored = 0, odometry = 0;
  int64_t scans_alone = 0;         // primary scans processed without the other laser's (two lasers)
  int64_t matches_tried = 0, matches_ok = 0, matches_gated = 0;
  int64_t matches_checked = 0;    // loop re-observations tested for a rival (unique_loop_reobservations) ...
  int64_t matches_ambiguous = 0;  // ... and refused for one
  int64_t matches_seen_through = 0;  // matches refused: their scans see through each other (max_seen_through)
  int64_t grid_searches = 0;       // candidates matched from a start grid
  int64_t step_fallbacks = 0;      // scan_prediction steps that fell back to odometry
  int64_t step_bridges = 0;        // scan_prediction steps matched across an outlier scan
  int64_t step_sparse = 0;         // scan_prediction steps matched on fewer points (scan_odometry.h)
  int64_t place_closures = 0;      // place-search hypotheses confirmed and tried (place_search)
  double turn_scale = 1;           // the odometry's turn scale estimated (1: none; turn_scale.h) ...
  int64_t turn_scale_chunks = 0;   // ... from this many chunks of steps (the newest window)
  std::map<std::string, int64_t> match_failures;  // outcome name -> count
};

class EkfSlam : public SensorSink {
 public:
  // Errors: invalid options.
  static Result<EkfSlam> Create(const EkfSlamOptions& options);

  void AddScan(std::string_view sensor_id, const LaserScan& scan) override;
  void AddImage(std::string_view, const OmniImage&) override {}
  void AddOdometry(const Odometry& odometry) override;
  // The input has ended: scans still held while it was undecided whether
  // there are one or two lasers (see kDecideSingleAfterS) are processed as
  // a single laser's, and so are later ones.
  void EndOfInput();

  // Prediction with wheel distances (m); exposed for tests and simulation.
  void Predict(double left_m, double right_m);
  // Prediction by a measured step X_PC (current base in the previous one)
  // with covariance C of its (x m, y m, theta rad): X_MB <- X_MB * X_PC.
  void PredictStep(const Pose2& X_PC, const Eigen::Matrix3d& C);
  // Processes one prepared scan (what AddScan does after combining).
  void ProcessScan(Time stamp, const PolarScan& scan);
  // Eq. (2) update with a measured pose z_BR of reference i in the robot
  // frame and its covariance R. Returns false (filter unchanged) when the
  // innovation fails the gate or the numbers are not finite. `iterations` > 1:
  // the iterated EKF (relinearised at each iterate until it converges or
  // the count is spent), for loop closures whose correction is large.
  // `trust_measurement`: when the innovation's squared Mahalanobis distance d2
  // exceeds gate_chi2 in EkfSlamOptions, R is scaled by gate_chi2 / d2 (see
  // the place search above).
  bool Update(int reference, const Pose2& z_BR, const Eigen::Matrix3d& R, double gate_chi2,
              int iterations = 1, bool trust_measurement = false);
  // Eqs. (14)-(17): appends a reference pose measured as z_BR (pose of the new
  // reference in the robot frame) with covariance R; returns its index.
  int AppendLandmark(const Pose2& z_BR, const Eigen::Matrix3d& R, ReferenceScan scan);
  // Place recognition's candidate, tried with the next scan: reference
  // `current` (usually the newest) was found at X_RjRc in reference j's
  // frame (the caller's validating match, or the same place turned by the
  // image's heading). PSM against reference j starts at X_RjRc times the
  // robot's pose in reference `current`'s frame from the state: seed 000's
  // "transforming the coordinate frame of the current reference scan to the
  // matching reference scan" (Section V), the reading the place search above
  // uses too; the state is trusted only over the few cm since `current`,
  // never across the loop, where it may be metres off.
  void AddLoopClosureCandidate(int reference, int current, const Pose2& X_RjRc);

  Pose2 robot_pose() const;                    // X_MB
  Eigen::Matrix3d robot_covariance() const;    // of (theta, x, y), state order
  Pose2 landmark_pose(int i) const;            // X_MR_i
  Eigen::Matrix3d landmark_covariance(int i) const;        // of L_i (x, y, phi), state order
  Eigen::Matrix3d robot_landmark_covariance(int i) const;  // cross term P_{v, L_i}
  int landmarks() const { return static_cast<int>(refs_.size()); }
  int state_size() const { return n_; }
  // The whole state and covariance (with compressed updates, the covariance
  // is a copy with the pending terms applied: O(N^2 |A0|)).
  Eigen::MatrixXd covariance() const;
  Eigen::VectorXd state() const;
  const std::vector<ReferenceScan>& references() const { return refs_; }
  const std::vector<ScanNode>& nodes() const { return nodes_; }
  // Every node's pose in the final map: its anchor reference's current
  // estimate times the node's filtered pose in that reference (X_MR * X_RB).
  // Loop closures after a node corrected the references; this carries the
  // correction to the trajectory, which the filtered X_MB does not have.
  std::vector<TimedPose> MapTrajectory() const;
  const std::vector<ScanObservation>& observations() const { return observations_; }
  const std::vector<LoopClosureAttempt>& loop_closures() const { return loops_; }
  const EkfSlamStats& stats() const { return stats_; }
  const EkfSlamOptions& options() const { return options_; }

 private:
  explicit EkfSlam(const EkfSlamOptions& options);
  void Reserve(int n);
  // `unique`: refused when the match has a rival (unique_loop_reobservations).
  bool TryObserve(int reference, const PolarScan& scan, const Pose2& guess_RB, double gate,
                  std::string* why, int iterations = 1, bool trust_measurement = false, bool unique = false);
  // TryObserve from a grid of starts around the guess (the predicted
  // position's covariance S_xy in the reference frame).
  bool TryObserveGrid(int reference, const PolarScan& scan, const Pose2& guess_RB,
                      const Eigen::Matrix2d& S_xy_R, double gate, bool unique);
  // With `unique`: whether PSM finds a rival of `m` (scan in reference r's
  // frame); counts matches_checked and matches_ambiguous.
  bool RefusedAsAlias(int reference, const PolarScan& scan, const PsmMatch& m, bool unique);
  // The match X_RB of `scan` against reference r puts points where the other
  // scan's beams passed (max_seen_through); counts matches_seen_through.
  bool SeesThrough(int r, const PolarScan& scan, const Pose2& X_RB);
  // Predicted relative position of reference i and its covariance (robot
  // frame); `upper_bound`: for a passive reference, a bound of the covariance.
  void PredictRelative(int reference, Eigen::Vector2d* h_xy, Eigen::Matrix2d* S_xy,
                       bool upper_bound = false) const;
  // Place search (header), at each new reference q (the robot is at it): the
  // pending hypotheses checked with this scan (a confirmed one observed),
  // then new hypotheses from q's signature.
  void SearchPlaces(int q, const PolarScan& scan);
  void TrackOdometry(double left_m, double right_m);  // X_OB_ and the step covariance only
  // The covariance prediction and updates work on: P_AA with compressed
  // updates, else the live block of P_ (plus `extra` states being appended).
  Eigen::Ref<Eigen::MatrixXd> WorkingCovariance(int extra = 0);
  // P <- F P F^T + Q on the robot block (F acts on the robot's states only).
  void PropagateRobot(const Eigen::Matrix3d& F, const Eigen::Matrix3d& Q);
  // Compressed updates (header): whether on, the active block of reference i
  // (joining A if passive), the pending terms applied to (x, P) (the whole
  // state, P holding P0 outside A), and to the filter itself (A = the robot).
  bool compressed() const { return options_.active_max_references > 0; }
  int Activate(int reference);
  void ApplyPendingTo(Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> P) const;
  void Flush();
  void FlushIfFull();  // ... once A holds more than active_max_references references
  void ResetActive();  // A = A0 = the robot, no pending terms
  Eigen::MatrixXd P0ToA0(int state_index) const;  // P0_{A0, i..i+2} (3|A0| x 3)

  EkfSlamOptions options_;
  PolarScanMatcher psm_;
  ScanStepMatcher steps_;
  std::optional<PolarScan> last_scan_;   // scan_prediction: the previous processed scan
  TurnScaleEstimator turn_scale_;        // scan_prediction: the odometry's turn scale from the steps
  // The estimate when calibrate_turn_scale and there is one, else 1; and
  // X_B1B2 of the odometry with its turn scaled by it (the translation as it is).
  double TurnScale() const;
  Pose2 CalibratedTurn(const Pose2& X_B1B2) const;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;  // capacity-sized; the top-left n_ x n_ block is live (P0 outside A when compressed)
  struct Active {        // compressed updates (header); blocks are 3 states, the robot's first
    std::vector<int> block;   // state index of each active block
    std::vector<int> block0;  // state index of each block of A0
    std::vector<int> slot;    // per reference: its active block, or -1 (passive)
    Eigen::MatrixXd P;        // P_AA, current
    Eigen::MatrixXd Phi;      // P_AB = Phi P0_{A0,B}
    Eigen::MatrixXd Psi;      // P_BB = P0_BB - P0_{B,A0} Psi P0_{A0,B}
    Eigen::VectorXd theta;    // x_B = x0_B + P0_{B,A0} theta
  } active_;
  int n_ = 3;
  std::vector<ReferenceScan> refs_;
  std::vector<ScanNode> nodes_;
  std::vector<ScanObservation> observations_;
  std::vector<LoopClosureAttempt> loops_;
  struct PendingLoop {
    int reference, current;
    Pose2 X_RjRc;
  };
  std::vector<PendingLoop> pending_loops_;
  std::vector<ScanSignature> signatures_;  // place search: per reference, made when first needed
  struct PlaceHypothesis {
    int q, j;                 // new reference when proposed, older reference matched
    std::vector<Pose2> X_jq;  // q's base in j's base: the match, then its rivals
    std::vector<int> hits;    // per alternative, later references that landed where it predicts
    int checks = 0;           // later references tried
  };
  std::vector<PlaceHypothesis> places_pending_;
  double last_place_path_m_ = -std::numeric_limits<double>::infinity();  // m, path_m_ at the last accepted one
  static constexpr int kPlaceNeighbours = 10;  // references either side of j a hypothesis is checked against
  double path_m_ = 0;  // m travelled (the predicted steps: wheel odometry, or scan-matched)
  EkfSlamStats stats_;
  // Odometry bookkeeping.
  Pose2 X_OB_;
  Pose2 X_OB_last_node_;
  Eigen::Matrix3d odom_cov_since_node_ = Eigen::Matrix3d::Zero();  // (x, y, theta), frame of last node
  Pose2 pose_at_last_update_;
  double travel_since_update_ = 0;   // m
  double turn_since_update_ = 0;     // rad
  // Pairing of front/rear scans (see "Two lasers" above).
  struct OdometryMark {
    Time stamp;              // of a usable odometry message
    Pose2 X_OB;              // X_OB_arrival_ after it
    double speed_mps = 0;    // m/s over its step (0: unknown, the step too short or too long)
    double turn_radps = 0;   // rad/s, likewise
    double step_s = 0;       // s, the step's duration (0: the rates unknown)
  };
  std::vector<OdometryMark> marks_;  // the newest kOdometryMarks, in arrival order
  static constexpr size_t kOdometryMarks = 128;
  const OdometryMark* MarkAfter(Time t) const;  // the first mark at or after t, nullptr when none
  Pose2 X_OB_arrival_;  // odometry integrated in arrival order (ahead of X_OB_ while a scan is held)
  static constexpr double kOdometryExtrapolationS = 0.2;  // s; a scan further from the newest odometry is not moved
  static constexpr double kMinOdometryDtS = 1e-3;         // s; messages closer together give no speed
  // The odometry pose at `stamp` (see above): inside the step of the first
  // mark at or after it, moved back from that mark at the rates there
  // (OdometryRates); after the newest, moved on at its speed.
  Pose2 OdometryPoseAt(Time stamp) const;
  // Where `scan` (odometry pose X_OB at its stamp) was taken in the filter's
  // base frame (X_OB_), and its sweep's rates.
  ScanMotion MotionOf(const LaserScan& scan, const Pose2& X_OB) const;
  // The base's speed and turn rate at `at` (X_BB0 the identity) over the
  // span [from, to] (a sweep, or one time): fitted to the poses where the
  // odometry has enough steps there, else from the step that holds the span's
  // middle and its neighbour (the header, "Two lasers").
  ScanMotion OdometryRates(Time from, Time to, Time at) const;
  // The rates fitted to the odometry poses over [from, to] padded by half
  // its length either side (the header), none where that holds fewer than
  // kMinPoseFitSteps steps with rates, or the odometry kept does not reach
  // from `from` to `to`.
  std::optional<ScanMotion> RatesFromPoses(Time from, Time to, Time at) const;
  static constexpr int kMinPoseFitSteps = 3;
  std::optional<Time> primary_stamp_;          // of the newest primary scan
  double primary_period_s_ = 0;                // s, between the two newest primary scans (0: unknown)
  static constexpr double kMaxPairWindowS = 0.1;  // s, the window half the period may widen to
  double PairWindow() const;                   // s (see above)
  std::optional<LaserScan> held_primary_;      // waiting for the other laser's next scan
  std::optional<LaserScan> last_secondary_;    // the other laser's newest scan, not yet combined
  // A scan (or pair) taken after the newest odometry message, waiting for the next one.
  struct Deferred {
    LaserScan primary;
    std::optional<LaserScan> secondary;
    Time end;  // its last beam
  };
  std::optional<Deferred> deferred_;
  std::vector<Odometry> held_odometry_;        // arrived while held_primary_ or deferred_ waits; applied after it
  std::vector<std::string> seen_lasers_;
  int mode_ = 0;  // 0 undecided, 1 single laser, 2 combined
  int scans_before_mode_ = 0;
  std::optional<Time> first_scan_stamp_;
  // Two lasers configured, one seen: it is used alone after this many of its
  // scans and this long of its stamps (or 100 scans, for logs whose stamps are
  // printed too coarsely to advance). A second laser that starts up to a
  // second later (a logger that opened the front laser first) is still paired.
  static constexpr int kDecideSingleAfterScans = 4;
  static constexpr double kDecideSingleAfterS = 1.0;  // s
  // While undecided: the scans and the odometry that came after the first
  // scan, in arrival order, replayed once the mode is known (none is lost).
  std::vector<std::variant<std::pair<std::string, LaserScan>, Odometry>> undecided_;
  void Decide(int mode);  // sets mode_ and replays undecided_
  void AddScanDecided(std::string_view sensor_id, const LaserScan& scan);
  void AddOdometryDecided(const Odometry& odometry);  // arrival pose; held or applied
  void AddOdometryNow(const Odometry& odometry);
  // A scan (or pair) processed now, or deferred_ while the odometry has not
  // reached its last beam (up to kOdometryExtrapolationS).
  void Submit(const LaserScan& primary, const LaserScan* secondary);
  void FlushDeferred();  // deferred_ processed, then the odometry held with it
  void ApplyHeldOdometry();
  void Process(const Deferred& d);
  void ProcessAlone(const LaserScan& scan);  // one laser's scan, prepared and processed
  void ProcessPair(const LaserScan& primary, const LaserScan& secondary);  // combined in the filter's base frame
  // held_primary_ submitted with `partner` (nullptr: alone), then the odometry held with it.
  void ReleaseHeld(const LaserScan* partner);
};

}  // namespace omnimerge::nav
