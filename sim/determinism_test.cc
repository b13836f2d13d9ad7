// Same seed, same bytes: state hashes and recorded logs of two runs agree.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "robot/log_replay.h"
#include "sim/simple_geometry.h"
#include "sim/sim_robot.h"

namespace omnimerge::sim {
namespace {

std::shared_ptr<const SimModel> Model(uint64_t seed) {
  auto m = SimModel::Create(BoxRoomGeometry({-3, -2, 3, 2}, 2.5, {{0.5, 0.5, 1.0, 1.2}}),
                            RobotDescription{}, {.seed = seed, .laser_phase_s = {0.0, 0.05}});
  OM_CHECK(m.ok());
  return *m;
}

// Checks time order across all streams.
struct OrderSink : SensorSink {
  Time last;
  int scans = 0, odometry = 0;
  bool ordered = true;
  void Check(Time t) {
    ordered = ordered && t >= last;
    last = t;
  }
  void AddScan(std::string_view, const LaserScan& s) override { Check(s.stamp), ++scans; }
  void AddImage(std::string_view, const OmniImage& i) override { Check(i.stamp); }
  void AddOdometry(const Odometry& o) override { Check(o.stamp), ++odometry; }
};

// Drives a script that ends pushing against the east wall; returns the
// state hash after each second.
std::vector<uint64_t> RunScript(uint64_t seed, const std::string& log_path, OrderSink* order) {
  SimulatedRobot robot(Model(seed), {-2, -1, 0.3});
  auto rec = LogRecorder::Create(log_path);
  OM_CHECK(rec.ok());
  TeeSink tee(rec->get(), order);
  std::vector<uint64_t> hashes;
  const VelocityCommand script[] = {{.linear_mps = 0.6}, {.linear_mps = 0.3, .angular_radps = -0.5},
                                    {.linear_mps = 1.2}, {.linear_mps = 1.2}, {.linear_mps = 1.2},
                                    {.linear_mps = 0.8, .angular_radps = 1.0}};
  for (int sec = 0; sec < 6; ++sec) {
    VelocityCommand c = script[sec];
    c.stamp = robot.Now();
    (*rec)->AddCommand(c);
    OM_CHECK(robot.base().Send(c).ok());
    OM_CHECK(robot.SpinUntil(Time::FromSeconds(sec + 1.0), tee).ok());
    hashes.push_back(robot.state().Hash());
  }
  EXPECT_TRUE(robot.state().base.in_contact || robot.state().base.slip_left ||
              robot.ground_truth().x > 2.0);  // the script reaches the wall
  OM_CHECK((*rec)->Close().ok());
  return hashes;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Determinism, SameSeedSameHashesAndByteIdenticalLogs) {
  const auto dir = std::filesystem::temp_directory_path() / ("om-sim-det-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  OrderSink o1, o2, o3;
  const auto h1 = RunScript(42, (dir / "a.omlog").string(), &o1);
  const auto h2 = RunScript(42, (dir / "b.omlog").string(), &o2);
  const auto h3 = RunScript(43, (dir / "c.omlog").string(), &o3);
  EXPECT_EQ(h1, h2);
  EXPECT_NE(h1.back(), h3.back());
  const std::string a = Slurp((dir / "a.omlog").string()), b = Slurp((dir / "b.omlog").string());
  EXPECT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == b) << "logs of equal seeds differ";
  EXPECT_FALSE(a == Slurp((dir / "c.omlog").string()));
  // 6 s: odometry at 10 Hz and two lasers at 10 Hz, stamps 0..6 s inclusive.
  EXPECT_TRUE(o1.ordered);
  EXPECT_EQ(o1.odometry, 61);
  EXPECT_EQ(o1.scans, 61 + 60);  // the rear laser starts at 0.05 s
  std::filesystem::remove_all(dir);
}

TEST(Determinism, RestoringACopiedStateContinuesIdentically) {
  auto model = Model(7);
  SimulatedRobot a(model, {-2, 0, 0});
  OrderSink sink;
  ASSERT_TRUE(a.base().Send({.linear_mps = 0.5, .angular_radps = 0.2}).ok());
  ASSERT_TRUE(a.SpinUntil(Time::FromSeconds(1), sink).ok());
  const SimState snapshot = a.state();  // in free space
  ASSERT_TRUE(a.SpinUntil(Time::FromSeconds(3), sink).ok());
  SimulatedRobot b(model, {0, 0, 0});
  b.SetState(snapshot);
  ASSERT_TRUE(b.SpinUntil(Time::FromSeconds(3), sink).ok());
  EXPECT_EQ(a.state().Hash(), b.state().Hash());
  EXPECT_EQ(a.state(), b.state());
}

TEST(Determinism, GroundTruthNeverReachesTheSink) {
  // Odometry starts at identity wherever the robot stands in W.
  struct FirstOdo : SensorSink {
    std::vector<Odometry> odo;
    void AddScan(std::string_view, const LaserScan&) override {}
    void AddImage(std::string_view, const OmniImage&) override {}
    void AddOdometry(const Odometry& o) override { odo.push_back(o); }
  } sink;
  SimulatedRobot robot(Model(1), {1.5, -1.0, 2.0});
  ASSERT_TRUE(robot.SpinUntil(Time::FromSeconds(0.5), sink).ok());
  ASSERT_EQ(sink.odo.size(), 6u);
  EXPECT_EQ(sink.odo[0].X_OB, Pose2::Identity());
  EXPECT_EQ(robot.ground_truth(), (Pose2{1.5, -1.0, 2.0}));
}

}  // namespace
}  // namespace omnimerge::sim
