#include "robot/carmen_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>

#include "robot/file_io.h"

namespace omnimerge {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(CarmenLog, ParsesFlaserOdomAndReportsBadLines) {
  const std::string path = Write("omnimerge_carmen_test.clf",
      "# comment\n"
      "PARAM robot_use_laser on nohost 0\n"
      "ODOM 0 0 0 0 0 0 10.0 host 10.0\n"
      "FLASER 3 1.0 81.91 2.5 0.1 0 0 0.1 0 0 10.5 host 10.5\n"
      "FLASER 3 1.0 2.0\n"
      "ODOM 0.2 0 0.1 0 0 0 11.0 host 11.0\n"
      "ODOM 0.3 0 nan 0 0 0 12.0 host 12.0\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log->scans, 1);
  EXPECT_EQ(log->odometry, 3);  // two ODOM + the FLASER's odometry pose
  ASSERT_EQ(log->problems.size(), 2u);
  EXPECT_NE(log->problems[0].find(":5: FLASER"), std::string::npos) << log->problems[0];
  EXPECT_NE(log->problems[1].find(":7: ODOM"), std::string::npos) << log->problems[1];
  // Time order: ODOM 10.0, odometry 10.5, scan 10.5, ODOM 11.0.
  ASSERT_EQ(log->records.size(), 4u);
  const auto& scan = std::get<LaserScan>(log->records[2].data);
  EXPECT_NEAR(scan.angle_min, -std::numbers::pi / 2, 1e-6);
  EXPECT_NEAR(scan.angle_increment, std::numbers::pi / 2, 1e-6);
  EXPECT_FLOAT_EQ(scan.ranges[0], 1.0f);
  EXPECT_TRUE(std::isinf(scan.ranges[1]));  // 81.91 = no return
  // Wheel distances rebuilt from poses: a straight 0.1 m move, then an arc.
  const auto& o1 = std::get<Odometry>(log->records[1].data);
  EXPECT_NEAR(o1.left_m, 0.1, 1e-12);
  EXPECT_NEAR(o1.right_m, 0.1, 1e-12);
  const auto& o2 = std::get<Odometry>(log->records[3].data);
  EXPECT_NEAR((o2.right_m - o2.left_m) / 0.33, 0.1, 1e-9);
  // Without the ODOM lines: the FLASER's pose and its scan, and the bad ODOM
  // line is not a problem (not read).
  CarmenReadOptions laser_only;
  laser_only.odom_lines = false;
  log = ReadCarmenLog(path, laser_only);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log->odometry, 1);
  EXPECT_EQ(log->records.size(), 2u);
  EXPECT_EQ(log->problems.size(), 1u);
}

// Found by robot/fuzz/carmen_fuzz.cc: a laser line counting no ranges was
// read as a scan with no beams, and a stamp past what the nanosecond clock
// holds overflowed it.
TEST(CarmenLog, ScansWithoutBeamsAndStampsPastTheClockAreBadLines) {
  const std::string path = Write("omnimerge_carmen_empty_scan.clf",
      "FLASER 0 0 0 0 0 0 0 10.0 host 10.0\n"
      "RAWLASER1 0 -2.086 4.172 0.0061 5.6 0.01 0 0 0 11.0 host 11.0\n"
      "ODOM 0 0 0 0 0 0 1e12 host 1e12\n"
      "FLASER 1 2.0 0 0 0 0 0 0 -9.3e9 host 12.0\n"
      "FLASER 1 2.0 0 0 0 0 0 0 13.0 host 13.0\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  ASSERT_EQ(log->problems.size(), 4u);
  EXPECT_NE(log->problems[0].find(":1: FLASER: FLASER holds no ranges"), std::string::npos) << log->problems[0];
  EXPECT_NE(log->problems[1].find(":2: RAWLASER1: RAWLASER1 holds no ranges"), std::string::npos)
      << log->problems[1];
  EXPECT_NE(log->problems[2].find(":3: ODOM: field 8 '1e12' is not a stamp"), std::string::npos) << log->problems[2];
  EXPECT_NE(log->problems[3].find(":4: FLASER: field 10 '-9.3e9' is not a stamp"), std::string::npos)
      << log->problems[3];
  EXPECT_EQ(log->scans, 1);
}

TEST(CarmenLog, ScansOnOneStampKeepTheirOrderAndTheirOwnOdometry) {
  // The SLAM-corrected CSAIL log prints its stamps to 6 digits (1.13486e+09):
  // hundreds of lines on one stamp. Each scan must follow its own line's
  // odometry pose, not all the log's odometry (odometry first on a stamp put
  // every pose before the first scan, and the map fell apart: 0 loops, 93
  // pairs disagreeing, against 121 loops and 1 with the stamps rewritten).
  const std::string path = Write("omnimerge_carmen_repeated_stamps.clf",
      "FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.13486e+09 host 1.13486e+09\n"
      "FLASER 3 1.1 2.1 3.1 0.5 0 0 0.5 0 0 1.13486e+09 host 1.13486e+09\n"
      "FLASER 3 1.2 2.2 3.2 1.0 0 0 1.0 0 0 1.13486e+09 host 1.13486e+09\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log->repeated_scan_stamps, 2);
  ASSERT_EQ(log->records.size(), 6u);
  for (size_t k = 0; k < 3; ++k) {
    const auto* o = std::get_if<Odometry>(&log->records[2 * k].data);
    const auto* scan = std::get_if<LaserScan>(&log->records[2 * k + 1].data);
    ASSERT_TRUE(o && scan) << k;
    EXPECT_DOUBLE_EQ(o->X_OB.x, 0.5 * k);
    EXPECT_FLOAT_EQ(scan->ranges[0], 1.0f + 0.1f * k);
    if (k > 0) {
      EXPECT_NEAR(o->left_m, 0.5, 1e-12);  // the step from the line before
    }
  }
}

TEST(CarmenLog, NonFiniteRangesAreNoReturnsAndTheScanIsKept) {
  // A "nan" or "inf" range costs its beam, not the scan; a non-finite pose
  // still costs the line (there is no pose to guess).
  const std::string flaser =
      "FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 10.0 host 10.0\n"
      "FLASER 3 nan 2.0 -inf 0.1 0 0 0.1 0 0 10.5 host 10.5\n"
      "FLASER 3 1.0 inf 3.0 nan 0 0 0.2 0 0 11.0 host 11.0\n";
  const std::string path = Write("omnimerge_carmen_nan_test.clf", flaser);
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log->scans, 2);
  ASSERT_EQ(log->problems.size(), 1u);
  EXPECT_NE(log->problems[0].find(":3: FLASER: field 6 'nan'"), std::string::npos) << log->problems[0];
  EXPECT_EQ(log->nonfinite_ranges, 2);
  EXPECT_EQ(log->first_nonfinite_range, path + ":2");
  std::vector<LaserScan> scans;
  for (const LogRecord& r : log->records) {
    if (const auto* s = std::get_if<LaserScan>(&r.data)) scans.push_back(*s);
  }
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_TRUE(std::isinf(scans[1].ranges[0]));
  EXPECT_FLOAT_EQ(scans[1].ranges[1], 2.0f);
  EXPECT_TRUE(std::isinf(scans[1].ranges[2]));
  // With a ROBOTLASER1 line the FLASER lines are not read (one laser,
  // carmen_log.h): only the read line's readings count.
  Write("omnimerge_carmen_nan_test.clf",
        flaser + "ROBOTLASER1 0 -1.5708 3.1416 1.5708 30 0.01 0 3 1.0 NaN 3.0 0 0.3 0 0 0.3 0 0 0 0 0 0 0 11.5 "
                 "host 11.5\n");
  log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_EQ(log->laser_message, "ROBOTLASER1");
  EXPECT_EQ(log->nonfinite_ranges, 1);
  EXPECT_EQ(log->first_nonfinite_range, path + ":4");
}

TEST(CarmenLog, FlaserGeometryFollowsCarmensBeamCountTable) {
  constexpr double kDeg = std::numbers::pi / 180;
  // 180 beams are 1 degree apart (the last one at +89 degrees), not 180/179.
  EXPECT_NEAR(GuessFlaserGeometry(180).angle_increment_rad, 1 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(181).angle_increment_rad, 1 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(361).angle_increment_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(360).angle_increment_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(401).angle_min_rad, -50 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(401).angle_increment_rad, 0.25 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(181).angle_min_rad, -90 * kDeg, 1e-12);
  // Counts CARMEN does not know, centred: a 270-degree SICK, the UTM-30LX.
  EXPECT_NEAR(GuessFlaserGeometry(541).angle_min_rad, -135 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(541).angle_increment_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(1081).angle_min_rad, -135 * kDeg, 1e-12);
  // A resolution PARAM decides other counts, not the known ones (the
  // corrected FR079 log says 0.5 degrees and holds 180 beams).
  EXPECT_NEAR(GuessFlaserGeometry(180, 0.5).angle_increment_rad, 1 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(201, 0.5).angle_min_rad, -50 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(201, 0.5).angle_increment_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(201).angle_increment_rad, 0.9 * kDeg, 1e-12);
  EXPECT_NEAR(GuessFlaserGeometry(201, 5.0).angle_increment_rad, 0.9 * kDeg, 1e-12);  // > 360 deg
  // One beam (found by robot/fuzz/carmen_fuzz.cc: its increment was 0, which
  // every scan user refuses): on the laser's axis, a positive increment.
  EXPECT_EQ(GuessFlaserGeometry(1).angle_min_rad, 0.0);
  EXPECT_GT(GuessFlaserGeometry(1).angle_increment_rad, 0.0);
}

TEST(CarmenLog, FlaserResolutionParamAppliesToTheLinesAfterIt) {
  const std::string path = Write("omnimerge_carmen_param.clf",
      "FLASER 3 1 1 1 0 0 0 0 0 0 1.0 h 1.0\n"
      "PARAM laser_front_laser_resolution 0.5 h 1.5\n"
      "FLASER 3 1 1 1 0 0 0 0 0 0 2.0 h 2.0\n"
      "PARAM laser_front_laser_resolution fast h 2.5\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  ASSERT_EQ(log->scans, 2);
  EXPECT_NEAR(std::get<LaserScan>(log->records[1].data).angle_increment, std::numbers::pi / 2, 1e-6);
  EXPECT_NEAR(std::get<LaserScan>(log->records[3].data).angle_increment,
              0.5 * std::numbers::pi / 180, 1e-6);
  ASSERT_EQ(log->problems.size(), 1u);
  EXPECT_NE(log->problems[0].find(":4: PARAM"), std::string::npos) << log->problems[0];
}

// The rear laser's three line kinds hold the same scans: one is read (ROBOTLASER2
// here), as the rear laser; lasers 3 and 4 are counted; without read_rear the
// rear lines are counted too.
TEST(CarmenLog, RearLaserLinesAreReadOnceAsTheRearLaser) {
  const std::string path = Write("omnimerge_carmen_rear.clf",
      "FLASER 3 1 1 1 0 0 0 0 0 0 1.0 h 1.0\n"
      "RLASER 3 2 2 2 0 0 3.1415926 0 0 0 1.01 h 1.01\n"
      "RAWLASER2 0 -1.57 3.14 1.57 30 0.01 0 3 2 2 2 0 1.01 h 1.01\n"
      "ROBOTLASER2 0 -1.57 3.14 1.57 30 0.01 0 3 2 2 2 0 0 0 3.14 0 0 3.14 0 0 0.5 0.5 0 1.01 h 1.01\n"
      "RAWLASER3 0 -1.57 3.14 1.57 30 0.01 0 3 2 2 2 0 1.03 h 1.03\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_TRUE(log->problems.empty());
  EXPECT_EQ(log->scans, 2);
  EXPECT_EQ(log->rear_scans, 1);
  EXPECT_EQ(log->laser_message, "FLASER");
  EXPECT_EQ(log->rear_laser_message, "ROBOTLASER2");
  EXPECT_EQ(log->duplicate_scans_ignored, 2);
  EXPECT_EQ(log->other_laser_scans_ignored, 1);
  std::vector<std::string> ids;
  for (const LogRecord& r : log->records) {
    if (std::holds_alternative<LaserScan>(r.data)) ids.push_back(r.sensor_id);
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"laser_front", "laser_rear"}));
  auto front_only = ReadCarmenLog(path, {.read_rear = false});
  ASSERT_TRUE(front_only.ok());
  EXPECT_EQ(front_only->scans, 1);
  EXPECT_EQ(front_only->other_laser_scans_ignored, 4);
  // The log itself says there is no rear laser: its lines are not read either.
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto off = ReadCarmenLog(Write("omnimerge_carmen_rear_off.clf", "PARAM robot_use_rear_laser off h 0\n" + text));
  ASSERT_TRUE(off.ok());
  EXPECT_TRUE(off->rear_laser_param_off);
  EXPECT_EQ(off->scans, 1);
  EXPECT_EQ(off->other_laser_scans_ignored, 4);
  auto bad = ReadCarmenLog(Write("omnimerge_carmen_rear_bad.clf", "PARAM robot_use_rear_laser maybe h 0\n" + text));
  ASSERT_TRUE(bad.ok());
  ASSERT_EQ(bad->problems.size(), 1u);
  EXPECT_NE(bad->problems[0].find(":1: PARAM: robot_use_rear_laser must be on or off"), std::string::npos);
  EXPECT_EQ(bad->scans, 2);  // the bad line skipped, the default kept
}

// Where the rear laser sits: a raw log's two poses tell (CARMEN's robot module
// turns the robot pose by pi and moves it robot_rearlaser_offset along that
// heading); a corrected log's equal poses, and RAWLASER2's none, get CARMEN's
// convention with the PARAM's offset.
TEST(CarmenLog, RearLaserMountingFromItsPosesElseCarmensConvention) {
  // The robot at (1, 2) facing +y; the rear laser 0.2 m behind it, facing -y.
  const std::string raw = Write("omnimerge_carmen_rear_raw.clf",
      "RLASER 2 1.0 1.0 1.0 1.8 -1.5707963 1.0 2.0 1.5707963 5.0 host 5.0\n");
  auto a = ReadCarmenLog(raw);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->rear_scans, 1);
  const auto& s = std::get<LaserScan>(a->records[1].data);
  EXPECT_NEAR(s.X_BL.x, -0.2, 1e-6);
  EXPECT_NEAR(s.X_BL.y, 0.0, 1e-6);
  EXPECT_NEAR(std::abs(s.X_BL.theta), std::numbers::pi, 1e-6);
  const std::string corrected = Write("omnimerge_carmen_rear_corrected.clf",
      "PARAM robot_rearlaser_offset 0.15 nohost 0\n"
      "RLASER 2 1.0 1.0 1.0 2.0 1.5707963 1.0 2.0 1.5707963 5.0 host 5.0\n");
  const std::string no_pose = Write("omnimerge_carmen_rear_rawlaser2.clf",
      "PARAM robot_rearlaser_offset 0.15 nohost 0\n"
      "RAWLASER2 0 -1.57 3.14 1.57 30 0.01 0 2 1 1 0 6.0 h 6.0\n");
  for (const std::string& path : {corrected, no_pose}) {
    auto b = ReadCarmenLog(path);
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_TRUE(b->problems.empty());
    ASSERT_EQ(b->rear_scans, 1) << path;
    for (const LogRecord& r : b->records) {
      const auto* scan = std::get_if<LaserScan>(&r.data);
      if (!scan) continue;
      EXPECT_NEAR(scan->X_BL.x, -0.15, 1e-9) << path;
      EXPECT_EQ(scan->X_BL.y, 0.0);
      EXPECT_NEAR(scan->X_BL.theta, std::numbers::pi, 1e-9);
    }
  }
  // A PARAM no robot could have is a bad line, named.
  auto c = ReadCarmenLog(Write("omnimerge_carmen_rear_param.clf", "PARAM robot_rearlaser_offset 7 h 0\n"));
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->problems.size(), 1u);
  EXPECT_NE(c->problems[0].find(":1: PARAM: robot_rearlaser_offset must be within 1 m"), std::string::npos)
      << c->problems[0];
}

