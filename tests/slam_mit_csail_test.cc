// Laser SLAM on real data: the MIT CSAIL CARMEN log with the relations of
// Kümmerle et al. 2009 (shared/data/laser/mit-csail.{clf,relations}). The
// EKF and the pose graph must reach the figures docs/slam.md reports: the EKF
// better than the published RBPF (gmapping, 0.049 m), the graph better than
// that too, and loop closures (relations minutes apart) as accurate as the
// local ones within a factor, i.e. the loops are closed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <random>
#include <variant>

#include "app/log_tools.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/pose_graph.h"
#include "nav/slam/trajectory.h"
#include "robot/carmen_log.h"

namespace omnimerge::nav {
namespace {

const std::string kLog = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/mit-csail.clf";
const std::string kRelations = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/mit-csail.relations";

// Published figures on this log (Kümmerle et al. 2009, Table 1), m.
constexpr double kRbpfMeanM = 0.049;

struct Split {
  RelationsError all, local, loops;  // loops: t2 - t1 > 2 s (closures minutes apart)
};

Split Evaluate(const std::vector<TimedPose>& poses, const std::vector<Relation>& rel) {
  std::vector<Relation> local, loops;
  for (const Relation& r : rel) (std::abs(r.t2 - r.t1) > 2 ? loops : local).push_back(r);
  Split s;
  auto a = EvaluateRelations(poses, rel);
  auto b = EvaluateRelations(poses, local);
  auto c = EvaluateRelations(poses, loops);
  EXPECT_TRUE(a.ok() && b.ok() && c.ok());
  if (a.ok()) s.all = *a;
  if (b.ok()) s.local = *b;
  if (c.ok()) s.loops = *c;
  return s;
}

void Print(const char* name, const Split& s) {
  std::printf("%s: all %.4f +- %.4f m, %.3f +- %.3f deg; local %.4f m; loops %.4f m (%d)\n", name,
              s.all.translational_error_mean, s.all.translational_error_std,
              s.all.rotational_error_mean_deg, s.all.rotational_error_std_deg,
              s.local.translational_error_mean, s.loops.translational_error_mean,
              s.loops.relations);
}

TEST(SlamMitCsail, EkfAndPoseGraphBeatTheRbpfOnTheRelationsMetric) {
  auto rel = ReadRelations(kRelations);
  ASSERT_TRUE(rel.ok()) << rel.status().message();
  // As `omnimerge slam` runs it: the EKF alone, and the EKF for the graph.
  const auto run = [](bool ekf_alone) -> std::optional<EkfSlam> {
    auto slam = EkfSlam::Create(LaserLogSlamOptions(/*for_pose_graph=*/!ekf_alone));
    auto robot = app::OpenRecordedRun(kLog);
    EXPECT_TRUE(slam.ok() && robot.ok());
    if (!slam.ok() || !robot.ok()) return std::nullopt;
    EXPECT_TRUE(app::ReplayAll(**robot, *slam).ok());
    return std::move(*slam);
  };
  const std::optional<EkfSlam> alone = run(true);
  ASSERT_TRUE(alone);
  const Split e = Evaluate(alone->MapTrajectory(), *rel);
  Print("ekf", e);
  EXPECT_EQ(e.all.relations, static_cast<int>(rel->size()));
  EXPECT_EQ(e.all.skipped, 0);
  EXPECT_LT(e.all.translational_error_mean, kRbpfMeanM);
  // Loops closed: loop relations within 5x the local ones (unclosed: metres).
  EXPECT_LT(e.loops.translational_error_mean, 5 * e.local.translational_error_mean);
  // ... with the uniqueness check on: it tested loop re-observations here and
  // let in the distinct ones (the acceptance side of the check; the refusal
  // side is ekf_slam_test's corridor with a door every metre).
  const EkfSlamStats& st = alone->stats();
  std::printf("ekf: %lld loop re-observations checked, %lld refused as ambiguous\n",
              static_cast<long long>(st.matches_checked), static_cast<long long>(st.matches_ambiguous));
  EXPECT_GT(st.matches_checked, 0);
  EXPECT_LT(st.matches_ambiguous, st.matches_checked);

  const std::optional<EkfSlam> slam = run(false);
  ASSERT_TRUE(slam);
  auto g = OptimizePoseGraph(*slam);
  ASSERT_TRUE(g.ok()) << g.status().message();
  const Split p = Evaluate(g->poses, *rel);
  Print("graph", p);
  EXPECT_LT(p.all.translational_error_mean, kRbpfMeanM);
  EXPECT_LE(p.all.translational_error_mean, e.all.translational_error_mean);
  EXPECT_LT(p.loops.translational_error_mean, 2 * p.local.translational_error_mean);
  EXPECT_LT(p.all.rotational_error_mean_deg, 1.0);
  EXPECT_GT(g->loop_edges, 0);
}

// The odometry's turn scale (turn_scale.h) estimated from the scan-matched
// steps, against the one the relations give: the least-squares slope of the
// local relations' rotations over the odometry's turn between their two
// scans. The relations' rotations were turned by hand in 0.25 degree steps
// and the odometry is stale and jumping (docs/slam.md), 0.085 rad rms about
// the slope over 1044 relations: its standard error is about 0.011. The
// estimate (the newest 64 chunks of 0.5 rad, the log's last 40 %) must
// agree within three of them. Measured: the slope 0.976 +- 0.011, the
// estimate 0.963; a weighted median per step rather than per chunk read 0.81.
TEST(SlamMitCsail, TheOdometrysTurnScaleAgreesWithTheRelations) {
  auto rel = ReadRelations(kRelations);
  auto slam = EkfSlam::Create(LaserLogSlamOptions(/*for_pose_graph=*/true));
  auto robot = app::OpenRecordedRun(kLog);
  ASSERT_TRUE(rel.ok() && slam.ok() && robot.ok());
  ASSERT_TRUE(app::ReplayAll(**robot, *slam).ok());
  std::map<int64_t, double> heading;  // odometry heading (rad) at each scan, by stamp in us
  for (const ScanNode& n : slam->nodes()) heading[std::llround(n.stamp.seconds() * 1e6)] = n.X_OB.theta;
  const auto at = [&](double t) -> std::optional<double> {
    const auto it = heading.lower_bound(std::llround(t * 1e6) - 10);  // relation stamps are within 5 us
    if (it == heading.end() || std::abs(it->first - t * 1e6) > 10) return std::nullopt;
    return it->second;
  };
  double sxy = 0, sxx = 0, syy = 0;
  int n = 0;
  for (const Relation& r : *rel) {
    const auto a = at(r.t1), b = at(r.t2);
    if (std::abs(r.t2 - r.t1) > 2 || !a || !b) continue;
    const double x = NormalizeAngle(*b - *a), y = r.delta.theta;
    sxy += x * y, sxx += x * x, syy += y * y, ++n;
  }
  ASSERT_GT(n, 1000);
  const double slope = sxy / sxx;
  const double residual_rms = std::sqrt((syy - slope * sxy) / (n - 1));
  const double standard_error = residual_rms / std::sqrt(sxx);
  const EkfSlamStats& st = slam->stats();
  std::printf("turn scale: relations %.4f +- %.4f (%d relations), estimated %.4f from %lld chunks\n", slope,
              standard_error, n, st.turn_scale, static_cast<long long>(st.turn_scale_chunks));
  EXPECT_EQ(st.turn_scale_chunks, TurnScaleOptions{}.window);
  EXPECT_NEAR(st.turn_scale, slope, 3 * standard_error);
  EXPECT_LT(standard_error, 0.02);
}

// A robot standing still: the log with the robot halted at scan 1000 for
// `kHalt` scans (2 minutes at 5 Hz), each a copy of that scan with 1 cm of
// seeded range noise, the odometry where it was, and everything after the
// halt later by its length. The scans and the odometry both say the robot
// has not moved, so the halted scans join scan 1000's graph node
// (`still_merge_m`, pose_graph.h; all but the few whose chained steps pass
// 1 cm, which start a node of their own). As nodes of their own they were
// searched for loops against each other: 5.8x the pairs tried on a
// 2000-scan halt (docs/slam.md, "A robot standing still"); here the loop
// search tries about as many pairs as without the halt. Every scan still
// gets its pose, the halted ones where scan 1000 is (PSM's steps on scans
// with 1 cm noise, chained through at most a few nodes of the halt, each
// within 1 cm of the one before: 2 cm), and the relations (their stamps
// moved too) score as without the halt: within 1 mm, a few percent of the
// 0.027 m the graph scores.
TEST(SlamMitCsail, ARobotStandingStillIsOneGraphNode) {
  auto log = ReadCarmenLog(kLog);
  auto rel = ReadRelations(kRelations);
  ASSERT_TRUE(log.ok() && rel.ok());
  constexpr int kHalt = 600, kAt = 1000;
  constexpr double kScanPeriodS = 0.2;
  const double halt_s = kHalt * kScanPeriodS;
  std::vector<LogRecord> halted;
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  int scans = 0;
  std::optional<Time> halt_stamp;
  for (const LogRecord& r : log->records) {
    LogRecord moved = r;
    if (halt_stamp && r.stamp() > *halt_stamp) {
      std::visit([&](auto& d) { d.stamp = d.stamp + Duration::FromSeconds(halt_s); }, moved.data);
    }
    halted.push_back(moved);
    const auto* scan = std::get_if<LaserScan>(&r.data);
    if (!scan || scans++ != kAt) continue;
    halt_stamp = scan->stamp;
    for (int k = 1; k <= kHalt; ++k) {
      LaserScan copy = *scan;
      copy.stamp = scan->stamp + Duration::FromSeconds(k * kScanPeriodS);
      for (float& range : copy.ranges) {
        if (range != LaserScan::kNoReturn) range += noise(rng);
      }
      halted.push_back({r.sensor_id, copy});
    }
  }
  ASSERT_TRUE(halt_stamp);
  std::vector<Relation> moved_rel = *rel;
  for (Relation& r : moved_rel) {
    if (r.t1 > halt_stamp->seconds() + 1e-4) r.t1 += halt_s;
    if (r.t2 > halt_stamp->seconds() + 1e-4) r.t2 += halt_s;
  }
  const auto graph = [](const std::vector<LogRecord>& records) -> std::optional<PoseGraphResult> {
    auto slam = EkfSlam::Create(LaserLogSlamOptions(/*for_pose_graph=*/true));
    EXPECT_TRUE(slam.ok());
    if (!slam.ok()) return std::nullopt;
    for (const LogRecord& r : records) {
      if (const auto* s = std::get_if<LaserScan>(&r.data)) slam->AddScan(r.sensor_id, *s);
      if (const auto* o = std::get_if<Odometry>(&r.data)) slam->AddOdometry(*o);
    }
    slam->EndOfInput();
    auto g = OptimizePoseGraph(*slam);
    EXPECT_TRUE(g.ok()) << g.status().message();
    if (!g.ok()) return std::nullopt;
    return std::move(*g);
  };
  const std::optional<PoseGraphResult> plain = graph(log->records), still = graph(halted);
  ASSERT_TRUE(plain && still);
  ASSERT_EQ(still->poses.size(), plain->poses.size() + kHalt);
  EXPECT_GE(still->scans_merged, plain->scans_merged + kHalt * 95 / 100);
  const Pose2& at = still->poses[kAt].pose;
  double farthest = 0;
  for (int k = kAt + 1; k <= kAt + kHalt; ++k) {
    farthest = std::max(farthest, TranslationDistance(still->poses[k].pose, at));
  }
  EXPECT_LE(farthest, 2 * PoseGraphOptions{}.still_merge_m);
  // The loop search as without the halt (a halt of nodes: 20x the pairs).
  EXPECT_LE(still->loop_candidates, plain->loop_candidates * 11 / 10);
  const Split a = Evaluate(plain->poses, *rel), b = Evaluate(still->poses, moved_rel);
  Print("graph", a);
  Print("graph, halted", b);
  EXPECT_EQ(b.all.relations, static_cast<int>(rel->size()));
  EXPECT_NEAR(b.all.translational_error_mean, a.all.translational_error_mean, 0.001);
}

}  // namespace
}  // namespace omnimerge::nav
