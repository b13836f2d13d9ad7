// Laser SLAM on more real logs: the SLAM-corrected Freiburg 079, Intel
// Research Lab and ACES CARMEN logs (shared/data/laser/corrected/*.log.gz; the Intel
// one keeps one scan per 0.7-1 m, so its steps are long). Their poses are
// the reference; the odometry the filter sees is that path with seeded noise
// on every step (the model of scripts/carmen_corrected_relations.py: 1 sigma
// 5 % of the step forward + 1 cm, 2 % sideways + 0.5 cm, 10 % of the turn +
// 0.01 rad; optionally a bias: the turn grows by a fixed amount per metre
// travelled, as with a wheel radius off), and the relations are those of the
// reference poses: every consecutive pair plus pairs minutes apart within
// 2 m. Chained scan matching alone ends metres off on the loop relations;
// the pose graph must close them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "app/log_tools.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/map_consistency.h"
#include "nav/slam/pose_graph.h"
#include "nav/slam/scan_odometry.h"
#include "nav/slam/trajectory.h"
#include "robot/file_io.h"

namespace omnimerge::nav {
namespace {

std::string CorrectedLog(const std::string& name) {
  return std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/corrected/" + name + "-corrected.log.gz";
}

struct Prepared {
  std::string log;                  // raw-like CARMEN file
  std::vector<Relation> relations;
  std::vector<Relation> loops;      // the pairs minutes apart
  std::vector<TimedPose> corrected; // the corrected poses (the absolute reference)
  bool repeated_stamps = false;     // scans share stamps: the relations cannot be evaluated (ambiguous)
  std::shared_ptr<void> remove_log; // removes `log` when the last copy goes
};

// The corrected log `name` with noisy odometry (the sigmas above times
// `noise_scale`, and `turn_per_m_rad` more turn per metre), and the reference relations.
Prepared Prepare(const std::string& name, uint64_t seed, double noise_scale = 1.0, double turn_per_m_rad = 0) {
  Prepared p;
  // Named after the test and the draw: ctest runs the tests of this file in
  // parallel processes, which must not write each other's logs.
  const std::string stem = ::testing::TempDir() + "/" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "-" + name + "-" +
                           std::to_string(seed) + "-x" + std::to_string(noise_scale) + "-b" +
                           std::to_string(turn_per_m_rad);
  p.log = stem + "-noisy.clf";
  p.remove_log = std::shared_ptr<void>(nullptr, [log = p.log](void*) { std::remove(log.c_str()); });
  const Result<std::string> corrected = ReadTextFile(CorrectedLog(name));  // gzip-compressed
  EXPECT_TRUE(corrected.ok()) << corrected.status().message();
  std::istringstream in(corrected.ok() ? *corrected : "");
  std::ofstream out(p.log);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0, 1);
  std::vector<std::pair<double, Pose2>> poses;
  Pose2 noisy, previous;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<std::string> f;
    for (std::string w; ls >> w;) f.push_back(w);
    if (!f.empty() && f[0] == "ODOM") continue;
    if (f.size() < 2 || f[0] != "FLASER") {
      out << line << "\n";
      continue;
    }
    const size_t n = std::stoul(f[1]);
    if (f.size() < n + 9) continue;
    const Pose2 pose{std::stod(f[n + 2]), std::stod(f[n + 3]), std::stod(f[n + 4])};
    const double t = std::stod(f[n + 8]);
    if (poses.empty()) {
      noisy = pose;
    } else {
      Pose2 u = previous.Between(pose);
      const double d = std::hypot(u.x, u.y);
      u.x += N(rng) * noise_scale * (0.05 * d + 0.01);
      u.y += N(rng) * noise_scale * (0.02 * d + 0.005);
      u.theta += N(rng) * noise_scale * (0.1 * std::abs(u.theta) + 0.01) + turn_per_m_rad * d;
      noisy = noisy * u;
    }
    previous = pose;
    poses.emplace_back(t, pose);
    auto text = [](double v) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.6f", v);
      return std::string(buf);
    };
    for (size_t k : {n + 2, n + 5}) {  // laser pose and odometry pose: both the noisy path
      f[k] = text(noisy.x);
      f[k + 1] = text(noisy.y);
      f[k + 2] = text(noisy.theta);
    }
    for (size_t k = 0; k < f.size(); ++k) out << (k ? " " : "") << f[k];
    out << "\n";
  }
  for (size_t i = 1; i < poses.size(); ++i) {
    p.relations.push_back({poses[i - 1].first, poses[i].first, poses[i - 1].second.Between(poses[i].second)});
  }
  for (size_t i = 0; i < poses.size(); i += 5) {
    for (size_t j = i + 100; j < poses.size(); j += 7) {
      const Pose2 d = poses[i].second.Between(poses[j].second);
      if (std::hypot(d.x, d.y) < 2 && std::abs(d.theta) < 0.8) {
        p.loops.push_back({poses[i].first, poses[j].first, d});
      }
    }
  }
  p.relations.insert(p.relations.end(), p.loops.begin(), p.loops.end());
  for (const auto& [t, pose] : poses) p.corrected.push_back({t, pose});
  // In stamp order, as EvaluateAbsoluteTrajectory needs (four Intel lines are
  // stamped before the line above them).
  std::stable_sort(p.corrected.begin(), p.corrected.end(),
                   [](const TimedPose& a, const TimedPose& b) { return a.stamp_s < b.stamp_s; });
  for (size_t i = 1; i < p.corrected.size(); ++i) {
    p.repeated_stamps = p.repeated_stamps || p.corrected[i - 1].stamp_s == p.corrected[i].stamp_s;
  }
  return p;
}

struct Errors {
  RelationsError all, loops;
  AbsoluteTrajectoryError absolute;  // the graph's poses against the corrected ones
  // The reference scans' consistency at the graph's poses and at the
  // corrected ones, on the pairs the corrected poses overlap in.
  MapConsistency consistency, corrected_consistency;
  RelationsError ekf;  // the EKF's own poses, all relations
  PoseGraphResult graph;
};

