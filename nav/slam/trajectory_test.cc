#include "nav/slam/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace omnimerge::nav {
namespace {

TEST(Trajectory, RoundTripsAndRejectsBadFiles) {
  const std::vector<TimedPose> poses = {{1.5, {0.1, 0.2, 0.3}}, {2.0, {1.1, -0.2, -3.0}}};
  auto back = ParseTrajectory(FormatTrajectory(poses), "t.txt");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), 2u);
  EXPECT_NEAR((*back)[1].pose.theta, -3.0, 1e-6);
  EXPECT_FALSE(ParseTrajectory("1 2 3 4\n", "t.txt").ok());  // no version
  EXPECT_FALSE(ParseTrajectory("# omnimerge-trajectory 9\n", "t.txt").ok());
  auto bad = ParseTrajectory("# omnimerge-trajectory 1\n2 0 0 0\n1 0 0 0\n", "t.txt");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("t.txt:3"), std::string::npos);
  // A fifth column is no pose of this format.
  auto extra = ParseTrajectory("# omnimerge-trajectory 1\n1 0 0 0 7\n", "t.txt");
  ASSERT_FALSE(extra.ok());
  EXPECT_NE(extra.status().message().find("t.txt:2"), std::string::npos);
}

// Found by nav/fuzz/trajectory_fuzz.cc: a pose of 1e100 m overflowed the
// line buffer, and the file written could not be read back.
TEST(Trajectory, HugeButFiniteValuesRoundTrip) {
  const std::vector<TimedPose> poses = {{1e300, {-1e308, 1e200, 8.9e118}}};
  auto back = ParseTrajectory(FormatTrajectory(poses), "t.txt");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), 1u);
  EXPECT_DOUBLE_EQ((*back)[0].pose.x, -1e308);
  EXPECT_DOUBLE_EQ((*back)[0].pose.theta, 8.9e118);
}

TEST(Relations, PerfectTrajectoryHasZeroErrorAndOffsetsAreMeasured) {
  // A trajectory and relations made from it; then a copy with one pose moved.
  std::vector<TimedPose> poses;
  for (int i = 0; i < 20; ++i) poses.push_back({i * 0.2, {0.1 * i, 0.02 * i * i, 0.05 * i}});
  std::vector<Relation> rel;
  for (int i = 0; i + 2 < 20; ++i) {
    rel.push_back({poses[i].stamp_s, poses[i + 2].stamp_s, poses[i].pose.Between(poses[i + 2].pose)});
  }
  auto e = EvaluateRelations(poses, rel);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->relations, 18);
  EXPECT_NEAR(e->translational_error_mean, 0, 1e-12);
  // Move pose 10 by 5 cm: relations 8->10 and 10->12 see 5 cm each.
  poses[10].pose.x += 0.05;
  e = EvaluateRelations(poses, rel);
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->translational_error_mean, 2 * 0.05 / 18, 1e-9);
  EXPECT_NEAR(e->translational_error_max, 0.05, 1e-9);
  // Stamps without poses are skipped; none at all is an error.
  rel.push_back({100.0, 101.0, Pose2{}});
  e = EvaluateRelations(poses, rel);
  EXPECT_EQ(e->skipped, 1);
  EXPECT_FALSE(EvaluateRelations(poses, {{100.0, 101.0, Pose2{}}}).ok());
}

TEST(Relations, ReadsTheShippedMitCsailFile) {
  auto rel = ReadRelations(std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/mit-csail.relations");
  ASSERT_TRUE(rel.ok()) << rel.status().message();
  EXPECT_EQ(rel->size(), 1172u);
  const auto path = std::filesystem::temp_directory_path() / "omnimerge_bad.relations";
  std::ofstream(path) << "1 2 0.1 0.2 0 0 0 0.1\n1 2 x\n";
  auto bad = ReadRelations(path.string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(":2:"), std::string::npos);
  std::filesystem::remove(path);
}

// A circle of N poses, 10 m radius, heading along it.
std::vector<TimedPose> Circle(int n) {
  std::vector<TimedPose> c;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    c.push_back({0.1 * k, {10 * std::cos(a), 10 * std::sin(a), NormalizeAngle(a + M_PI / 2)}});
  }
  return c;
}

