// P2OS codec, P3-DX driver and emulator over a pseudo-terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "hw/p2os_driver.h"
#include "hw/p2os_emulator.h"
#include "hw/p2os_protocol.h"

namespace omnimerge::hw {
namespace {

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(P2os, ChecksumAndFraming) {
  EXPECT_EQ(Bytes(p2os::CommandPacket(p2os::kSync0)), (std::vector<uint8_t>{0xFA, 0xFB, 3, 0, 0, 0}));
  // ENABLE 1: 04 3B 01 00 -> 0x043B + 0x0100 = 0x053B.
  EXPECT_EQ(Bytes(p2os::CommandPacket(p2os::kEnable, 1)),
            (std::vector<uint8_t>{0xFA, 0xFB, 6, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B}));
  const uint8_t odd[3] = {0x01, 0x02, 0x03};
  EXPECT_EQ(p2os::Checksum(odd), 0x0102 ^ 0x03);
  // VEL -300: negative-integer type, magnitude little-endian.
  EXPECT_EQ(Bytes(p2os::CommandPacket(p2os::kVel, -300)).at(4), p2os::kArgNegInt);
}

TEST(P2os, ChecksumIsVerifiedWithoutThePrecedenceSlip) {
  std::string pkt = p2os::CommandPacket(p2os::kVel, 200);
  pkt.back() = static_cast<char>(pkt.back() ^ 0x10);  // wrong, and non-zero
  const auto* b = reinterpret_cast<const uint8_t*>(pkt.data());
  const size_t size = pkt.size();
  const uint16_t computed = p2os::Checksum(std::span(b + 3, size - 5));
  // Player's `chksum == packet[size-2] << 8 | packet[size-1]` accepts it...
  const bool player_accepts = (computed == b[size - 2] << 8) | b[size - 1];
  EXPECT_TRUE(player_accepts);
  // ...ours does not.
  p2os::PacketReader r;
  r.Append(pkt);
  EXPECT_FALSE(r.Next().has_value());
  EXPECT_EQ(r.bad_checksums(), 1);
}

TEST(P2os, ReaderResynchronisesAfterGarbageAndBadPackets) {
  std::string bad = p2os::CommandPacket(p2os::kRvel, 10);
  bad[5] ^= 0x40;
  p2os::PacketReader r;
  r.Append("\xFA\x01\xFA\xFB\xFF junk" + bad + p2os::CommandPacket(p2os::kStop) + "\xFA");
  auto p = r.Next();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, (std::vector<uint8_t>{p2os::kStop}));
  EXPECT_FALSE(r.Next().has_value());
  EXPECT_EQ(r.bad_checksums(), 1);
  r.Append("\xFB\x03");  // a packet split across reads
  r.Append(std::string("\x00\x00\x00", 3));
  EXPECT_EQ(*r.Next(), (std::vector<uint8_t>{0}));
}

TEST(P2os, SipRoundTripsAndTruncationIsRejected) {
  p2os::Sip s;
  s.moving = true;
  s.x_raw = 32767;
  s.y_raw = 5;
  s.th_raw = 4095;
  s.left_mmps = -250;
  s.right_mmps = 300;
  s.battery_dv = 126;
  s.stall_bumpers = 0x0100;
  s.flags = 1;
  s.sonars = {{0, 1500}, {7, 300}};
  s.has_extension = true;
  s.battery_x10 = 131;
  s.rotvel_ddps = -123;
  const std::vector<uint8_t> enc = p2os::EncodeSip(s);
  Result<p2os::Sip> d = p2os::ParseSip(enc);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->x_raw, 32767);
  EXPECT_EQ(d->th_raw, 4095);
  EXPECT_EQ(d->left_mmps, -250);
  EXPECT_TRUE(d->right_stalled());
  EXPECT_FALSE(d->left_stalled());
  EXPECT_NEAR(d->battery_v(), 13.1, 1e-9);
  EXPECT_EQ(d->sonars, s.sonars);
  EXPECT_EQ(d->rotvel_ddps, -123);
  for (size_t n : {size_t{0}, size_t{19}, size_t{22}}) {
    EXPECT_FALSE(p2os::ParseSip(std::span(enc.data(), n)).ok()) << n;
  }
}

P2osOptions DriverOptions(const std::string& port) {
  P2osOptions o;
  o.port = port;
  o.bauds = {9600, 115200};
  // Short enough to keep the fault tests quick, long enough for a CI machine
  // whose two cores are busy with other tests.
  o.reply_timeout_s = 0.5;
  o.sip_timeout_s = 1.0;
  o.reconnect_period_s = 0.05;
  o.watchdog_s = 0.2;
  o.pulse_period_s = 0.1;
  return o;
}