// The EKF over the prepared log as `omnimerge slam` runs it, alone or for the
// pose graph (LaserLogSlamOptions), keeping the scans either way.
// `sparse_steps` false: without the retry with fewer points (scan_odometry.h).
// `free_space` false: without the free-space re-match of the steps, nor the
// free-space refusal of observations. `settling` false: without PSM's
// settling (psm.h), in the steps and the observations. `sparse_residual_m`:
// the retry's residual bound (scan_odometry.h) when positive;
// `corridor_prior_odometry_below_m`: the steps' bound for the odometry as
// the corridor prior (scan_odometry.h) when not negative.
std::optional<EkfSlam> RunEkf(const Prepared& p, bool ekf_alone, bool place_search = true, bool sparse_steps = true,
                              bool free_space = true, bool settling = true, double sparse_residual_m = 0,
                              double corridor_prior_odometry_below_m = -1) {
  EkfSlamOptions o = LaserLogSlamOptions(/*for_pose_graph=*/!ekf_alone);
  o.keep_scans = true;
  if (corridor_prior_odometry_below_m >= 0) o.steps.corridor_prior_odometry_below_m = corridor_prior_odometry_below_m;
  if (!settling) o.psm.settle_steps = o.steps.psm.settle_steps = 0;
  if (sparse_residual_m > 0) o.steps.sparse_max_residual_m = sparse_residual_m;
  if (!sparse_steps) o.steps.sparse_min_points = 0;
  o.steps.free_space_filter = o.steps.free_space_filter && free_space;
  if (!free_space) o.max_seen_through = 1.0;
  o.place_search = o.place_search && place_search;
  auto slam = EkfSlam::Create(o);
  EXPECT_TRUE(slam.ok());
  auto robot = app::OpenRecordedRun(p.log);
  EXPECT_TRUE(robot.ok()) << robot.status().message();
  if (!slam.ok() || !robot.ok()) return std::nullopt;
  EXPECT_TRUE(app::ReplayAll(**robot, *slam).ok());
  return std::move(*slam);
}

// EKF, then the pose graph, on the prepared log; the relation errors. The
// graph options' free_space_filter applies to the EKF too (its steps and
// its refusal of observations whose scans see through each other), and so
// do PSM settling off (steps.psm.settle_steps 0), the retry's residual
// bound (steps.sparse_max_residual_m) and the corridor prior's step bound
// (steps.corridor_prior_odometry_below_m).
Errors RunGraph(const Prepared& p, const PoseGraphOptions& graph_options = {}, bool sparse_steps = true) {
  Errors e;
  const std::optional<EkfSlam> slam =
      RunEkf(p, /*ekf_alone=*/false, /*place_search=*/true, sparse_steps, graph_options.steps.free_space_filter,
             /*settling=*/graph_options.steps.psm.settle_steps > 0, graph_options.steps.sparse_max_residual_m,
             graph_options.steps.corridor_prior_odometry_below_m);
  if (!slam) return e;
  // On repeated stamps the relations are ambiguous (trajectory.h): not evaluated.
  auto ekf = EvaluateRelations(slam->MapTrajectory(), p.relations);
  EXPECT_TRUE(ekf.ok() || p.repeated_stamps);
  if (ekf.ok()) e.ekf = *ekf;
  PoseGraphOptions go = graph_options;
  if (!sparse_steps) go.steps.sparse_min_points = 0;
  auto g = OptimizePoseGraph(*slam, go);
  EXPECT_TRUE(g.ok()) << g.status().message();
  if (!g.ok()) return e;
  auto all = EvaluateRelations(g->poses, p.relations);
  auto loops = EvaluateRelations(g->poses, p.loops);
  auto absolute = EvaluateAbsoluteTrajectory(g->poses, p.corrected);
  const bool relations = all.ok() && loops.ok();
  EXPECT_TRUE(relations || p.repeated_stamps);
  EXPECT_TRUE(absolute.ok());
  if (!absolute.ok() || (!relations && !p.repeated_stamps)) return e;
  if (relations) {
    e.all = *all;
    e.loops = *loops;
  }
  std::printf("ekf: all %.4f m; graph: all %.4f +- %.4f m, %.3f deg; loops %.4f m (%d); absolute %.3f m rms, "
              "%.3f m max\n",
              e.ekf.translational_error_mean, e.all.translational_error_mean, e.all.translational_error_std,
              e.all.rotational_error_mean_deg, e.loops.translational_error_mean, e.loops.relations, absolute->rmse_m,
              absolute->max_m);
  auto c = CompareWithReference(*slam, g->poses, p.corrected);
  EXPECT_TRUE(c.ok()) << c.status().message();
  if (!c.ok()) return e;
  const MapConsistency &mine = c->at_estimate, &corrected = c->at_reference;
  std::printf("consistency on %d pairs (%d loop pairs): graph %.4f m (loops %.4f, %d left out), corrected %.4f m "
              "(loops %.4f)\n",
              c->pairs, corrected.loop_pairs, mine.mean_median_m, mine.loop_mean_median_m, mine.pairs_left_out,
              corrected.mean_median_m, corrected.loop_mean_median_m);
  e.consistency = mine;
  e.corrected_consistency = corrected;
  e.absolute = *absolute;
  e.graph = std::move(*g);
  return e;
}

TEST(SlamCorrectedLog, PoseGraphClosesTheLoopsOfFreiburg079) {
  const Prepared p = Prepare("freiburg-079", 1);
  ASSERT_GT(p.loops.size(), 100u);
  const Errors e = RunGraph(p);
  EXPECT_EQ(e.all.skipped, 0);
  // docs/slam.md: 0.028 m with the script's noise; chained scan matching 0.47
  // m, its loop relations metres off. Closed loops: within 5 cm overall and on
  // the loop pairs.
  EXPECT_LT(e.all.translational_error_mean, 0.05);
  EXPECT_LT(e.loops.translational_error_mean, 0.05);
  EXPECT_LT(e.all.rotational_error_mean_deg, 1.0);
  EXPECT_GT(e.graph.loop_edges, 0);
  // The map as a whole (eval trajectory): 0.075-0.078 m rms against the
  // corrected poses; a loop left open is metres off (ACES below).
  EXPECT_LT(e.absolute.rmse_m, 0.15);
  // That 0.078 m is the corrected poses' share as much as ours: the scans
  // agree better at the graph's poses (point-to-line median 0.018 m on the
  // corrected poses' pairs, 0.033 m at the corrected poses; docs/slam.md,
  // "The floor of the absolute error").
  EXPECT_LT(e.consistency.mean_median_m, e.corrected_consistency.mean_median_m);
  EXPECT_LT(e.consistency.loop_mean_median_m, e.corrected_consistency.loop_mean_median_m);
  // The EKF alone (poses in the final map): 0.029 m over five noise draws,
  // 0.030-0.035 m as filtered poses, since scan 4089 (it fits neither
  // neighbour) is bridged; 0.070-0.078 m before, when its 0.15 rad turn stayed
  // in the map (scan_odometry.h).
  EXPECT_LT(e.ekf.translational_error_mean, 0.05);
}