TEST(CarmenLog, RealUrgScansWrittenAsFlaserKeepTheirGeometry) {
  // The real URG-04LX scans re-written as FLASER lines (which carry no
  // geometry): the 681-beam count must give RAWLASER1's start and step.
  const std::string raw_path = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log";
  auto raw = ReadCarmenLog(raw_path);
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  std::string text;
  for (const LogRecord& r : raw->records) {
    const auto* s = std::get_if<LaserScan>(&r.data);
    if (!s) continue;
    text += "FLASER " + std::to_string(s->ranges.size());
    for (float v : s->ranges) text += " " + std::to_string(std::isfinite(v) ? v : 0.0f);
    const std::string t = std::to_string(s->stamp.seconds());
    text += " 0 0 0 0 0 0 " + t + " h " + t + "\n";
  }
  auto flaser = ReadCarmenLog(Write("omnimerge_carmen_urg_flaser.clf", text));
  ASSERT_TRUE(flaser.ok()) << flaser.status().message();
  ASSERT_EQ(flaser->scans, raw->scans);
  const auto& a = std::get<LaserScan>(raw->records.front().data);
  const auto& b = std::get<LaserScan>(flaser->records[1].data);
  EXPECT_NEAR(b.angle_min, a.angle_min, 1e-5);
  EXPECT_NEAR(b.angle_increment, a.angle_increment, 1e-7);
  ASSERT_EQ(b.ranges.size(), a.ranges.size());
}

