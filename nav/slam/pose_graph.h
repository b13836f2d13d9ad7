// Pose-graph back end (Ceres) over the EKF's evidence: one node per processed
// scan (X_MB; scans standing still join the node before them, "Standing
// still" below), and edges
//   - between consecutive nodes: the scan-matched step (nav/slam/scan_odometry.h:
//     PSM from several guesses, so stale or jumping wheel odometry cannot
//     turn the map), or the wheel-odometry step with an inflated covariance
//     when no match is accepted;
//   - beside each scan-matched step whose odometry is trusted: the odometry's
//     translation as an edge of its own (`odometry_edge_sigma_m` +
//     `odometry_edge_sigma_per_m` * step length per axis, no rotation: wheel
//     headings drift in turns), so the motion along a corridor, which PSM
//     sees poorly and can get confidently wrong, is also held by the wheels
//     (ACES, walking a corridor back with a person keeping pace 1.2-1.8 m
//     ahead: steps matched 0.14-0.22 m short at 0.02-0.06 m sigma; over 60
//     noise draws the median map 0.271 -> 0.247 m rms, docs/slam.md). That
//     sigma is scaled (`estimate_odometry_edge_sigma`) by the odometry's
//     spread about the steps: f = 1.4826 times the median, over the steps
//     that measure it (matched, trusted; not corridors, bridged or sparse;
//     20 at least) and both axes, of |odometry - step| over the nominal
//     sigma, on quarter octaves (a micrometre in the input must not move the
//     map); f as it is up to 0.25, 4 f^2 above (1 from 0.5 on), clamped to
//     [`odometry_edge_min_factor`, 1]. The nominal sigma was chosen on
//     ACES's noisy odometry, whose spread is 0.6-0.8 of it: scaled there, the
//     draws went either way (30 draws 0.1914 -> 0.2042 m, one of them 0.53
//     -> 1.00 m). The simulator's odometry is 0.03 of it, and PSM's steps
//     along a corridor whose doors are a few metres apart came out 1-4 %
//     short (their answer stays where its start put it along the track:
//     psm.h, the pseudo-inverse). A scaled edge takes a Huber loss at
//     `odometry_edge_huber_sigma`, which bounds the pull of the steps where
//     the odometry is far off anyway (MIT's odometry lags: f 0.18, and
//     as least squares its relations went 0.02713 -> 0.02799 m, with the
//     loss 0.02717). Measured: docs/slam.md, "The odometry's weight in the
//     graph, measured".
//   - the EKF's accepted PSM observations (node in the frame of the node that
//     took the reference scan), robust like the loop edges below unless
//     `robust_observations` is off (the EKF's own gate lets wrong matches
//     through when its estimate is wrong);
//   - loop closures found by the graph itself.
// Loop search, read as follows. After an optimisation, for every
// `loop_stride`-th node i the older nodes j (at least `min_node_gap` nodes
// earlier) whose optimised position lies within
//   r_ij = loop_radius_m + loop_radius_per_m * (path length from j to i)
// of node i's are candidates (the radius grows with the path length between
// them because that is how the unclosed error grows; capped at
// max_loop_radius_m), nearest first, at most `max_candidates`. Each is
// matched by PSM from the graph's relative pose (when that fails and the
// radius is larger than `grid_step_m`, from a grid of starts inside it: the
// accepted match overlapping most, at least `grid_min_overlap`, wins, since
// aliases further along a corridor overlap less; only on searching nodes
// `grid_spacing_m` of path apart, see below); an accepted match becomes an
// edge with its covariance (inflated by loop_covariance_scale) and a Cauchy
// loss of scale `loop_cauchy_sigma` (in sigmas), so a wrong match that slips
// through PSM's checks pulls with a bounded force. Then the graph is
// re-optimised and searched again (`rounds` times, or until no new edge),
// so small loops closed in one round shrink the error of the larger ones
// before they are searched again.
// Free space: a loop match (from the graph's pose or a grid start) or a place
// match or one of its rivals (below; a refused place match's first agreeing
// rival takes its place) is refused when more than
// `loop_max_seen_through` of the two scans' points lie where the other
// scan's beams passed (SeenThroughFraction, nav/scan/polar_scan.h, with the
// steps' free-space margins). Measured on the loop-round matches of the
// tests' generator (within 0.2 m of the corrected poses / more than 0.5 m
// off): ACES draws 1-8, 896 / 53 matches, the fraction at most 0.085 / 7
// above 0.15; Intel draws 1-6, 6349 / 668, at most 0.098 / 120 above; FR079,
// 5249 / 771, at most 0.105 / 188 above. In the graph: ACES draws 1-30 mean
// 0.224 -> 0.215 m (draw 5 0.48 -> 0.21 m), 31-60 0.238 -> 0.232 m (median
// 0.226 -> 0.214), twice the noise 1-20 0.751 both (draw 13 0.45 -> 0.35 m,
// draw 9 0.28 -> 0.39 m), Intel within 2 mm, the script's inputs, FR079 and
// MIT unchanged.
// Place search (`place_search`, before the rounds above): loops whose error is
// beyond any radius PSM can search. Keyframes every `place_spacing_m` of path
// get a laser place signature (nav/slam/scan_signature.h); each is compared
// with every older keyframe (at least `min_node_gap` nodes and
// `place.min_path_m` of path back), the `place.candidates` most similar below
// `place.max_distance_m` are matched by PSM from the signature's heading (and
// from a `grid_step_m` grid of 8 starts around it when that fails; overlap at
// least `grid_min_overlap`), and a match implying a correction of node i beyond
// 1 m + `place.radius_per_m` * path, or of its heading beyond 0.2 rad +
// `place.rotation_per_m` * path (at most `place.max_rotation_rad`), is
// refused, and so is one that is not unique: PSM started `place.ambiguity_m`
// off in any of 4 directions finds another pose with a residual within
// `place.ambiguity_residual_ratio` (measured on the Intel log: of 133
// supported matches 72 were wrong without these two checks, corridor aliases
// and symmetric corridors seen both ways; with them 5 of 56) -- unless the
// neighbours decide: of the match and its rivals, the one under which the
// most of the `place_disambiguation_nodes` node pairs on each side (i + d
// against j + d) land where it predicts them (see the support check below)
// is kept when it has `place_disambiguation_min_hits` such pairs and
// `place_disambiguation_margin` more than any rival (ACES: the first loop
// is closed on 8 of 8 noise draws instead of 1; with 2 pairs needed rather
// than 3, draw 39 of the tests' generator closes it too: the true match 2
// pairs, its rival 1 m along the corridor none). A match is kept
// only when another one, from a different keyframe within `place_support_path_m` of
// path, agrees with it: the two loops and the two local chains between them
// must close to `place.agree_m` + 2 % of that path and `place.agree_rad`
// (one lone match is how aliases look); or when the node
// `place_support_nodes` before or after i, matched by PSM from where this
// match predicts it against the node as far from j, lands within
// `place.agree_m` and `place.agree_rad` of the prediction (sparse logs: the
// one match kept on ACES with seed-1 noise has no partner). Before that,
// conflicts: two matches whose older nodes (or newer ones) lie within
// `place_support_path_m` of path, so that the chain on that side is short,
// put node B.i in A.i's frame by the two loops and that short chain; where
// this lies more than `place_conflict_m` + `place_conflict_fraction` of the
// longer chain's path from where the chain between A.i and B.i puts it, one
// of them is wrong. The matches are taken in order of plausibility (the
// correction a match makes to node i over the radius the search allows it,
// smallest first), and each that conflicts with one already taken is left
// out (`place_conflicts`). Reason: an alias along a corridor passes every
// check above when its neighbours are aliased too (ACES with odometry
// turning 0.03 rad more per metre, draw 13: node 5 matched with its revisit
// 268, a 7.5 m correction, and with nodes 300 and 301, 28 m further down the
// same corridor, corrections of 20-21 m, within the 10 % of path allowed;
// the chain puts 268 and 300 28 m apart, the loops at one place). With the
// check 0.24 m rms against the corrected poses, without it 3.1 m (three loops
// 6-8 m open). Measured (docs/slam.md, "Biased odometry, and place matches
// that conflict"): ACES draws 1-60 about the same (ATE 0.211 -> 0.213 m,
// loop pairs 0.0240 m both), Intel draws 1-30 0.088 -> 0.087 m, the biased
// ACES draws 0.36 -> 0.24 m and 0.51 -> 0.28 m on two of five biases (the
// others about the same), FR079 and MIT within 2 mm. Kept matches
// become loop edges that are plain least squares (a Cauchy loss from a 15 m
// error would not pull at all) until the first local round has found the
// loop edges around them, then Cauchy like the others (switched right after
// the first solve, one edge alone could not hold an 8 m closure against the
// bent chain and the loop sprang open again: ACES seed 1).
// At the end, robust edges (loops; observations unless `robust_observations`
// is off) the optimum disagrees with (squared whitened residual over
// `loop_outlier_chi2`) are removed and the graph solved again, until none is.
// The EKF's loop observations (observation edges between nodes at least
// `min_node_gap` apart) are gated (`gate_loop_observations`): when the filter
// was metres off along a corridor its gate let aliases in, and as edges from
// the start a few of them held the whole graph in a bend that the true
// closures could not undo (ACES with twice the odometry noise: references of
// nodes 125-128 re-observed from nodes 309-312, 7.35 m off; 2.37 m rms against
// the corrected poses, 0.29 m gated). Each enters at the start of a local
// round once the node it moves lies within that round's loop radius of where
// it puts the node, as the graph's own loop matches must. Those that never do
// (`late_loop_observations`; the EKF closes some loops the graph's searches do
// not reach, Intel): the run goes on with them added (least squares for one
// solve, then Cauchy, then the outlier passes). The graph is also run with
// every loop observation an edge from the start: when some never entered,
// and whenever there are loop observations at all (`compare_ungated`),
// because the gate holds back true observations too and the graph's own
// searches do not always find those loops (ACES at twice the noise, draws 3
// and 6: 1.60 and 1.35 m rms gated, 0.31 and 0.42 m so; with 0.1 rad/m more
// turn, draw 2: 2.28 -> 0.17 m). Of these two or three results the one with
// the lowest robust cost (Cauchy on robust edges) over the edges of them all
// (the input's and every loop edge any run added) is kept: on ACES draws 1-60
// 0.204 -> 0.199 m, biased ACES (5 biases, 20 draws each) no map over 1 m
// left of 3, Intel and the script's inputs within 2 mm; with the steps'
// sparse retry bound at 0.05 m (scan_odometry.h) ACES 0.197 -> 0.191 m, the
// biased ACES draws' worst mean 0.251 -> 0.239 m. docs/slam.md, "The
// ungated run, compared on every log".
// (A third run, ungated with the place candidates within reach first, was
// measured and removed: with the start grid by path it made no map better;
// docs/slam.md, "The place-reach run" and "The start grid by path".)
// Whether the graph runs ungated too is known before it starts, so with
// more than one thread (`threads`) the runs go side by side, each its own
// problem: the same bytes as one after the other, and the progress lines in
// that order (a run's are held until the runs before it are done). On 2
// cores, where the loop searches' matches already fill both, FR079 takes
// 1.4x the wall time of one run instead of 1.6x; where the solves dominate
// (the 4050-scan log) 47 -> 34 s (docs/BENCHMARKS.md, "Side by side").
// The sparse Cholesky of every solve is Eigen's simplicial LDLT (AMD order)
// unless `supernodal_cholesky`. Reason, measured (docs/BENCHMARKS.md, "The
// sparse Cholesky"): CHOLMOD's supernodal factorisation runs its copy loops
// in OpenMP regions of several threads that OMP_NUM_THREADS does not limit,
// so on 2 cores, with the two runs side by side, much of a solve was threads
// waking and waiting (FR079 driven three times, 14,373 scans: 106 s in the
// linear solver, 26 s of system time; Eigen 41 s and 2 s, the same map to
// 1e-11 m; 1.43x the wall time). The real logs here are too small to tell
// (within 2 %). Where a graph is far denser (a simulated loop driven 40
// times: 27,001 nodes, 134,176 loop edges) the supernodal one is faster (73
// against 92 s in the linear solver; 0.89x the wall time with Eigen).
// Sequential edges are plain least squares by default (`huber_sigma` = 0):
// with a Huber loss there, consistent wrong loop edges could break the chain
// instead of showing up as outliers.
// The gap. Every use of `min_node_gap` above (loop candidates, their spread
// over passes, which EKF observations are loops, place candidates) counts
// nodes, and a node is a scan: 30 nodes are 3 m of path on FR079 (a scan
// every 0.1 m), 6 m on MIT, 20 m on the subsampled Intel log and 30 m on
// ACES (one a metre). Where 30 nodes cover more than `min_gap_path_m` at the
// log's median step (the chained steps), the gap is the nodes that cover it
// (ACES 9, Intel 12-13; FR079 and MIT keep 30). Measured on ACES draws 1-20
// (9 nodes): the loop pairs' scan consistency (map_consistency.h) 0.0249 ->
// 0.0238 m, better on 19 draws and equal on one, ATE against the corrected
// poses 0.213 -> 0.207 m; Intel draws 1-10: 0.0205 -> 0.0203 m, ATE 0.087 ->
// 0.086 m. Any gap from 3 to 9 nodes gave ACES about the same (docs/slam.md).
// Standing still (OptimizePoseGraph from an EkfSlam). A scan whose matched
// steps since its graph node add up to less than `still_merge_m` and
// `still_merge_rad`, with the odometry over the same scans moving less than
// that too, joins that node: no node of its own, its pose that node's with
// the chained steps, the EKF's observations of or from it moved to the node
// (so the step matching, which runs on every scan, is unchanged). Both must
// say so: stale odometry reports no motion while the robot moves (the MIT
// log's drop-outs), and scans can fail to see motion along a corridor.
// Reason: halted scans as nodes of their own are searched for loops against
// each other, all within the radius: the MIT log with a 2000-scan halt
// inserted tried 5.8x the loop pairs and took 20.3 s in the graph instead of
// 1.8 s (relations 0.0271 m both ways). On the real logs it merges the
// scans where the robot stands: MIT 112 (the start and the end), FR079 123;
// relations MIT 0.02715 -> 0.02711 m, FR079 draws 1-3 ATE 0.0737 / 0.0727 /
// 0.0731 -> 0.0729 / 0.0721 / 0.0707 m; Intel and ACES (a scan every
// 0.7-1 m) merge none (docs/slam.md, "A robot standing still").
// The PSM matches of the loop and place searches run on `threads` threads and
// are merged in order: the result does not depend on the thread count.
// Needs EkfSlamOptions::keep_scans.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "nav/slam/ekf_slam.h"
#include "nav/slam/place_match.h"
#include "nav/slam/scan_odometry.h"
#include "nav/slam/trajectory.h"

