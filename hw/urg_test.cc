// SCIP 2.0 codec, URG driver and URG emulator over a pseudo-terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "hw/scip.h"
#include "hw/urg_driver.h"
#include "hw/urg_emulator.h"
#include "robot/carmen_log.h"

namespace omnimerge::hw {
namespace {

using scip::Checksum;
using scip::Decode;
using scip::Encode;

TEST(Scip, ChecksumMatchesTheSpecificationExamples) {
  EXPECT_EQ(Checksum("00"), 'P');
  EXPECT_EQ(Checksum("99"), 'b');
  EXPECT_EQ(Checksum("DMIN:20"), '4');   // "DMIN:20;4": ';' not summed
  EXPECT_EQ(Checksum("SCAN:600"), 'e');
  EXPECT_EQ(Checksum("AMIN:44"), '7');
}

TEST(Scip, EncodingRoundTripsAndRejectsForeignCharacters) {
  for (uint32_t v : {0u, 1u, 19u, 20u, 5600u, 262143u}) EXPECT_EQ(*Decode(Encode(v, 3)), v);
  EXPECT_EQ(*Decode(Encode(0xFFFFFF, 4)), 0xFFFFFFu);
  EXPECT_EQ(Encode(5600, 3), "1GP");  // 5600 = 1*4096 + 23*64 + 32
  EXPECT_FALSE(Decode("0/0").has_value());
  EXPECT_FALSE(Decode("0p0").has_value());
}

std::string Block(const std::string& payload) { return payload + Checksum(payload); }

TEST(Scip, ScanDataWithValuesStraddlingBlocks) {
  // 44 readings = 132 characters: blocks of 64, 64, 4; readings 21 and 42
  // straddle the block boundaries.
  scip::Message m;
  m.echo = "MD0000004301000";
  m.status = "99";
  m.lines.push_back(Block(Encode(123456, 4)));
  std::string data;
  for (uint32_t i = 0; i < 44; ++i) data += Encode(1000 + 37 * i, 3);
  for (size_t i = 0; i < data.size(); i += 64) m.lines.push_back(Block(data.substr(i, 64)));
  ASSERT_EQ(m.lines.size(), 4u);
  Result<scip::ScanData> d = scip::ParseScanData(m);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->timestamp_ms, 123456u);
  ASSERT_EQ(d->ranges_mm.size(), 44u);
  for (uint32_t i = 0; i < 44; ++i) EXPECT_EQ(d->ranges_mm[i], 1000 + 37 * i);

  scip::Message bad = m;
  bad.lines[2].back() = bad.lines[2].back() == '0' ? '1' : '0';
  EXPECT_FALSE(scip::ParseScanData(bad).ok());
  bad = m;
  bad.lines[1].erase(5, 1);  // a short block in the middle
  EXPECT_FALSE(scip::ParseScanData(bad).ok());
  bad = m;
  bad.lines.pop_back();  // truncated reply
  EXPECT_FALSE(scip::ParseScanData(bad).ok());
}

TEST(Scip, SplitterResynchronisesAfterGarbage) {
  scip::MessageSplitter s;
  s.Append("\x01\xff garbage\n\nQT\n00P\n\n\nBM\n00");
  EXPECT_EQ(*s.Next(), "\x01\xff garbage");
  EXPECT_EQ(*s.Next(), "QT\n00P");
  EXPECT_FALSE(s.Next().has_value());
  s.Append("P\n\n");
  EXPECT_EQ(*s.Next(), "BM\n00P");
  s.Append(std::string(scip::kMaxMessage + 10, 'x'));
  EXPECT_EQ(s.overflows(), 1);
  s.Append("\nVV\n00P\n\n");
  EXPECT_EQ(*s.Next(), "VV\n00P");
}

TEST(Scip, ParamsFromPp) {
  scip::SensorParams p;
  Result<scip::Message> m = scip::ParseMessage("PP\n00P\n" + p.ToPp().substr(0, p.ToPp().size() - 1));
  ASSERT_TRUE(m.ok()) << m.status().message();
  auto kv = scip::ParseKeyValues(*m);
  ASSERT_TRUE(kv.ok()) << kv.status().message();
  Result<scip::SensorParams> q = scip::ParseParams(*kv);
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->amin, 44);
  EXPECT_EQ(q->amax, 725);
  EXPECT_NEAR(q->StepAngle(44), -2.0862138, 1e-6);  // = the real log's start angle
}

