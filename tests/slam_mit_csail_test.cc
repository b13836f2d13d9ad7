// Laser SLAM on real data: the MIT CSAIL CARMEN log with the relations of
// Kümmerle et al. 2009 (shared/data/laser/mit-csail.{clf,relations}). The
// EKF and the pose graph must reach the figures docs/slam.md reports: the EKF
// better than the published RBPF (gmapping, 0.049 m), the graph better than
// that too, and loop closures (relations minutes apart) as accurate as the
// local ones within a factor, i.e. the loops are closed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>

#include "app/log_tools.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/pose_graph.h"
#include "nav/slam/trajectory.h"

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

}  // namespace
}  // namespace omnimerge::nav