namespace omnimerge::nav {

struct PoseGraphOptions {
  ScanOdometryOptions steps = [] {   // consecutive-scan matching; the trusted odometry the corridor prior
    ScanOdometryOptions s;             // of short steps (scan_odometry.h says why)
    s.corridor_prior_odometry_below_m = kGraphCorridorPriorOdometryBelowM;
    return s;
  }();
  bool observation_edges = true;      // the EKF's PSM observations as edges (measured: FR079 with noisy
                                      // odometry 0.356 m without them, 0.028 m with; MIT 0.028 / 0.027 m)
  bool robust_observations = true;    // ... with the loop edges' Cauchy loss and outlier removal (measured:
                                      // Intel, noisy, 0.065 m as plain least squares, 0.036 m robust)
  double loop_radius_m = 1.0;         // m, base search radius
  double loop_radius_per_m = 0.02;    // m of radius per m of path between the two nodes
  double max_loop_radius_m = 4.0;     // m, cap
  int loop_stride = 3;                // nodes; every loop_stride-th node searches
  int min_node_gap = 30;              // nodes; closer in time are not loop candidates, or fewer (below)
  double min_gap_path_m = 8.0;        // m; ... the nodes that cover this much path at the median step,
                                      // where fewer than min_node_gap do (0 = off): "The gap" above
  int max_candidates = 3;             // matches tried per searching node
  double grid_step_m = 0.75;          // m, spacing of the start grid when a direct match fails (0 = none)
  double grid_spacing_m = 4.0;        // m of path between the searching nodes that run the grid (docs/slam.md,
                                      // "The start grid by path"; 0 = every grid_every-th searching node)
  int grid_every = 4;                 // searching nodes, with grid_spacing_m 0 (the grid before 4 m of path)
  double grid_min_overlap = 0.4;      // PSM overlap a grid match needs (fraction); the largest wins
  bool place_search = true;           // loops found by place signatures, see above
  PlaceSearchOptions place;           // candidates, the match and its checks (nav/slam/place_match.h)
  double place_spacing_m = 0.7;       // m of path between keyframes
  int place_disambiguation_nodes = 4;  // nodes each side whose matches decide between aliases (0 = refuse all)
  int place_disambiguation_min_hits = 2;  // neighbour pairs the kept alias needs ...
  int place_disambiguation_margin = 2;    // ... and more than any rival by this many
  int place_support_nodes = 2;         // nodes; the predicted-support check looks this far (0 = off)
  double place_support_path_m = 6.0;  // m of path within which two matches may support each other
  double place_conflict_m = 1.0;       // m, two matches disagreeing by more than this ... (0 = no check)
  double place_conflict_fraction = 0.1;  // ... plus this fraction of the longer chain conflict
  double loop_max_seen_through = 0.15; // fraction; loop and place matches above are refused, see above
  double loop_covariance_scale = 4.0; // factor on a loop match's covariance
  double loop_cauchy_sigma = 2.0;     // sigmas, Cauchy scale of loop edges
  int rounds = 6;                     // optimise, search loops, optimise again ...
  double loop_outlier_chi2 = 16.27;   // squared whitened residual above which a loop edge is dropped (3 dof, 99.9 %)
  double huber_sigma = 0;             // sigmas, where sequential (and plain observation) losses turn linear
                                      // (0 = plain least squares)
  int max_iterations = 100;           // Ceres iterations per round
  int threads = 0;                    // threads for the loop and place searches' PSM matches, and over 1
                                      // the graph's runs side by side (0 = all the hardware has); the
                                      // result does not depend on it
  double odometry_floor_var = 1e-6;   // m^2 / rad^2 added to wheel-odometry fallback edges
  double odometry_edge_sigma_m = 0.05;      // m per axis, base of the odometry-translation edges (0 = none)
  double odometry_edge_sigma_per_m = 0.05;  // m per axis per m of step, added to the base
  bool estimate_odometry_edge_sigma = true; // that sigma scaled by the odometry's spread about the steps
                                            // (header; false: as it is) ...
  double odometry_edge_min_factor = 0.02;   // ... by this factor at least (and 1 at most)
  double odometry_edge_huber_sigma = 2.0;   // sigmas; their Huber loss (0 = plain least squares)
  bool gate_loop_observations = true;  // the EKF's loop observations enter like loop matches, see above
  bool late_loop_observations = true;  // those that never do: added at the end, and the graph run ungated
                                       // too; the lowest robust cost wins (false: left out)
  bool compare_ungated = true;         // the graph run ungated too whenever there are loop observations
  double still_merge_m = 0.01;         // m; a scan whose matched steps and odometry since its graph node both
  double still_merge_rad = 0.01;       // rad; move less than these joins that node (0 = a node per scan)
  bool supernodal_cholesky = false;    // the solves' sparse Cholesky: CHOLMOD's supernodal one (true) or
                                       // Eigen's simplicial LDLT (false); see "The sparse Cholesky" above

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("steps", steps, "consecutive-scan matching");
    v("observation_edges", observation_edges, "bool");
    v("robust_observations", robust_observations, "bool");
    v("loop_radius", loop_radius_m, "m");
    v("loop_radius_per_m", loop_radius_per_m, "m/m");
    v("max_loop_radius", max_loop_radius_m, "m");
    v("loop_stride", loop_stride, "nodes");
    v("min_node_gap", min_node_gap, "nodes");
    v("min_gap_path", min_gap_path_m, "m");
    v("max_candidates", max_candidates, "matches");
    v("grid_step", grid_step_m, "m");
    v("grid_spacing", grid_spacing_m, "m");
    v("grid_every", grid_every, "searching nodes");
    v("grid_min_overlap", grid_min_overlap, "fraction");
    v("place_search", place_search, "bool");
    v("place", place, "place search");
    v("place_spacing", place_spacing_m, "m");
    v("place_disambiguation_nodes", place_disambiguation_nodes, "nodes");
    v("place_disambiguation_min_hits", place_disambiguation_min_hits, "pairs");
    v("place_disambiguation_margin", place_disambiguation_margin, "pairs");
    v("place_support_nodes", place_support_nodes, "nodes");
    v("place_support_path", place_support_path_m, "m");
    v("place_conflict", place_conflict_m, "m");
    v("place_conflict_fraction", place_conflict_fraction, "fraction of the path");
    v("loop_max_seen_through", loop_max_seen_through, "fraction");
    v("loop_covariance_scale", loop_covariance_scale, "factor");
    v("loop_cauchy_sigma", loop_cauchy_sigma, "sigmas");
    v("rounds", rounds, "optimisations");
    v("loop_outlier_chi2", loop_outlier_chi2, "chi-square");
    v("huber_sigma", huber_sigma, "sigmas");
    v("max_iterations", max_iterations, "iterations");
    v("threads", threads, "threads");
    v("odometry_floor_var", odometry_floor_var, "m^2 or rad^2");
    v("odometry_edge_sigma", odometry_edge_sigma_m, "m");
    v("odometry_edge_sigma_per_m", odometry_edge_sigma_per_m, "m/m");
    v("estimate_odometry_edge_sigma", estimate_odometry_edge_sigma, "bool");
    v("odometry_edge_min_factor", odometry_edge_min_factor, "factor");
    v("odometry_edge_huber_sigma", odometry_edge_huber_sigma, "sigmas");
    v("gate_loop_observations", gate_loop_observations, "bool");
    v("late_loop_observations", late_loop_observations, "bool");
    v("compare_ungated", compare_ungated, "bool");
    v("still_merge", still_merge_m, "m");
    v("still_merge_rotation", still_merge_rad, "rad");
    v("supernodal_cholesky", supernodal_cholesky, "bool");
  }
};