// Real URG-04LX scans (681 beams, steps 44..724) as the emulator's source.
class UrgRoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<CarmenLog> log = ReadCarmenLog(std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log");
    ASSERT_TRUE(log.ok()) << log.status().message();
    for (const LogRecord& r : log->records) {
      if (const auto* s = std::get_if<LaserScan>(&r.data)) scans_.push_back(s->ranges);
    }
    ASSERT_GT(scans_.size(), 100u);
  }
  void StartEmulator(UrgEmulatorOptions o = {}) {
    if (o.scan_period_s == 0.1) o.scan_period_s = 0.02;  // 5x the real rate keeps tests short
    auto e = UrgEmulator::Start(o, [this](int64_t i, double) { return scans_[static_cast<size_t>(i) % scans_.size()]; });
    ASSERT_TRUE(e.ok()) << e.status().message();
    emu_ = std::move(e).value();
  }
  UrgOptions DriverOptions() {
    UrgOptions o;
    o.port = emu_->device_path();
    o.X_BL = {0.17, 0.0, 0.0};
    // Long enough for a CI machine whose two cores are busy with other tests.
    o.reply_timeout_s = 1.0;
    o.scan_timeout_s = 1.0;
    o.reconnect_period_s = 0.05;
    return o;
  }
  // Every received scan equals the sent scan with the same sensor time, in mm.
  void ExpectEqualToSent(const LaserScan& got, uint32_t sensor_ms) {
    const std::vector<SentScan> sent = emu_->sent();
    for (const SentScan& s : sent) {
      if (s.timestamp_ms != sensor_ms) continue;
      const std::vector<float>& src = scans_[static_cast<size_t>(s.index) % scans_.size()];
      ASSERT_EQ(got.ranges.size(), 682u);
      for (size_t i = 0; i < got.ranges.size(); ++i) {
        const float want = i < src.size() ? src[i] : LaserScan::kNoReturn;
        if (std::isinf(want)) {
          EXPECT_TRUE(std::isinf(got.ranges[i])) << "beam " << i;
        } else {
          EXPECT_NEAR(got.ranges[i], want, 0.0005 + 1e-6) << "beam " << i;  // 1 mm encoding
        }
      }
      return;
    }
    ADD_FAILURE() << "no sent scan has sensor time " << sensor_ms;
  }
  std::vector<std::vector<float>> scans_;
  std::unique_ptr<UrgEmulator> emu_;
};

TEST_F(UrgRoundTrip, ScansArriveEqualToTheSourceAcrossTheClockWrap) {
  UrgEmulatorOptions eo;
  eo.clock_start_ms = 0xFFFFFF - 150;  // wraps after 150 ms
  StartEmulator(eo);
  UrgDriver d(DriverOptions());
  ASSERT_TRUE(d.Connect().ok()) << d.stats().last_error;
  EXPECT_EQ(d.version().at("PROT"), "SCIP 2.0");
  EXPECT_EQ(d.params().dmax_mm, 5600);
  std::vector<LaserScan> got;
  std::vector<uint32_t> sensor;
  while (got.size() < 15) {
    auto r = d.ReadScan(Duration::FromSeconds(1));
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(r->has_value()) << "timed out";
    got.push_back(**r);
    sensor.push_back(d.last_sensor_ms());
  }
  EXPECT_TRUE(d.Stop().ok());
  bool wrapped = false;
  for (size_t k = 0; k < got.size(); ++k) {
    ExpectEqualToSent(got[k], sensor[k]);
    EXPECT_EQ(got[k].X_BL, (Pose2{0.17, 0.0, 0.0}));
    EXPECT_NEAR(got[k].angle_min, -2.0862138, 1e-6);
    EXPECT_NEAR(got[k].angle_increment, 0.0061359, 1e-6);
    EXPECT_NEAR(got[k].time_increment, 0.1 / 1024, 1e-9);  // 600 rpm, 1024 steps per turn
    if (k == 0) continue;
    if (sensor[k] < sensor[k - 1]) wrapped = true;
    // Host stamps step exactly as the sensor clock does, through the wrap.
    const int64_t dsensor = (int64_t{sensor[k]} - sensor[k - 1] + (1 << 24)) % (1 << 24);
    // (2 ms: the 1 ms sensor quantum plus a clamp of a stamp that the TM
    // estimate put after the reply's arrival; a wrong unwrap is off by 16777 s.)
    EXPECT_NEAR((got[k].stamp - got[k - 1].stamp).seconds(), dsensor * 1e-3, 2e-3);
  }
  EXPECT_TRUE(wrapped);
  // TM alignment: the stamp is within a scan period and a pty round trip of arrival.
  EXPECT_EQ(d.stats().corrupted, 0);
}

TEST_F(UrgRoundTrip, StampsAreAlignedWithTheHostClock) {
  StartEmulator();
  UrgDriver d(DriverOptions());
  ASSERT_TRUE(d.Connect().ok()) << d.stats().last_error;
  for (int k = 0; k < 5; ++k) {
    auto r = d.ReadScan(Duration::FromSeconds(1));
    ASSERT_TRUE(r.ok() && r->has_value());
    const Time now = WallTime();
    // The emulator stamps a scan when it sends it (ms resolution): the host
    // stamp precedes arrival by less than the clock's quantum plus latency.
    EXPECT_LE((**r).stamp, now);
    EXPECT_GT((**r).stamp, now - Duration::FromMilliseconds(15));
  }
}