TEST(SlamCorrectedLog, PoseGraphClosesTheLoopsOfTheSubsampledIntelLog) {
  // One scan per metre or so: wrong steps (a corridor matched as "no motion")
  // and loops beyond the local search radius are what this checks
  // (docs/slam.md: 0.336 m before the odometry gate, the place search and the
  // robust observation edges; 0.032 m now, with the script's noise and the test's own).
  const Prepared p = Prepare("intel", 1);
  ASSERT_GT(p.loops.size(), 30u);
  const Errors e = RunGraph(p);
  EXPECT_EQ(e.all.skipped, 0);
  EXPECT_LT(e.all.translational_error_mean, 0.07);
  EXPECT_LT(e.loops.translational_error_mean, 0.2);
  EXPECT_LT(e.all.rotational_error_mean_deg, 1.0);
  EXPECT_GT(e.graph.place_loops, 0);
  // The map as a whole: 0.08-0.10 m rms against the corrected poses (this
  // draw and the script's four, docs/slam.md), and the scans agree better
  // at the graph's poses than at the corrected ones: 0.020 against 0.029 m.
  EXPECT_LT(e.absolute.rmse_m, 0.2);
  EXPECT_LT(e.consistency.mean_median_m, e.corrected_consistency.mean_median_m);
  EXPECT_LT(e.consistency.loop_mean_median_m, e.corrected_consistency.loop_mean_median_m);
}

TEST(SlamCorrectedLog, TheCoarselyStampedCsailLogIsMappedAndScoredScanByScan) {
  // The corrected CSAIL log prints its stamps to 6 digits: 404 of its 406
  // scans repeat the stamp of the one before (docs/slam.md, CARMEN reader).
  // Read in file order, the map closes its loops (0 loop edges when all the
  // odometry came before the first scan); the trajectory error pairs the
  // scans in order (16.8 m rms over draws 1-5 when it paired every pose of a
  // stamp with the first).
  const Prepared p = Prepare("csail", 1);
  ASSERT_TRUE(p.repeated_stamps);
  const Errors e = RunGraph(p);
  EXPECT_EQ(e.absolute.poses, static_cast<int>(p.corrected.size()));
  EXPECT_EQ(e.absolute.skipped, 0);
  EXPECT_GT(e.graph.loop_edges, 50);  // 105-121 over draws 1-5
  // 0.107-0.158 m over draws 1-5, as far off as the Intel and ACES maps
  // (the corrected poses' own floor, docs/slam.md).
  EXPECT_LT(e.absolute.rmse_m, 0.3);
  // Scored on the corrected poses' pairs (none could be paired before): the
  // scans agree better at the graph's poses, 0.015 against 0.022 m (loop
  // pairs 0.022 against 0.036 m). The relations metric, which pairs by
  // stamp alone, cannot be read on this log: its relations are ambiguous.
  EXPECT_GT(e.consistency.loop_pairs, 0);
  EXPECT_LT(e.consistency.mean_median_m, e.corrected_consistency.mean_median_m);
  EXPECT_LT(e.consistency.loop_mean_median_m, e.corrected_consistency.loop_mean_median_m);
}

TEST(SlamCorrectedLog, OdometryHalfAStepShortIsOverruledByTheStartThatFindsTheStep) {
  // Intel scans at 2460.49 s and 2464.64 s, a 1 m step, with the odometry the
  // x3 stress draw of docs/slam.md gave it: 0.5 m short. PSM from that
  // odometry ends outside its gate (0.52 m from it), so the odometry was wrong
  // and the best match overall is the step (scan_odometry.h). No motion's
  // match is 2 m off the true step (residual 0.046 m); the spread start
  // 0.15 m to the side lands 3 cm off it (residual 0.012 m). The step must be
  // within 0.1 m and 0.05 rad of the corrected poses' step: neither the
  // 2 m alias (taken before spread starts counted here) nor the odometry
  // (0.5 m off) is.
  const Prepared p = Prepare("intel", 1);
  const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false, /*place_search=*/false);
  ASSERT_TRUE(slam);
  const auto& nodes = slam->nodes();
  const auto node_at = [&](double t) {
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (std::abs(nodes[i].stamp.seconds() - t) < 1e-3) return static_cast<int>(i);
    }
    return -1;
  };
  const int a = node_at(2460.49), b = node_at(2464.64);
  ASSERT_GE(a, 0);
  ASSERT_EQ(b, a + 1);
  std::optional<Pose2> truth;
  for (const Relation& r : p.relations) {
    if (std::abs(r.t1 - 2460.49) < 1e-3 && std::abs(r.t2 - 2464.64) < 1e-3) truth = r.delta;
  }
  ASSERT_TRUE(truth);
  const Pose2 odom{0.503, -0.001, -0.003};
  ScanStepMatcher steps(LaserLogSlamOptions(/*for_pose_graph=*/true).steps);
  const ScanStep s = steps.Step(*nodes[a].scan, *nodes[b].scan, odom, nodes[b].odom_cov);
  std::printf("true step %.3f %.3f %.3f, taken %.3f %.3f %.3f (guess %d, residual %.4f m)\n", truth->x,
              truth->y, truth->theta, s.X_PC.x, s.X_PC.y, s.X_PC.theta, s.guess, s.residual_m);
  EXPECT_TRUE(s.matched);
  EXPECT_TRUE(s.odometry_trusted);
  EXPECT_LT(TranslationDistance(s.X_PC, *truth), 0.1);
  EXPECT_LT(RotationDistance(s.X_PC, *truth), 0.05);
}