TEST(CarmenLog, FlaserLaserPoseGivesTheMountingPose) {
  // Laser 0.1 m ahead of the base; the robot at (1, 2) facing +y.
  const std::string path = Write("omnimerge_carmen_mount.clf",
      "FLASER 2 1.0 1.0 1.0 2.1 1.5707963 1.0 2.0 1.5707963 5.0 host 5.0\n"
      "FLASER 2 1.0 1.0 9.0 2.0 1.5707963 1.0 2.0 1.5707963 6.0 host 6.0\n");
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  ASSERT_EQ(log->scans, 2);
  const auto& near = std::get<LaserScan>(log->records[1].data);
  EXPECT_NEAR(near.X_BL.x, 0.1, 1e-6);
  EXPECT_NEAR(near.X_BL.y, 0.0, 1e-6);
  EXPECT_NEAR(near.X_BL.theta, 0.0, 1e-6);
  // An 8 m "offset" is another frame, not a mounting: the laser sits at the base.
  const auto& far = std::get<LaserScan>(log->records[3].data);
  EXPECT_EQ(far.X_BL.x, 0.0);
  EXPECT_EQ(far.X_BL.y, 0.0);
}

TEST(CarmenLog, ReadsEachScanOnceWhenALogRepeatsItInSeveralLineKinds) {
  // A CARMEN logger writes each scan as RAWLASER1 and ROBOTLASER1; a
  // converted log adds FLASER. Two scans, each written three times.
  std::string text;
  for (const char* stamp : {"1.0", "2.0"}) {
    const std::string s = stamp;
    text += "RAWLASER1 0 -1.5707963 3.1415926 1.5707963 8.0 0.01 0 3 1 2 3 0 " + s + " h " + s + "\n";
    text += "ROBOTLASER1 0 -1.5707963 3.1415926 1.5707963 8.0 0.01 0 3 1 2 3 0 "
            "0 0 0 0 0 0 0 0 0 0 0 " + s + " h " + s + "\n";
    text += "FLASER 3 1 2 3 0 0 0 0 0 0 " + s + " h " + s + "\n";
  }
  auto log = ReadCarmenLog(Write("omnimerge_carmen_dup.clf", text));
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_TRUE(log->problems.empty()) << log->problems.front();
  EXPECT_EQ(log->scans, 2);
  EXPECT_EQ(log->laser_message, "ROBOTLASER1");
  EXPECT_EQ(log->duplicate_scans_ignored, 4);
  for (const LogRecord& r : log->records) {
    if (const auto* s = std::get_if<LaserScan>(&r.data)) {
      EXPECT_FLOAT_EQ(s->range_max, 8.0f);
    }
  }
}