struct PoseGraphResult {
  std::vector<TimedPose> poses;   // per node, X_MB
  int odometry_edges = 0;         // consecutive edges from wheel odometry (no match accepted)
  int step_edges = 0;             // consecutive edges from scan matching
  int bridged_steps = 0;          // of them, matched across an outlier scan (scan_odometry.h) ...
  int sparse_steps = 0;           // ... and matched on fewer points (scan_odometry.h)
  int odometry_translation_edges = 0;  // odometry translations beside scan-matched steps
  double odometry_edge_factor = 1;     // their sigma's factor (estimate_odometry_edge_sigma)
  int observation_edges = 0, loop_edges = 0;  // loop_edges: kept at the end
  std::vector<std::pair<int, int>> loop_pairs;  // nodes (older, newer) of those loop_edges
  int loop_edges_removed = 0;     // dropped as outliers
  int observation_edges_removed = 0;  // robust observation edges dropped as outliers
  int loop_candidates = 0;        // node pairs tried
  int place_matches = 0;          // place-search matches PSM accepted that passed the checks
  int place_conflicts = 0;        // of them left out: they conflict with a more plausible one
  int place_loops = 0;            // of them kept (supported) and added as edges
  int grid_matches = 0;           // extra matches from the start grid
  int matches_seen_through = 0;   // loop, grid and place matches refused: their scans see through each other
  int rounds = 0;                 // optimisations run (in the run kept)
  int node_gap = 0;               // nodes, the gap used (min_node_gap, or fewer on a sparse log)
  int loop_observations_left_out = 0;  // EKF loop observations not in the run kept
  int graph_runs = 1;             // runs compared (see above)
  std::string graph_run_kept = "gated";  // "gated", "gated, late observations" or "ungated"
  double final_cost = 0;
  int scans_merged = 0;           // scans that joined the graph node before them: standing still
};