TEST(SlamCorrectedLog, ABigTurnHalfARadianOffIsFoundFromTheWideStarts) {
  // ACES with twice the noise, draw 2 of this generator, scans 168 -> 169: a
  // 1.37 rad turn over 0.5 m that the odometry says is 1.92 rad. No start
  // within PSM's orientation search of the odometry finds it (scan_odometry.h,
  // "Wide turns"); from the odometry turned by 0.6-0.9 rad PSM lands 0.02-0.12 m
  // and at most 0.02 rad from the true step. The step must be within 0.15 m
  // and 0.05 rad of the corrected poses' step: the odometry is 0.45 m and 0.55 rad off.
  const Prepared p = Prepare("aces", 2, 2.0);
  const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false, /*place_search=*/false);
  ASSERT_TRUE(slam);
  const auto& nodes = slam->nodes();
  const int a = 168, b = 169;
  ASSERT_GT(static_cast<int>(nodes.size()), b);
  ASSERT_NEAR(p.relations[a].t1, nodes[a].stamp.seconds(), 1e-3);
  ASSERT_NEAR(p.relations[a].t2, nodes[b].stamp.seconds(), 1e-3);
  const Pose2 truth = p.relations[a].delta;
  const Pose2 odom = nodes[a].X_OB.Between(nodes[b].X_OB);
  ASSERT_GT(RotationDistance(odom, truth), 0.5);
  ScanOdometryOptions options = LaserLogSlamOptions(/*for_pose_graph=*/true).steps;
  ScanStepMatcher steps(options);
  const ScanStep s = steps.Step(*nodes[a].scan, *nodes[b].scan, odom, nodes[b].odom_cov);
  std::printf("true step %.3f %.3f %.3f, odometry %.3f %.3f %.3f, taken %.3f %.3f %.3f (guess %d, residual %.4f m)\n",
              truth.x, truth.y, truth.theta, odom.x, odom.y, odom.theta, s.X_PC.x, s.X_PC.y, s.X_PC.theta, s.guess,
              s.residual_m);
  EXPECT_TRUE(s.matched);
  EXPECT_GE(s.guess, 9);  // a wide start won
  EXPECT_LT(TranslationDistance(s.X_PC, truth), 0.15);
  EXPECT_LT(RotationDistance(s.X_PC, truth), 0.05);
  // Without the wide starts (and without the retry with fewer points, which
  // then lands 0.38 m off the step) the step is the odometry.
  options.wide_turns = 0;
  options.sparse_min_points = 0;
  const ScanStep f = ScanStepMatcher(options).Step(*nodes[a].scan, *nodes[b].scan, odom, nodes[b].odom_cov);
  EXPECT_FALSE(f.matched);
  EXPECT_GT(RotationDistance(f.X_PC, truth), 0.5);
}

TEST(SlamCorrectedLog, LongStepsDownANarrowCorridorAreMatchedOnFewerPoints) {
  // Intel, one scan per metre: steps 890 -> 898 run down a corridor about
  // 1.3 m wide (median range 0.65 m). A metre on, most of the walls the
  // previous scan saw beside it are behind the laser's 180 degrees: PSM keeps
  // 18-29 points for the translation (it needs 30) or 22 % overlap (it needs
  // 25 %) and refuses. As odometry fallbacks those steps are hinges that loop
  // matches bend: on this generator's draw 4, matches to a look-alike place
  // 4.7 m away pulled the tail 5.8 m off and the map was 0.70 m rms.
  // The retry with fewer points (scan_odometry.h) matches each within 0.15 m
  // and 0.05 rad of the corrected poses' step (measured: 0.09 m and 0.024 rad
  // at most on this draw, 0.12 m and 0.034 rad on draws 6 and 9), and the map
  // closes: 0.09 m rms (the control 0.62 m since the graph's ungated run,
  // pose_graph.h).
  const Prepared p = Prepare("intel", 4);
  const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false, /*place_search=*/false);
  ASSERT_TRUE(slam);
  const auto& nodes = slam->nodes();
  ASSERT_GT(nodes.size(), 899u);
  ScanOdometryOptions options = LaserLogSlamOptions(/*for_pose_graph=*/true).steps;
  ScanStepMatcher steps(options);
  options.sparse_min_points = 0;
  ScanStepMatcher strict(options);
  int sparse = 0;
  for (int i = 886; i <= 898; ++i) {
    SCOPED_TRACE("step to node " + std::to_string(i));
    const Relation& truth = p.relations[i - 1];
    ASSERT_NEAR(truth.t1, nodes[i - 1].stamp.seconds(), 1e-3);
    ASSERT_NEAR(truth.t2, nodes[i].stamp.seconds(), 1e-3);
    const Pose2 odom = nodes[i - 1].X_OB.Between(nodes[i].X_OB);
    const ScanStep s = steps.Step(*nodes[i - 1].scan, *nodes[i].scan, odom, nodes[i].odom_cov);
    const ScanStep f = strict.Step(*nodes[i - 1].scan, *nodes[i].scan, odom, nodes[i].odom_cov);
    EXPECT_TRUE(s.matched);
    EXPECT_LT(TranslationDistance(s.X_PC, truth.delta), 0.15);
    EXPECT_LT(RotationDistance(s.X_PC, truth.delta), 0.05);
    EXPECT_EQ(s.sparse, !f.matched);  // the retry runs only where PSM refused every start
    sparse += s.sparse;
  }
  EXPECT_GE(sparse, 6);
  // The control also leaves out five later changes, each of which closes
  // this map without the retry as well (0.096, 0.098, 0.099, 0.109 and 0.130
  // m rms): the odometry-translation edges beside the matched steps around
  // the hinge (pose_graph.h), the place disambiguation needing 2 neighbour
  // pairs instead of 3, the free-space re-match of the steps
  // (scan_odometry.h), refusing loop matches whose scans see through each
  // other, and leaving out place matches that conflict (pose_graph.h); and
  // PSM settling (psm.h; 0.096 m without the retry) and the odometry as the
  // prior of short corridor steps (scan_odometry.h; 0.098 m).
  PoseGraphOptions before;
  before.place_conflict_m = 0;
  before.odometry_edge_sigma_m = 0;
  before.place_disambiguation_min_hits = 3;
  before.steps.free_space_filter = false;
  before.loop_max_seen_through = 1.0;
  before.steps.psm.settle_steps = 0;
  before.steps.corridor_prior_odometry_below_m = 0;
  const Errors closed = RunGraph(p), bent = RunGraph(p, before, /*sparse_steps=*/false);
  EXPECT_LT(closed.absolute.rmse_m, 0.2);
  EXPECT_GT(bent.absolute.rmse_m, 0.4);
}

