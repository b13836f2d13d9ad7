// The whole hardware robot from a YAML file against emulators on ptys: the
// same Robot/SensorSink interface nav uses.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "hw/camera.h"
#include "hw/hardware_robot.h"
#include "hw/p2os_emulator.h"
#include "hw/urg_emulator.h"

namespace omnimerge::hw {
namespace {
namespace fs = std::filesystem;

struct Recorder : SensorSink {
  std::vector<std::pair<std::string, LaserScan>> scans;
  std::vector<OmniImage> images;
  std::vector<Odometry> odometry;
  std::vector<Time> order;
  void AddScan(std::string_view id, const LaserScan& s) override { scans.push_back({std::string(id), s}); order.push_back(s.stamp); }
  void AddImage(std::string_view, const OmniImage& i) override { images.push_back(i); order.push_back(i.stamp); }
  void AddOdometry(const Odometry& o) override { odometry.push_back(o); order.push_back(o.stamp); }
};

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("omnimerge_hw_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void WriteCalibration(const fs::path& p) {
  std::ofstream(p) << "version: 1\nalpha: 5\nr0: 0.04\nfocal: 300\ncenter_u: 8\ncenter_v: 6\n"
                      "radius_min: 1\nradius_max: 6\nheading_offset: 0.5\n";
}

TEST(Camera, FolderFramesBecomeRgbOmniImagesWithTheCalibration) {
  const fs::path d = TempDir("cam");
  fs::create_directories(d / "frames");
  for (int i = 0; i < 3; ++i) {
    cv::Mat m(12, 16, CV_8UC3, cv::Scalar(10 * i, 100, 200));  // B, G, R
    ASSERT_TRUE(cv::imwrite((d / "frames" / ("f" + std::to_string(i) + ".png")).string(), m));
  }
  WriteCalibration(d / "cal.yaml");
  CameraOptions o{.source = (d / "frames").string(), .calibration = (d / "cal.yaml").string(), .fps = 200};
  auto cam = CameraSource::Open(o, Pose2{0.1, 0, 0}, 0.75);
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  for (int i = 0; i < 3; ++i) {
    auto f = (*cam)->Grab();
    ASSERT_TRUE(f.ok() && f->has_value());
    const OmniImage& im = **f;
    EXPECT_EQ(im.width, 16);
    EXPECT_EQ(im.channels, 3);
    EXPECT_EQ(im.pixels[0], 200);  // R first
    EXPECT_EQ(im.pixels[2], 10 * i);
    EXPECT_EQ(im.calibration.heading_offset_rad, 0.5);
    EXPECT_EQ(im.X_BC, (Pose2{0.1, 0, 0}));
  }
  auto end = (*cam)->Grab();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());
  std::ofstream(d / "bad.yaml") << "version: 1\nalpha: 5\nfocal_length: 3\n";
  Result<MirrorCalibration> bad = LoadMirrorCalibration((d / "bad.yaml").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.yaml:3:1: unknown key 'focal_length'"), std::string::npos)
      << bad.status().message();
}

TEST(HardwareRobot, RunsFromAYamlFileAgainstEmulators) {
  const fs::path d = TempDir("robot");
  std::vector<float> ranges(682);
  for (size_t i = 0; i < ranges.size(); ++i) ranges[i] = 0.5f + 0.004f * static_cast<float>(i);
  ranges[100] = LaserScan::kNoReturn;
  UrgEmulatorOptions uo;
  uo.scan_period_s = 0.05;
  uo.link = (d / "urg0").string();
  auto urg = UrgEmulator::Start(uo, [&](int64_t, double) { return ranges; });
  ASSERT_TRUE(urg.ok()) << urg.status().message();
  P2osEmulatorOptions po;
  po.sip_period_s = 0.05;
  po.link = (d / "p3dx").string();
  auto p3 = P2osEmulator::Start(po);
  ASSERT_TRUE(p3.ok()) << p3.status().message();
  fs::create_directories(d / "frames");
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(cv::imwrite((d / "frames" / ("f" + std::to_string(i) + ".png")).string(), cv::Mat(12, 16, CV_8UC1, cv::Scalar(7))));
  WriteCalibration(d / "cal.yaml");
  std::ofstream(d / "robot.yaml") <<
      "version: 1\nname: test-p3dx\nlatency: 0.1\n"
      "base:\n  p2os: {port: p3dx, bauds: [9600], reply_timeout: 0.5, watchdog: 0.3}\n"
      "lasers:\n  - {id: laser_front, pose: [0.17, 0, 0], height: 0.3,\n"
      "     urg: {port: urg0, reply_timeout: 1.0}}\n"
      "cameras:\n  - {id: omnicam, pose: [0, 0, 0], height: 0.75,\n"
      "     camera: {source: frames, calibration: cal.yaml, fps: 10}}\n";
  Result<HardwareConfig> cfg = LoadHardwareConfig((d / "robot.yaml").string());
  ASSERT_TRUE(cfg.ok()) << cfg.status().message();
  auto robot = HardwareRobot::Start(*cfg);
  ASSERT_TRUE(robot.ok()) << robot.status().message();
  HardwareRobot& r = **robot;
  EXPECT_EQ(r.description().name, "test-p3dx");
  ASSERT_NE(r.description().FindSensor("laser_front"), nullptr);
  EXPECT_EQ(r.description().FindSensor("omnicam")->kind, "camera");
  Recorder rec;
  const Time t0 = r.Now();
  ASSERT_TRUE(r.SpinUntil(t0 + Duration::FromSeconds(0.6), rec).ok());  // connect
  ASSERT_TRUE(r.base().Send({Time(), 0.3, 0.0}).ok());
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(r.SpinUntil(r.Now() + Duration::FromSeconds(0.1), rec).ok());
    ASSERT_TRUE(r.base().Send({Time(), 0.3, 0.0}).ok());
  }
  ASSERT_TRUE(r.base().Stop().ok());
  r.Shutdown();
  EXPECT_GT(rec.scans.size(), 5u);
  EXPECT_GT(rec.odometry.size(), 5u);
  EXPECT_EQ(rec.images.size(), 2u);
  EXPECT_EQ(rec.images[0].channels, 3);
  EXPECT_TRUE(std::is_sorted(rec.order.begin(), rec.order.end()));
  EXPECT_EQ(r.late(), 0);
  for (const auto& [id, s] : rec.scans) {
    EXPECT_EQ(id, "laser_front");
    ASSERT_EQ(s.ranges.size(), ranges.size());
    EXPECT_TRUE(std::isinf(s.ranges[100]));
    EXPECT_NEAR(s.ranges[0], 0.5, 0.0005);
    EXPECT_NEAR(s.ranges[681], 0.5 + 0.004 * 681, 0.0005);
  }
  EXPECT_GT(rec.odometry.back().X_OB.x, 0.05);  // the base moved forward
  EXPECT_NEAR(rec.odometry.back().X_OB.y, 0.0, 0.002);
}

TEST(HardwareRobot, ConfigErrorsNameFileAndLine) {
  const fs::path d = TempDir("cfg");
  std::ofstream(d / "robot.yaml") << "version: 1\nlasers:\n  - {id: a, urg: {port: x, bud: 9600}}\n";
  Result<HardwareConfig> c = LoadHardwareConfig((d / "robot.yaml").string());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("robot.yaml:3:"), std::string::npos) << c.status().message();
  EXPECT_NE(c.status().message().find("bud"), std::string::npos);
  std::ofstream(d / "two.yaml") << "version: 1\nlasers:\n  - {id: a, urg: {port: x}}\n  - {id: a, urg: {port: y}}\n";
  EXPECT_FALSE(LoadHardwareConfig((d / "two.yaml").string()).ok());
}

}  // namespace
}  // namespace omnimerge::hw