TEST(CarmenLog, ReadsRealUrgScans) {
  const std::string path = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log";
  auto log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_TRUE(log->problems.empty()) << log->problems.front();
  EXPECT_EQ(log->scans, 278);
  const auto& s = std::get<LaserScan>(log->records.front().data);
  EXPECT_EQ(s.ranges.size(), 681u);
  EXPECT_NEAR(s.angle_increment, 0.0061359, 1e-6);
  EXPECT_FLOAT_EQ(s.range_max, 5.6f);
  int finite = 0;
  for (float r : s.ranges) {
    if (std::isfinite(r)) {
      ++finite;
      EXPECT_GE(r, 0.02f);
      EXPECT_LT(r, 5.6f);
    }
  }
  EXPECT_GT(finite, 400);
}

TEST(CarmenLog, ReadsMitCsailLog) {
  auto log = ReadCarmenLog(std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/mit-csail.clf");
  ASSERT_TRUE(log.ok()) << log.status().message();
  EXPECT_TRUE(log->problems.empty());
  EXPECT_GT(log->scans, 900);
  for (size_t i = 1; i < log->records.size(); ++i) {
    ASSERT_LE(log->records[i - 1].stamp(), log->records[i].stamp());
  }
}

// The corrected logs in shared/data come gzip-compressed, as Radish's do:
// read as they are, they give the records of their unpacked text.
TEST(CarmenLog, ReadsAGzipCompressedLogAsItsUnpackedText) {
  const std::string gz = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/corrected/aces-corrected.log.gz";
  auto text = ReadTextFile(gz);
  ASSERT_TRUE(text.ok()) << text.status().message();
  const std::string plain = Write("omnimerge_aces_unpacked.clf", *text);
  auto packed = ReadCarmenLog(gz);
  auto unpacked = ReadCarmenLog(plain);
  ASSERT_TRUE(packed.ok()) << packed.status().message();
  ASSERT_TRUE(unpacked.ok());
  EXPECT_GT(packed->scans, 400);
  EXPECT_EQ(packed->scans, unpacked->scans);
  EXPECT_EQ(packed->lines, unpacked->lines);
  ASSERT_EQ(packed->records.size(), unpacked->records.size());
  for (size_t i = 0; i < packed->records.size(); ++i) {
    ASSERT_EQ(packed->records[i].stamp(), unpacked->records[i].stamp()) << i;
    const auto* a = std::get_if<LaserScan>(&packed->records[i].data);
    const auto* b = std::get_if<LaserScan>(&unpacked->records[i].data);
    ASSERT_EQ(a == nullptr, b == nullptr) << i;
    if (a) {
      EXPECT_EQ(a->ranges, b->ranges) << i;
    }
  }
  std::filesystem::remove(plain);
}

TEST(CarmenLog, MissingFileIsAClearError) {
  auto log = ReadCarmenLog("/nonexistent/run.clf");
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("/nonexistent/run.clf"), std::string::npos);
}

}  // namespace
}  // namespace omnimerge