TEST(SlamCorrectedLog, OdometryTranslationEdgesHoldTheAlongTrackMotionPsmCannotSee) {
  // ACES, one scan per metre, this generator's draw 14. Two things PSM sees
  // poorly along a corridor: walking back north at x = -1 m (nodes 313 ->
  // 322) a person keeps pace 1.2-1.8 m ahead on the left, and PSM matches
  // steps short (draw 8: four, 0.14-0.22 m at 0.02-0.06 m sigma); at the
  // junction (23, -19) the turn-around nodes 417-420 match the southbound
  // pass 63-72 1.75 m along the vertical corridor, four consistent loop
  // edges. Scan-matched steps alone let the chain bend to them: 0.51 m rms,
  // the chain 313 -> 322 0.75 m short. With the odometry's translation beside
  // each trusted step (0.05 m + 5 % sigma per axis; the generator's
  // along-track noise is 5 % + 0.01 m) the chain bends less, the loop rounds
  // find the junction's true matches (11 kept, 0.15 m off at most) and the
  // outlier pass drops the aliases (1.4 and 2.0 m off): 0.25 m rms, the
  // chain 0.48 m short. The control also leaves out the free-space re-match
  // of the steps (scan_odometry.h), which makes the steps of both runs
  // closer; with it this draw's map is 0.20 m rms, without the odometry
  // edges 0.21 m (the chain 0.28 m short). It leaves out the node gap in
  // path too (pose_graph.h, min_gap_path_m): with it alone, 0.26 m without
  // the odometry edges; and PSM settling (psm.h), and the retry's residual
  // bound of 0.05 m (scan_odometry.h; with it the control is 0.33 m). With
  // them and the graph's ungated run (pose_graph.h) the map is 0.16 m rms,
  // the control 0.51 m; with the place-reach run too (since removed)
  // the control is 0.26 m, the chain 0.53 m short. The control keeps the
  // start grid on every 4th searching node: with the grid by path
  // (pose_graph.h, grid_spacing_m) it is 0.31 m, the chain 0.54 m short.
  const Prepared p = Prepare("aces", 14);
  PoseGraphOptions no_odometry_edges;
  no_odometry_edges.odometry_edge_sigma_m = 0;
  no_odometry_edges.steps.free_space_filter = false;
  no_odometry_edges.min_gap_path_m = 0;
  no_odometry_edges.steps.psm.settle_steps = 0;
  no_odometry_edges.steps.sparse_max_residual_m = 0.04;
  no_odometry_edges.grid_spacing_m = 0;
  const Errors with = RunGraph(p), without = RunGraph(p, no_odometry_edges);
  ASSERT_EQ(with.graph.poses.size(), p.corrected.size());
  ASSERT_EQ(without.graph.poses.size(), p.corrected.size());
  EXPECT_GT(with.graph.odometry_translation_edges, 400);  // of 439 steps
  EXPECT_EQ(without.graph.odometry_translation_edges, 0);
  const auto chain_shortfall_m = [&](const Errors& e) {
    const Pose2 truth = p.corrected[313].pose.Between(p.corrected[322].pose);
    const Pose2 est = e.graph.poses[313].pose.Between(e.graph.poses[322].pose);
    return std::hypot(truth.x, truth.y) - std::hypot(est.x, est.y);
  };
  EXPECT_GT(chain_shortfall_m(without), 0.6);
  EXPECT_LT(chain_shortfall_m(with), 0.55);
  EXPECT_GT(without.absolute.rmse_m, 0.45);
  EXPECT_LT(with.absolute.rmse_m, 0.32);
}

TEST(SlamCorrectedLog, LoopMatchesWhoseScansSeeThroughEachOtherAreRefused) {
  // ACES, this generator's draw 5: loop matches that put one scan's points
  // where the other's beams passed (more than 15 % of their points; the true
  // loop matches of draws 1-8 have 8.5 % at most, pose_graph.h) are refused.
  // Measured: 0.21 m rms with the check, 0.48 m without (0.19 m with the
  // later changes). The control also leaves out five later changes, each of
  // which closes this map without the check as well: the node gap in path
  // (pose_graph.h; 0.23 m), PSM settling (psm.h; 0.21 m), the graph's
  // ungated run (pose_graph.h; 0.22 m), the retry's residual bound of 0.05 m
  // (scan_odometry.h; 0.21 m) and the place-reach run (since removed;
  // 0.22 m); and it keeps the start grid on every 4th searching node
  // (with the grid by path, pose_graph.h grid_spacing_m: 0.22 m).
  const Prepared p = Prepare("aces", 5);
  PoseGraphOptions unchecked;
  unchecked.loop_max_seen_through = 1.0;
  unchecked.min_gap_path_m = 0;
  unchecked.steps.psm.settle_steps = 0;
  unchecked.compare_ungated = false;
  unchecked.steps.sparse_max_residual_m = 0.04;
  unchecked.grid_spacing_m = 0;
  const Errors checked = RunGraph(p), open = RunGraph(p, unchecked);
  EXPECT_GT(checked.graph.matches_seen_through, 0);
  EXPECT_EQ(open.graph.matches_seen_through, 0);
  EXPECT_LT(checked.absolute.rmse_m, 0.3);
  EXPECT_GT(open.absolute.rmse_m, 0.4);
}