TEST(AbsoluteTrajectory, AlignsARigidlyMovedCopyAndMeasuresADisplacedPose) {
  const int n = 40;
  const std::vector<TimedPose> ref = Circle(n);
  // The estimate in its own frame M: X_MR applied to every reference pose.
  const Pose2 X_MR{3.0, -2.0, 0.7};
  std::vector<TimedPose> est;
  for (const TimedPose& p : ref) est.push_back({p.stamp_s, X_MR * p.pose});
  auto e = EvaluateAbsoluteTrajectory(est, ref);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_EQ(e->poses, n);
  EXPECT_LT(e->rmse_m, 1e-9);
  EXPECT_LT(e->rotation_rmse_deg, 1e-6);
  const Pose2 X_RM = X_MR.Inverse();
  EXPECT_NEAR(e->X_RM.x, X_RM.x, 1e-9);
  EXPECT_NEAR(e->X_RM.y, X_RM.y, 1e-9);
  EXPECT_NEAR(e->X_RM.theta, X_RM.theta, 1e-9);
  // One pose moved 1 m outwards: the alignment's translation takes 1/n of it
  // and a rotation about the centre none (to first order), so the error is
  // d (1 - 1/n) at that pose and d / n at the others: RMSE d sqrt(n - 1) / n.
  const double d = 1.0;
  std::vector<TimedPose> moved = ref;
  moved[5].pose.x *= (10 + d) / 10;
  moved[5].pose.y *= (10 + d) / 10;
  for (TimedPose& p : moved) p.pose = X_MR * p.pose;
  e = EvaluateAbsoluteTrajectory(moved, ref);
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->rmse_m, d * std::sqrt(n - 1.0) / n, 1e-3 * d);
  EXPECT_NEAR(e->max_m, d * (1 - 1.0 / n), 1e-3 * d);
}

TEST(AbsoluteTrajectory, SkipsPosesWithoutAReferenceAndRefusesTooFew) {
  const std::vector<TimedPose> ref = Circle(10);
  std::vector<TimedPose> est = ref;
  est.push_back({50.0, {0, 0, 0}});  // long after the reference ends
  auto e = EvaluateAbsoluteTrajectory(est, ref);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->poses, 10);
  EXPECT_EQ(e->skipped, 1);
  EXPECT_FALSE(EvaluateAbsoluteTrajectory({{50.0, {}}, {51.0, {}}}, ref).ok());
  est[3].pose.x = std::nan("");  // a NaN pose is skipped, not summed
  e = EvaluateAbsoluteTrajectory(est, ref);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->skipped, 2);
  EXPECT_LT(e->rmse_m, 1e-9);
  // Reference poses all in one spot: nothing fixes the rotation.
  std::vector<TimedPose> still = ref;
  for (TimedPose& p : still) p.pose = Pose2{1, 1, p.pose.theta};
  EXPECT_FALSE(EvaluateAbsoluteTrajectory(est, still).ok());
}

