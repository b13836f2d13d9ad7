#include "app/log_tools.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "robot/sensor_sink.h"

namespace omnimerge::app {
namespace {

namespace fs = std::filesystem;

// A CARMEN log of `scans` FLASER lines (180 beams, all at `range_m`).
void WriteCarmen(const std::string& path, int scans, double range_m) {
  std::ofstream out(path);
  for (int k = 0; k < scans; ++k) {
    out << "FLASER 180";
    for (int b = 0; b < 180; ++b) out << " " << range_m;
    const double t = 1.0 + 0.1 * k;
    out << " " << 0.05 * k << " 0 0 " << 0.05 * k << " 0 0 " << t << " host " << t << "\n";
  }
}

struct Count : SensorSink {
  void AddScan(std::string_view, const LaserScan& s) override {
    ++scans;
    range = s.ranges.empty() ? 0 : s.ranges.front();
  }
  void AddImage(std::string_view, const OmniImage&) override {}
  void AddOdometry(const Odometry&) override {}
  int scans = 0;
  double range = 0;
};

Count Replay(Robot& robot) {
  Count c;
  EXPECT_TRUE(ReplayAll(robot, c).ok());
  return c;
}

// Converted copies of the log named `name` in the temp dir (compared before
// and after: an older binary may have left one).
size_t Conversions(const std::string& name) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    const std::string f = e.path().filename().string();
    n += f.rfind("omnimerge-", 0) == 0 && f.find(name + ".omlog") != std::string::npos;
  }
  return n;
}

// Two logs of the same file name in different folders, both open at once:
// each replays its own scans, and no converted copy is left in the temp dir
// (one per log name stayed there before).
TEST(OpenRecordedRun, SameNamedLogsEachReplayTheirOwnScansAndLeaveNothing) {
  const std::string a = testing::TempDir() + "/log_a", b = testing::TempDir() + "/log_b";
  fs::create_directories(a);
  fs::create_directories(b);
  WriteCarmen(a + "/same_name_run.clf", 5, 1.5);
  WriteCarmen(b + "/same_name_run.clf", 8, 2.5);
  const size_t before = Conversions("same_name_run.clf");
  auto ra = OpenRecordedRun(a + "/same_name_run.clf");
  auto rb = OpenRecordedRun(b + "/same_name_run.clf");
  ASSERT_TRUE(ra.ok()) << ra.status().message();
  ASSERT_TRUE(rb.ok()) << rb.status().message();
  const Count ca = Replay(**ra), cb = Replay(**rb);
  EXPECT_EQ(ca.scans, 5);
  EXPECT_FLOAT_EQ(ca.range, 1.5f);
  EXPECT_EQ(cb.scans, 8);
  EXPECT_FLOAT_EQ(cb.range, 2.5f);
  EXPECT_EQ(Conversions("same_name_run.clf"), before);
}

// A missing path and one that is not a regular file (a folder, a device)
// are told apart.
TEST(OpenRecordedRun, MissingFilesAndFoldersAreNamedForWhatTheyAre) {
  const auto missing = OpenRecordedRun(testing::TempDir() + "/no_such_log.clf");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  for (const std::string& p : {testing::TempDir(), std::string("/dev/null")}) {
    const auto r = OpenRecordedRun(p);
    ASSERT_FALSE(r.ok()) << p;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << p;
    EXPECT_NE(r.status().message().find("is not a regular file"), std::string::npos) << r.status().message();
  }
}

// Runs at the same time on one log (as `eval relations` started twice): all
// succeed (they shared one converted file, and one failed its rename).
TEST(OpenRecordedRun, ConcurrentOpensOfOneLogAllSucceed) {
  const std::string path = testing::TempDir() + "/shared_run.clf";
  WriteCarmen(path, 400, 3.0);
  const size_t before = Conversions("shared_run.clf");
  std::vector<int> scans(4, -1);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < scans.size(); ++i) {
    threads.emplace_back([&, i] {
      auto r = OpenRecordedRun(path);
      if (r.ok()) scans[i] = Replay(**r).scans;
    });
  }
  for (auto& t : threads) t.join();
  for (int s : scans) EXPECT_EQ(s, 400);
  EXPECT_EQ(Conversions("shared_run.clf"), before);
}

// A corrected log's poses are its FLASER lines' odometry poses; the ODOM
// lines beside them at the same stamps (zeros in most corrected logs,
// another trajectory in the Intel one, before or after the laser line) are
// not reference poses. They come sorted by stamp: the file has its second
// and third line swapped (the corrected Intel log has four such lines).
TEST(ReadReferenceTrajectory, TakesTheLaserLinesPosesOrATrajectoryFile) {
  const std::string path = testing::TempDir() + "/reference.clf";
  {
    std::ofstream out(path);
    for (const int k : {0, 2, 1}) {
      const double t = 1.0 + 0.1 * k;
      const std::string odom = "ODOM 7 7 0 0 0 0 " + std::to_string(t) + " host " + std::to_string(t) + "\n";
      if (k != 1) out << odom;
      out << "FLASER 180";
      for (int b = 0; b < 180; ++b) out << " 2.0";
      out << " " << 0.5 * k << " 0.25 0.1 " << 0.5 * k << " 0.25 0.1 " << t << " host " << t << "\n";
      if (k == 1) out << odom;
    }
  }
  auto ref = ReadReferenceTrajectory(path);
  ASSERT_TRUE(ref.ok()) << ref.status().message();
  ASSERT_EQ(ref->size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((*ref)[k].stamp_s, 1.0 + 0.1 * k, 1e-9);
    EXPECT_NEAR((*ref)[k].pose.x, 0.5 * k, 1e-9);
    EXPECT_NEAR((*ref)[k].pose.y, 0.25, 1e-9);
  }
  const std::string traj = testing::TempDir() + "/reference.txt";
  std::ofstream(traj) << nav::FormatTrajectory(*ref);
  auto back = ReadReferenceTrajectory(traj);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->size(), 3u);
  auto missing = ReadReferenceTrajectory(testing::TempDir() + "/no-such-reference.clf");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no-such-reference.clf"), std::string::npos);
  const std::string empty = testing::TempDir() + "/reference-empty.clf";
  std::ofstream(empty) << "PARAM robot_name pioneer\n";
  EXPECT_FALSE(ReadReferenceTrajectory(empty).ok());
  // Another tool's ground truth, after a comment: its poses, not a CARMEN log.
  const std::string plain = testing::TempDir() + "/reference-gt.txt";
  std::ofstream(plain) << "# stamp x y theta\n1.2 1.0 0.25 0.1\n1.0 0.0 0.25 0.1\n1.1 0.5 0.25 0.1\n";
  auto gt = ReadReferenceTrajectory(plain);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  ASSERT_EQ(gt->size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR((*gt)[k].pose.x, 0.5 * k, 1e-9);
}

}  // namespace
}  // namespace omnimerge::app