TEST(SlamCorrectedLog, PoseGraphClosesTheFirstAcesLoopThroughAnAliasedCorridor) {
  // ACES, one scan per metre: the first revisit comes after 170 m and metres
  // of drift, in a corridor where PSM started 1 m along it fits as well. The
  // neighbours' matches (4 nodes each side) pick the true alias. Measured on
  // draws 1-8: loops 0.04-0.06 m with the disambiguation; 6 of 8 draws stay
  // 3.4-7.4 m open when every ambiguous match is refused and the EKF's loop
  // observations are edges from the start (draw 1: 4.5 m, 2.8 m rms). (Draw
  // 2, 9.7 m open that way before the retry with fewer points of
  // scan_odometry.h, now closes.)
  // Draw 39: the start's keyframe against node 268, the true match with 2
  // neighbour pairs and its rival 1 m along the corridor none; needing 3
  // pairs left the loop open (4.1 m rms; 7.0 m with PSM settling, psm.h,
  // and the control leaves out the graph's ungated run, pose_graph.h, which
  // closes it with 3 pairs too, and so do the retry's residual bound of
  // 0.05 m, scan_odometry.h, and the place-reach run, since removed: 0.24 m).
  // The draw 1 control leaves out settling.
  PoseGraphOptions refuse_ambiguous;
  refuse_ambiguous.place_disambiguation_nodes = 0;
  refuse_ambiguous.gate_loop_observations = false;
  refuse_ambiguous.steps.free_space_filter = false;
  refuse_ambiguous.steps.psm.settle_steps = 0;
  PoseGraphOptions three_pairs;
  three_pairs.place_disambiguation_min_hits = 3;
  three_pairs.steps.free_space_filter = false;
  three_pairs.compare_ungated = false;
  three_pairs.steps.sparse_max_residual_m = 0.04;
  for (uint64_t seed : {1, 2, 4, 39}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const Prepared p = Prepare("aces", seed);
    ASSERT_GE(p.loops.size(), 6u);
    const Errors e = RunGraph(p);
    EXPECT_EQ(e.all.skipped, 0);
    EXPECT_LT(e.all.translational_error_mean, 0.07);
    EXPECT_LT(e.loops.translational_error_mean, 0.5);
    // The map as a whole: 0.14-0.22 m rms on these draws (the script's
    // inputs: docs/slam.md, "The map as a whole"), and 4.7-7.0 m with the
    // first loop open (below).
    EXPECT_LT(e.absolute.rmse_m, 0.5);
    // The scans agree better at the graph's poses than at the corrected ones
    // (0.023 against 0.027 m): 0.15-0.41 m is the floor these poses allow.
    EXPECT_LT(e.consistency.mean_median_m, e.corrected_consistency.mean_median_m);
    EXPECT_LT(e.consistency.loop_mean_median_m, e.corrected_consistency.loop_mean_median_m);
    // An open loop shows in the consistency alone, without the corrected
    // poses' positions: 44-57 pairs have too few points within 0.3 m to
    // score (none closed), and the loop pairs that do score lie further apart
    // (0.033-0.072 m median against 0.024-0.025 m closed).
    const auto expect_open = [&](const Errors& open) {
      EXPECT_GT(open.consistency.pairs_left_out, 20);
      EXPECT_GT(open.consistency.loop_mean_median_m, 1.2 * e.consistency.loop_mean_median_m);
    };
    if (seed == 1) {
      const Errors open = RunGraph(p, refuse_ambiguous);
      EXPECT_GT(open.loops.translational_error_mean, 3.0);
      EXPECT_GT(open.absolute.rmse_m, 2.0);
      expect_open(open);
    }
    if (seed == 39) {
      const Errors open = RunGraph(p, three_pairs);
      EXPECT_GT(open.absolute.rmse_m, 2.0);
      expect_open(open);
    }
  }
}

TEST(SlamCorrectedLog, TheNodeGapInPathMakesTheSparseAcesMapMoreConsistent) {
  // ACES has one scan a metre: 30 nodes are 30 m, so revisits closer along
  // the path were neither loop candidates nor loop observations. With the gap
  // at 8 m of path (9 nodes here; pose_graph.h) the scans of the loop pairs
  // agree better (map_consistency.h; measured on draws 1-20: 19 better, one
  // equal). Draws 3 and 13: loop pairs 0.0256 -> 0.0238 and 0.0263 -> 0.0243
  // m on their own pairs.
  PoseGraphOptions nodes_only;
  nodes_only.min_gap_path_m = 0;
  for (const uint64_t seed : {3, 13}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const Prepared p = Prepare("aces", seed);
    const Errors path = RunGraph(p), nodes = RunGraph(p, nodes_only);
    EXPECT_EQ(path.graph.node_gap, 9);
    EXPECT_EQ(nodes.graph.node_gap, 30);
    EXPECT_LT(path.consistency.loop_mean_median_m, nodes.consistency.loop_mean_median_m - 0.001);
    EXPECT_LT(path.absolute.rmse_m, 0.3);
  }
}

TEST(SlamCorrectedLog, TheStartGridSpacedByPathClosesACorridorDrivenTwice) {
  // ACES, this generator's draw 21: a corridor driven twice (right of the
  // middle junction in `eval trajectory --picture`) stays 0.5 m apart
  // between its passes when the start grid runs on every 4th searching node;
  // with it on nodes 4 m of path apart (pose_graph.h, grid_spacing_m) the
  // passes lie together: measured 0.288 -> 0.188 m rms, 234 -> 254 loop
  // edges.
  PoseGraphOptions by_nodes;
  by_nodes.grid_spacing_m = 0;
  const Prepared p = Prepare("aces", 21);
  const Errors by_path = RunGraph(p), every_4th = RunGraph(p, by_nodes);
  EXPECT_LT(by_path.absolute.rmse_m, 0.23);
  EXPECT_GT(every_4th.absolute.rmse_m, by_path.absolute.rmse_m + 0.06);
  EXPECT_GT(by_path.graph.loop_edges, every_4th.graph.loop_edges);
}

TEST(SlamCorrectedLog, APlaceMatchThatConflictsWithAMorePlausibleOneIsLeftOut) {
  // ACES whose odometry turns 0.03 rad more per metre, draw 13: the place
  // search matches node 5 (the start, heading down the west corridor) with
  // its revisit 268 (a 7.5 m correction) and with nodes 300 and 301, 28 m
  // further down the same corridor (corrections of 20-21 m, within the 10 %
  // of path the search allows). Through node 5 the two put nodes 268 and 300
  // at one place while 32 steps of chain between them say 28 m; the more
  // plausible (the smaller correction for its radius) is kept (pose_graph.h).
  // Measured: 0.21 m rms against the corrected poses, 3.1 m without the check
  // (three loops left 6-8 m open). The control also leaves out the graph's
  // ungated run and the place-reach run (since removed), with either of which it
  // closes without the check too (0.22 and 0.20 m).
  PoseGraphOptions no_check;
  no_check.place_conflict_m = 0;
  no_check.compare_ungated = false;
  const Prepared p = Prepare("aces", 13, 1.0, 0.03);
  const Errors checked = RunGraph(p), unchecked = RunGraph(p, no_check);
  EXPECT_GE(checked.graph.place_conflicts, 1);
  EXPECT_EQ(unchecked.graph.place_conflicts, 0);
  EXPECT_LT(checked.absolute.rmse_m, 0.4);
  EXPECT_GT(unchecked.absolute.rmse_m, 2.0);
}