std::unique_ptr<P2osEmulator> Emulator(P2osEmulatorOptions o = {}) {
  o.baud = 115200;
  o.sip_period_s = 0.02;  // 5x the real rate keeps tests short
  auto e = P2osEmulator::Start(o);
  EXPECT_TRUE(e.ok()) << e.status().message();
  return std::move(e).value();
}

void ExpectPoseNear(const Pose2& got, const Pose2& want) {
  EXPECT_NEAR(got.x, want.x, 0.0005 + 1e-9);  // 1 mm encoding
  EXPECT_NEAR(got.y, want.y, 0.0005 + 1e-9);
  EXPECT_NEAR(NormalizeAngle(got.theta - want.theta), 0.0, std::numbers::pi / 4096 + 1e-9);
}

// Drives the emulator through the synchronous driver and compares every
// odometry message with the truth behind the SIP it came from.
void DriveAndCompare(const std::string& mode) {
  auto emu = Emulator();
  P2osOptions o = DriverOptions(emu->device_path());
  o.command_mode = mode;
  P2osDriver d(o);
  ASSERT_TRUE(d.Connect().ok()) << d.stats().last_error;
  EXPECT_EQ(d.stats().baud, 115200);  // probed past 9600
  EXPECT_EQ(d.stats().robot_name, "omnimerge-emulator Pioneer P3DX-SH");
  ASSERT_TRUE(d.SendVelocity({Time(), 0.4, 0.6}).ok());
  std::vector<Odometry> got;
  while (got.size() < 40) {
    auto r = d.ReadOdometry(Duration::FromSeconds(1));
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(r->has_value());
    got.push_back(**r);
    if (got.size() % 5 == 0) {
      ASSERT_TRUE(d.Pulse().ok());
    }
  }
  ASSERT_TRUE(d.Close().ok());
  emu->Shutdown();
  const std::vector<SentSip> sent = emu->sent();
  ASSERT_GE(sent.size(), got.size());
  double left = 0, right = 0;
  for (size_t k = 0; k < got.size(); ++k) {
    ExpectPoseNear(got[k].X_OB, sent[k].X_SB);  // O = the robot's frame at OPEN
    left += got[k].left_m;
    right += got[k].right_m;
  }
  const double true_left = sent[got.size() - 1].left_m - sent[0].left_m;
  const double true_right = sent[got.size() - 1].right_m - sent[0].right_m;
  EXPECT_GT(true_right, 0.1);  // it did move, turning left
  EXPECT_GT(true_right, true_left);
  // Arc reconstruction is exact at constant velocity; while accelerating the
  // path between SIPs is not one arc: allow 1% plus the encoding.
  EXPECT_NEAR(left, true_left, 0.01 * std::fabs(true_left) + 0.003);
  EXPECT_NEAR(right, true_right, 0.01 * std::fabs(true_right) + 0.003);
  EXPECT_EQ(d.stats().bad_checksums, 0);
}

TEST(P2osRoundTrip, VelRvelOdometryEqualsTheTruth) { DriveAndCompare("vel_rvel"); }
TEST(P2osRoundTrip, Vel2OdometryEqualsTheTruth) { DriveAndCompare("vel2"); }

TEST(P2osDriver, LimitsEstopAndStatusFields) {
  P2osEmulatorOptions eo;
  eo.battery_v = 12.6;
  auto emu = Emulator(eo);
  P2osOptions o = DriverOptions(emu->device_path());
  o.max_linear_mps = 0.3;
  P2osDriver d(o);
  ASSERT_TRUE(d.Connect().ok()) << d.stats().last_error;
  emu->SetStall(true, false);
  Result<VelocityCommand> sent = d.SendVelocity({Time(), 5.0, 0.0});
  ASSERT_TRUE(sent.ok());
  EXPECT_EQ(sent->linear_mps, 0.3);
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(d.ReadOdometry(Duration::FromSeconds(1)).ok());
  EXPECT_NEAR(emu->linear_mps(), 0.3, 1e-9);  // reached the clamped speed, not 5 m/s
  EXPECT_TRUE(d.last_sip().left_stalled());
  EXPECT_FALSE(d.last_sip().right_stalled());
  EXPECT_NEAR(d.last_sip().battery_v(), 12.6, 1e-9);
  EXPECT_TRUE(d.last_sip().motors_enabled());
  ASSERT_TRUE(d.SendEStop().ok());
  ASSERT_TRUE(d.ReadOdometry(Duration::FromSeconds(1)).ok());
  ASSERT_TRUE(d.ReadOdometry(Duration::FromSeconds(1)).ok());
  EXPECT_EQ(emu->estops(), 1);
  EXPECT_EQ(emu->linear_mps(), 0.0);
  EXPECT_FALSE(d.SendVelocity({Time(), std::nan(""), 0}).ok());
}