// A coarsely stamped log (1.13486e+09 for hundreds of scans): poses on one
// stamp pair in order when the estimate and the reference hold as many on
// it; nearest in time paired them all with the first.
TEST(AbsoluteTrajectory, PosesOnOneStampPairInOrder) {
  std::vector<TimedPose> ref = Circle(12);
  for (size_t k = 0; k < ref.size(); ++k) ref[k].stamp_s = k < 2 ? 0.0 : k < 9 ? 10.0 : 20.0;
  EXPECT_EQ(PairInTime(ref, ref, 0.05), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  auto e = EvaluateAbsoluteTrajectory(ref, ref);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->poses, 12);
  EXPECT_LT(e->rmse_m, 1e-9);
  // Runs of different lengths on a stamp cannot be paired in order: nearest
  // in time (the run's first), and a stamp the reference lacks: none.
  std::vector<TimedPose> est = ref;
  est.erase(est.begin() + 4);  // 6 on stamp 10 against the reference's 7
  est.back().stamp_s = 30.0;
  EXPECT_EQ(PairInTime(est, ref, 0.05), (std::vector<int>{0, 1, 2, 2, 2, 2, 2, 2, 9, 9, -1}));
}

// Relations between poses on a stamp several of them share cannot say which
// pose they mean: counted as ambiguous, not evaluated (nearest in time took
// the first of them and made up an error).
TEST(Relations, ARelationOnARepeatedStampIsAmbiguousNotEvaluated) {
  std::vector<TimedPose> poses = Circle(12);
  for (size_t k = 4; k < 8; ++k) poses[k].stamp_s = 0.4;  // four scans on one stamp
  const std::vector<Relation> rel = {{0.0, 0.1, poses[0].pose.Between(poses[1].pose)},
                                     {0.3, 0.4, poses[3].pose.Between(poses[4].pose)},
                                     {0.8, 1.1, poses[8].pose.Between(poses[11].pose)}};
  auto e = EvaluateRelations(poses, rel);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_EQ(e->relations, 2);
  EXPECT_EQ(e->ambiguous, 1);
  EXPECT_LT(e->translational_error_max, 1e-9);
  auto none = EvaluateRelations(poses, {rel[1]});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("repeated stamps"), std::string::npos) << none.status().message();
}

// Another tool's ground truth: "t x y theta", or TUM's "t x y z qx qy qz qw"
// read as x, y and the quaternion's yaw (here 0.7 rad about z, scaled by 2:
// no unit length needed); sorted by stamp, comments and blank lines skipped.
TEST(PlainTrajectory, ReadsTwoDimensionalAndTumLinesAndNamesBadLines) {
  auto plain = ParsePlainTrajectory("# t x y theta\n2.0 1 2 0.5\n\n1.0 0 0 -0.25\n", "gt.txt");
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  ASSERT_EQ(plain->size(), 2u);
  EXPECT_EQ((*plain)[0].stamp_s, 1.0);
  EXPECT_EQ((*plain)[1].pose.x, 1.0);
  EXPECT_EQ((*plain)[1].pose.theta, 0.5);
  const double a = 0.7, s = 2 * std::sin(a / 2), c = 2 * std::cos(a / 2);
  auto tum = ParsePlainTrajectory("1.5 3 4 9 0 0 " + std::to_string(s) + " " + std::to_string(c) + "\n", "gt.tum");
  ASSERT_TRUE(tum.ok()) << tum.status().message();
  EXPECT_EQ((*tum)[0].pose.x, 3.0);
  EXPECT_EQ((*tum)[0].pose.y, 4.0);
  EXPECT_NEAR((*tum)[0].pose.theta, a, 1e-6);
  for (const std::string& bad : {std::string("1 2 3\n"), std::string("1 2 3 4\n1 2 3 4 5 6 7 8\n"),
                                 std::string("1 2 nan 4\n"), std::string("1 2 3 x\n"),
                                 std::string("1 2 3 4 0 0 0 0\n"), std::string("# nothing\n")}) {
    auto r = ParsePlainTrajectory(bad, "gt.txt");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().message().rfind("gt.txt", 0), 0u) << r.status().message();
  }
  auto second = ParsePlainTrajectory("1 2 3 4\n1 2 3 4 5 6 7 8\n", "gt.txt");
  EXPECT_NE(second.status().message().find("gt.txt:2:"), std::string::npos) << second.status().message();
}

}  // namespace
}  // namespace omnimerge::nav