TEST(SlamCorrectedLog, AnEkfAliasDoesNotBendTheAcesMapWithTwiceTheNoise) {
  // With twice the odometry noise the EKF re-observes references of the first
  // pass from metres along a corridor (ACES x2 of scripts/carmen_corrected_relations.py:
  // nodes 125-128 from 309-312, 7.35 m off). As edges from the start they held
  // the graph in a bend the true closures could not undo. Gated like the
  // graph's own loop matches they do not enter (pose_graph.h). Measured on
  // this generator's draw 9 at twice the noise (PSM settling on, psm.h): two
  // such observations, nodes 129 and 130 from 312 and 311, 4.8 m off; 0.23 m
  // rms gated against 1.56 m ungated (the control leaves out the retry's
  // residual bound of 0.05 m, scan_odometry.h, with which it is 0.23 m). (Before settling, draw 3: 0.26 m gated,
  // 3.1 m ungated; with settling that draw's EKF has no such alias, and its
  // gated run is the one that leaves loops open, see the next test.)
  PoseGraphOptions ungated;
  ungated.gate_loop_observations = false;
  ungated.steps.sparse_max_residual_m = 0.04;
  const Prepared p = Prepare("aces", 9, 2.0);
  const Errors gated = RunGraph(p), bent = RunGraph(p, ungated);
  EXPECT_LT(gated.absolute.rmse_m, 0.5);
  EXPECT_GT(bent.absolute.rmse_m, 1.2);
}

TEST(SlamCorrectedLog, TheGatedRunLosesToTheUngatedOneWhenItLeavesLoopsOpen) {
  // The gate (previous test) also holds back true loop observations, and the
  // graph's own searches do not always find those loops. ACES whose odometry
  // turns 0.1 rad more per metre: draw 17 0.99 m rms gated alone, draw 2
  // 0.41 m. The graph run ungated as well, the lower robust cost over both
  // runs' edges kept (pose_graph.h, compare_ungated): 0.19 and 0.16 m, the
  // ungated run kept. (Before the retry's residual bound of 0.05 m,
  // scan_odometry.h: ACES at twice the noise draw 3 1.60 -> 0.31 m, and the
  // biased draw 2 2.28 -> 0.17 m; with the bound draw 3 closes gated.)
  // Where the ungated run is the bent one (previous test) the cost keeps the
  // gated run. Both runs keep the start grid on every 4th searching node:
  // with the grid by path (pose_graph.h, grid_spacing_m) both draws close
  // gated alone (0.17 and 0.16 m).
  PoseGraphOptions compare;
  compare.grid_spacing_m = 0;
  PoseGraphOptions gated_only = compare;
  gated_only.compare_ungated = false;
  for (const uint64_t seed : {17, 2}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const Prepared p = Prepare("aces", seed, 1.0, 0.1);
    const Errors compared = RunGraph(p, compare), open = RunGraph(p, gated_only);
    EXPECT_EQ(compared.graph.graph_run_kept, "ungated");
    EXPECT_EQ(open.graph.graph_runs, 1);
    EXPECT_LT(compared.absolute.rmse_m, 0.3);
    EXPECT_GT(open.absolute.rmse_m, compared.absolute.rmse_m + 0.2);
  }
}

TEST(SlamCorrectedLog, TheEkfRefusesObservationsWhoseScansSeeThroughEachOther) {
  // The EKF alone on ACES: an observation that puts one scan's points where
  // the other's beams passed (more than 15 % of them) is refused
  // (ekf_slam.h); an EKF cannot take a wrong update back. Measured, ATE
  // against the corrected poses without / with, on draws 1-24 (PSM settling
  // on, psm.h; the retry's residual bound 0.05 m, scan_odometry.h): 0.373 /
  // 0.339 m on average, better on 11 draws by 0.006-0.21 m, worse on draw 11
  // by 0.16 m, the same on the rest; draw 8 0.40 / 0.29 m, draw 21 0.74 /
  // 0.57 m, draw 22 0.54 / 0.32 m. (Before the bound: draws 5, 9 and 22, 0.60
  // / 0.33, 0.38 / 0.26 and 0.55 / 0.33 m; before settling: draw 1 0.68 /
  // 0.40 m, draw 9 0.84 / 0.32 m, draw 11 1.76 / 0.52 m.)
  for (uint64_t seed : {8, 21, 22}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const Prepared p = Prepare("aces", seed);
    double rmse[2] = {0, 0};
    for (int with = 0; with < 2; ++with) {
      const std::optional<EkfSlam> slam =
          RunEkf(p, /*ekf_alone=*/true, /*place_search=*/true, /*sparse_steps=*/true, /*free_space=*/with == 1);
      ASSERT_TRUE(slam);
      auto e = EvaluateAbsoluteTrajectory(slam->MapTrajectory(), p.corrected);
      ASSERT_TRUE(e.ok());
      rmse[with] = e->rmse_m;
      EXPECT_EQ(slam->stats().matches_seen_through > 0, with == 1);
    }
    std::printf("EKF alone: %.3f m rms without the free-space refusal, %.3f m with\n", rmse[0], rmse[1]);
    EXPECT_LT(rmse[1], 0.6);
    EXPECT_LT(rmse[1], rmse[0] - 0.1);
  }
}

TEST(SlamCorrectedLog, EkfPlaceSearchClosesTheFirstAcesLoop) {
  // The EKF alone: the first revisit comes after 170 m, metres off, and its
  // covariance claims far less (re-observations along the way are fused as
  // independent), so its own gated search may never try the start. The laser
  // place search (ekf_slam.h) proposes it, later references confirm it, and
  // the trusted iterated update closes it. Measured, loop relations without /
  // with: 6.7 / 0.78, 15.4 / 0.42, 6.4 / 0.31 m (before the steps' odometry
  // prior, docs/slam.md: 0.45 / 0.06, 8.1 / 0.63, 1.4 / 0.06 m; before
  // skip_step_reference too: 8.8 / 0.44, 9.9 / 0.53, 4.0 / 0.21 m). What is
  // left is the EKF spreading the correction by its own correlations, not the
  // match (centimetres): under a metre on every draw.
  int open_without = 0;
  for (uint64_t seed : {1, 2, 4}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const Prepared p = Prepare("aces", seed);
    double loops[2] = {0, 0};  // m, loop relations' mean error without / with the place search
    for (int with = 0; with < 2; ++with) {
      const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/true, /*place_search=*/with == 1);
      ASSERT_TRUE(slam);
      auto e = EvaluateRelations(slam->MapTrajectory(), p.loops);
      ASSERT_TRUE(e.ok());
      loops[with] = e->translational_error_mean;
      if (with == 1) {
        EXPECT_GE(slam->stats().place_closures, 1);
      }
    }
    std::printf("EKF loops: %.3f m without the place search, %.3f m with\n", loops[0], loops[1]);
    open_without += loops[0] > 2.0;
    EXPECT_LT(loops[1], 1.0);
    EXPECT_LT(loops[1], loops[0]);
  }
  EXPECT_GE(open_without, 1) << "the premise: without the place search some draw leaves the loop open";
}

