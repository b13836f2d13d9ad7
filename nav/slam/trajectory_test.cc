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

}  // namespace
}  // namespace omnimerge::nav