// P2osBase (thread, pulse, watchdog, reconnection) against the emulator.
class P2osBaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    emu_ = Emulator();
    base_ = std::make_unique<P2osBase>(DriverOptions(emu_->device_path()), [this](const Odometry& o) {
      std::lock_guard<std::mutex> l(mu_);
      odo_.push_back(o);
    });
    base_->Start();
    ASSERT_TRUE(WaitOdometry(3));
  }
  void TearDown() override {  // the thread writes into odo_: stop it first
    base_->Shutdown();
    emu_->Shutdown();
  }
  bool WaitOdometry(size_t n, double timeout_s = 20) {  // generous: CI runs tests in parallel on 2 cores
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> l(mu_);
        if (odo_.size() >= n) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  size_t Count() {
    std::lock_guard<std::mutex> l(mu_);
    return odo_.size();
  }
  // After a fault, odometry resumes and the last pose is the truth of a SIP.
  void ExpectRecovered(size_t more) {
    ASSERT_TRUE(WaitOdometry(Count() + more));
    base_->Shutdown();
    emu_->Shutdown();
    std::lock_guard<std::mutex> l(mu_);
    const std::vector<SentSip> sent = emu_->sent();
    double best = 1e9;
    // O is the frame at the first OPEN; the emulator's world frame W is the
    // robot's start pose, which is where that OPEN happened (it had not moved).
    for (const SentSip& s : sent) best = std::min(best, TranslationDistance(s.X_WB, odo_.back().X_OB));
    EXPECT_LT(best, 0.002);
  }
  std::unique_ptr<P2osEmulator> emu_;
  std::unique_ptr<P2osBase> base_;
  std::mutex mu_;
  std::vector<Odometry> odo_;
};

TEST_F(P2osBaseTest, WatchdogStopsTheBaseWhenCommandsStop) {
  ASSERT_TRUE(base_->Send({Time(), 0.3, 0.0}).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_GT(emu_->linear_mps(), 0.05);
  EXPECT_EQ(emu_->stops(), 0);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (emu_->stops() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(emu_->stops(), 1);
  EXPECT_EQ(base_->stats().watchdog_stops, 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // 0.3 m/s at 1 m/s^2
  EXPECT_EQ(emu_->linear_mps(), 0.0);
  EXPECT_GT(emu_->pulses(), 0);
  EXPECT_EQ(emu_->watchdog_trips(), 0);  // the keep-alive kept the firmware watchdog quiet
}

TEST_F(P2osBaseTest, CorruptedChecksumsAreCountedAndSkipped) {
  emu_->CorruptChecksums(4);
  ExpectRecovered(10);
  EXPECT_EQ(base_->stats().bad_checksums, 4);
  EXPECT_EQ(base_->health().dead_reports, 0);
}

TEST_F(P2osBaseTest, DroppedBytesAreSkipped) {
  ASSERT_TRUE(base_->Send({Time(), 0.2, 0.3}).ok());
  emu_->DropBytes(4);
  ExpectRecovered(10);
  const P2osStats s = base_->stats();
  EXPECT_GE(s.bad_checksums + s.malformed, 1);
}

TEST_F(P2osBaseTest, GarbageIsSkipped) {
  emu_->InjectGarbage(4);
  ExpectRecovered(10);
  EXPECT_GE(base_->stats().skipped_bytes, 4 * 3);
}

TEST_F(P2osBaseTest, SplitWritesChangeNothing) {
  emu_->SetSplitWrites(true);
  ExpectRecovered(10);
  EXPECT_EQ(base_->stats().bad_checksums, 0);
  EXPECT_EQ(base_->health().dead_reports, 0);
}

TEST_F(P2osBaseTest, StallIsReportedAndTheSessionRestarts) {
  emu_->Stall(Duration::FromMilliseconds(2500));  // > sip_timeout_s
  ExpectRecovered(5);
  EXPECT_GE(base_->health().dead_reports, 1);
  EXPECT_GE(base_->stats().connects, 2);
}

TEST_F(P2osBaseTest, DisconnectIsReportedAndOdometryStaysContinuous) {
  ASSERT_TRUE(base_->Send({Time(), 0.3, 0.4}).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ASSERT_TRUE(base_->Stop().ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // stopped before the cable goes
  emu_->Disconnect(Duration::FromMilliseconds(100));
  ASSERT_TRUE(WaitOdometry(Count() + 5));
  while (!base_->Send({Time(), 0.3, -0.4}).ok()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ExpectRecovered(10);
  EXPECT_GE(base_->health().dead_reports, 1);
  EXPECT_GE(base_->stats().connects, 2);
}

TEST(P2osDriver, AbsentPortIsUnavailable) {
  P2osDriver d(DriverOptions("/nonexistent/ttyS9"));
  EXPECT_EQ(d.Connect().code(), StatusCode::kUnavailable);
}

}  // namespace
}  // namespace omnimerge::hw