// The EKF's consecutive nodes stepped again with `options` (the same scans
// and odometry): `each(step, truth)` with the corrected poses' step.
template <typename F>
void RestepNodes(const Prepared& p, const EkfSlam& slam, const ScanOdometryOptions& options, F each) {
  ScanStepMatcher steps(options);
  const auto& nodes = slam.nodes();
  ASSERT_LE(nodes.size(), p.relations.size() + 1);
  for (size_t i = 1; i < nodes.size(); ++i) {
    const Pose2 odom = nodes[i - 1].X_OB.Between(nodes[i].X_OB);
    const ScanStep s = steps.Step(*nodes[i - 1].scan, *nodes[i].scan, odom, nodes[i].odom_cov);
    each(s, p.relations[i - 1].delta);  // the consecutive pairs come first
  }
}

// A wrong step: more than 0.15 m or 0.03 rad off.
bool WrongStep(const ScanStep& s, const Pose2& truth) {
  return TranslationDistance(s.X_PC, truth) > 0.15 || std::abs(NormalizeAngle(s.X_PC.theta - truth.theta)) > 0.03;
}

TEST(SlamCorrectedLog, SpreadStartsMakeTheAcesStepsCloserToTheTruth) {
  // ACES steps are a metre and up to 40 degrees: some have a basin none of
  // odometry, constant velocity and no motion lands in. Six more starts around
  // trusted odometry (scan_odometry.h) must give fewer wrong steps (over
  // 0.15 m or 0.03 rad off) and less heading drift, on the same scans and
  // odometry. Measured on draws 1-4: 38 -> 37, 34 -> 31, 40 -> 32, 36 -> 32
  // wrong of 439; summed heading error 0.94-1.24 -> 0.52-0.74 rad.
  const Prepared p = Prepare("aces", 2);
  const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false);
  ASSERT_TRUE(slam);
  const auto& nodes = slam->nodes();
  ASSERT_GT(nodes.size(), 400u);
  int wrong[2] = {0, 0};
  double drift[2] = {0, 0};  // rad, summed heading error
  for (int spread = 0; spread < 2; ++spread) {
    ScanOdometryOptions so = LaserLogSlamOptions().steps;
    so.spread_guesses = spread == 1;
    RestepNodes(p, *slam, so, [&](const ScanStep& s, const Pose2& truth) {
      drift[spread] += NormalizeAngle(s.X_PC.theta - truth.theta);
      wrong[spread] += WrongStep(s, truth);
    });
  }
  std::printf("wrong steps %d -> %d of %zu, summed heading error %.3f -> %.3f rad\n", wrong[0], wrong[1],
              nodes.size() - 1, drift[0], drift[1]);
  EXPECT_LT(wrong[1], wrong[0]);
  EXPECT_LT(std::abs(drift[1]), std::abs(drift[0]));
}

TEST(SlamCorrectedLog, APsmMatchCyclingWithinMillimetresIsAccepted) {
  // ACES steps 130 -> 131 and 414 -> 415 were odometry fallbacks on every
  // noise draw: PSM started from the corrected poses' own step does not
  // converge in 40 iterations, but its last steps are millimetres (2.4 mm /
  // 1.4 mrad, 1.7 mm / 0.1 mrad), cycling around an answer 1-4 cm and 0.01
  // rad from the corrected step. Settling (psm.h: 4 steps within 5 mm and
  // 5 mrad, set here as measured) accepts such a match; it must not be a
  // wrong step by the bound of the tests below.
  const Prepared p = Prepare("aces", 1);
  const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false);
  ASSERT_TRUE(slam);
  const auto& nodes = slam->nodes();
  ASSERT_GT(nodes.size(), 416u);
  PsmOptions strict = LaserLogSlamOptions(/*for_pose_graph=*/true).steps.psm;
  strict.settle_steps = 0;
  PsmOptions settle = strict;
  settle.settle_steps = 4;
  settle.settle_translation_m = 0.005;
  settle.settle_rotation_rad = 0.005;
  for (const int i : {131, 415}) {
    SCOPED_TRACE("step to node " + std::to_string(i));
    const Relation& truth = p.relations[i - 1];
    ASSERT_NEAR(truth.t2, nodes[i].stamp.seconds(), 1e-3);
    const PsmMatch cycling = PolarScanMatcher(strict).Match(*nodes[i - 1].scan, *nodes[i].scan, truth.delta);
    const PsmMatch settled = PolarScanMatcher(settle).Match(*nodes[i - 1].scan, *nodes[i].scan, truth.delta);
    EXPECT_EQ(cycling.outcome, PsmOutcome::kNotConverged) << cycling.why;
    ASSERT_TRUE(settled.ok()) << settled.why;
    EXPECT_FALSE(WrongStep(StepFromMatch(settled), truth.delta));
  }
}

TEST(SlamCorrectedLog, FreeSpaceRematchMakesTheAcesStepsCloserToTheTruth) {
  // ACES (people walk its corridors; one keeps pace with the robot at x =
  // -1 m): the same scans and odometry stepped with and without dropping the
  // points either scan saw through (scan_odometry.h) must give fewer wrong
  // steps (over 0.15 m or 0.03 rad off). Measured on draws 1-4: 23 -> 19,
  // 19 -> 17, 27 -> 23, 20 -> 18 of 439.
  int wrong[2] = {0, 0}, rematched = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const Prepared p = Prepare("aces", seed);
    const std::optional<EkfSlam> slam = RunEkf(p, /*ekf_alone=*/false);
    ASSERT_TRUE(slam);
    ASSERT_GT(slam->nodes().size(), 400u);
    for (int filter = 0; filter < 2; ++filter) {
      ScanOdometryOptions so = LaserLogSlamOptions().steps;
      so.free_space_filter = filter == 1;
      RestepNodes(p, *slam, so, [&](const ScanStep& s, const Pose2& truth) {
        wrong[filter] += WrongStep(s, truth);
        rematched += s.seen_through > 0;
      });
    }
  }
  std::printf("wrong steps %d -> %d over draws 1-4, %d re-matched\n", wrong[0], wrong[1], rematched);
  EXPECT_LT(wrong[1], wrong[0] - 5);  // measured 89 -> 77
  EXPECT_GT(rematched, 200);          // measured 554 of 1756
}

}  // namespace
}  // namespace omnimerge::nav