// Progress of a long optimisation: called with one line after each stage
// (the initial solve, the place search, each loop round, each outlier pass).
using PoseGraphProgress = std::function<void(const std::string& line)>;

// Errors: invalid options, an EKF run with no nodes.
Result<PoseGraphResult> OptimizePoseGraph(const EkfSlam& slam, const PoseGraphOptions& options = {},
                                          const PoseGraphProgress& progress = nullptr);

// The graph over plain inputs (what OptimizePoseGraph builds from an EkfSlam;
// exposed for tests): per node a stamp, an initial pose, an optional scan;
// consecutive steps given; observations as extra edges.
struct PoseGraphInput {
  std::vector<double> stamps_s;             // s, per node
  std::vector<Pose2> initial;               // X_MB per node
  std::vector<const PolarScan*> scans;      // per node, nullptr when none (no loop search there)
  struct Edge {
    int a = 0, b = 0;
    Pose2 X_ab;                             // node b in node a's frame
    Eigen::Matrix3d covariance;             // of (x m, y m, theta rad)
    // A match edge (loop closure, or an EKF observation when
    // robust_observations): Cauchy loss, outlier removal.
    bool robust = false;
    bool observation = false;               // an EKF observation (counted apart)
    bool odometry = false;                  // a scaled odometry-translation edge: Huber loss (see above)
  };
  std::vector<Edge> edges;
};
Result<PoseGraphResult> OptimizeGraph(const PoseGraphInput& input, const PoseGraphOptions& options,
                                      const PoseGraphProgress& progress = nullptr);

}  // namespace omnimerge::nav