// Reads scans through UrgDevice (thread + reconnection) until `n` good ones
// arrived after `fault` was injected, checking each against the source.
struct Collected {
  std::mutex mu;
  std::vector<std::pair<LaserScan, uint32_t>> scans;
};

class UrgFaults : public UrgRoundTrip {
 protected:
  void RunFault(const std::function<void()>& fault, size_t after, double scan_timeout_s = 1.0) {
    const double timeout_s = 20;  // generous: CI runs tests in parallel on 2 cores
    StartEmulator();
    UrgOptions o = DriverOptions();
    o.scan_timeout_s = scan_timeout_s;
    auto col = std::make_shared<Collected>();
    UrgDriver* raw = nullptr;
    (void)raw;
    device_ = std::make_unique<UrgDevice>(o, [col](const LaserScan& s) {
      std::lock_guard<std::mutex> l(col->mu);
      col->scans.push_back({s, 0});
    });
    device_->Start();
    WaitFor(col, 3, timeout_s);
    fault();
    size_t before;
    {
      std::lock_guard<std::mutex> l(col->mu);
      before = col->scans.size();
    }
    WaitFor(col, before + after, timeout_s);
    device_->Shutdown();
    std::lock_guard<std::mutex> l(col->mu);
    ASSERT_GE(col->scans.size(), before + after);
    // Every scan delivered equals one the source produced (bit for bit in mm).
    const std::vector<SentScan> sent = emu_->sent();
    for (auto& [scan, unused] : col->scans) {
      bool found = false;
      for (const SentScan& s : sent) {
        if (s.faulty) continue;
        const std::vector<float>& src = scans_[static_cast<size_t>(s.index) % scans_.size()];
        bool same = true;
        for (size_t i = 0; i < src.size() && same; ++i) {
          same = std::isinf(src[i]) ? std::isinf(scan.ranges[i]) : std::fabs(scan.ranges[i] - src[i]) < 0.0006f;
        }
        if (same) { found = true; break; }
      }
      EXPECT_TRUE(found);
    }
    stats_ = device_->stats();
    health_ = device_->health();
  }
  void WaitFor(const std::shared_ptr<Collected>& col, size_t n, double timeout_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> l(col->mu);
        if (col->scans.size() >= n) return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::unique_ptr<UrgDevice> device_;
  UrgStats stats_;
  DeviceHealth health_;
};

TEST_F(UrgFaults, CorruptedChecksumsAreCountedAndSkipped) {
  RunFault([&] { emu_->CorruptChecksums(3); }, 8);
  EXPECT_EQ(stats_.corrupted, 3);
  EXPECT_EQ(health_.dead_reports, 0);
}

TEST_F(UrgFaults, DroppedBytesAreCountedAndSkipped) {
  RunFault([&] { emu_->DropBytes(3); }, 8);
  EXPECT_GE(stats_.corrupted, 3);  // a lost terminator merges two replies into one bad one
  EXPECT_LE(stats_.corrupted, 6);
}

TEST_F(UrgFaults, GarbageIsSkipped) {
  RunFault([&] { emu_->InjectGarbage(3); }, 8);
  EXPECT_GE(stats_.corrupted, 3);
}

TEST_F(UrgFaults, SplitWritesChangeNothing) {
  // Byte-by-byte delivery slows the emulator below its scan rate on a loaded
  // machine, so the dead-device timeout is relaxed here: what is tested is
  // reassembly of fragments, which must lose nothing.
  RunFault([&] { emu_->SetSplitWrites(true); }, 6, 3.0);
  EXPECT_EQ(stats_.corrupted, 0) << stats_.last_error;
  EXPECT_EQ(health_.dead_reports, 0);
}

TEST_F(UrgFaults, StallIsReportedAndTheSessionRestarts) {
  RunFault([&] { emu_->Stall(Duration::FromMilliseconds(2500)); }, 5);  // > scan_timeout_s
  EXPECT_GE(health_.dead_reports, 1);
  EXPECT_GE(stats_.connects, 2);
}

TEST_F(UrgFaults, DisconnectIsReportedAndReconnectionSucceeds) {
  RunFault([&] { emu_->Disconnect(Duration::FromMilliseconds(100)); }, 5);
  EXPECT_GE(health_.dead_reports, 1);
  EXPECT_GE(stats_.connects, 2);
}

TEST(UrgDriver, AbsentDeviceIsUnavailable) {
  UrgOptions o;
  o.port = "/nonexistent/ttyACM9";
  UrgDriver d(o);
  const Status s = d.Connect();
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_NE(s.message().find("/nonexistent/ttyACM9"), std::string::npos);
}

}  // namespace
}  // namespace omnimerge::hw
