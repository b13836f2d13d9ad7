#include "robot/log_format.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "robot/file_io.h"
#include "robot/log_replay.h"

namespace omnimerge {
namespace {

namespace fs = std::filesystem;

fs::path TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("omnimerge_log_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// A synthetic run: odometry at 50 Hz, two lasers at 10 Hz, an image at 1 Hz,
// commands at 10 Hz; values drawn from a seeded generator, with no-returns.
std::vector<LogRecord> MakeRun(uint64_t seed, double seconds) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> range(0.02f, 4.0f);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<LogRecord> run;
  Pose2 X_OB;
  for (int k = 0; k * 0.02 < seconds; ++k) {
    const Time t = Time::FromNanoseconds(int64_t{k} * 20'000'000);
    Odometry o{t, 0.01 + 0.001 * u(rng), 0.01 + 0.001 * u(rng), {}};
    X_OB = X_OB * Pose2{(o.left_m + o.right_m) / 2, 0, (o.right_m - o.left_m) / 0.33};
    o.X_OB = X_OB;
    run.push_back({"", o});
    if (k % 5 == 0) {
      for (const char* id : {"laser_front", "laser_rear"}) {
        LaserScan s;
        s.stamp = t + Duration::FromMicroseconds(id[6] == 'f' ? 100 : 200);
        s.X_BL = {id[6] == 'f' ? 0.17 : -0.17, 0, id[6] == 'f' ? 0.0 : 3.141592653589793};
        s.angle_min = -2.0944f;
        s.angle_increment = 0.00613592f;
        s.range_min = 0.02f;
        s.range_max = 4.0f;
        s.time_increment = id[6] == 'f' ? 9.765625e-5f : 0.0f;  // a URG-04LX sweeping; a laser that does not
        for (int i = 0; i < 682; ++i) {
          s.ranges.push_back(i % 17 == 0 ? LaserScan::kNoReturn : range(rng));
        }
        run.push_back({id, s});
      }
      run.push_back({"", VelocityCommand{t, 0.5 * u(rng), 0.3 * u(rng)}});
    }
    if (k % 50 == 0) {
      OmniImage im;
      im.stamp = t + Duration::FromMicroseconds(300);
      im.X_BC = {0, 0, 0};
      im.mirror_height_m = 0.75;
      im.calibration = {7.0, 0.04, 400, 320, 256, 30, 250, 0};
      im.width = 64;
      im.height = 48;
      im.channels = 3;
      for (int i = 0; i < 64 * 48 * 3; ++i) im.pixels.push_back(static_cast<uint8_t>(rng()));
      run.push_back({"omnicam", im});
    }
  }
  // A live recording arrives in time order.
  std::stable_sort(run.begin(), run.end(),
                   [](const LogRecord& a, const LogRecord& b) { return a.stamp() < b.stamp(); });
  return run;
}

Status WriteRun(const std::string& path, const std::vector<LogRecord>& run) {
  OM_ASSIGN_OR_RETURN(LogWriter w, LogWriter::Create(path));
  for (const LogRecord& r : run) OM_RETURN_IF_ERROR(w.Write(r));
  return w.Close();
}

// Sink that keeps what it receives.
struct Collect : SensorSink {
  std::vector<LogRecord> got;
  void AddScan(std::string_view id, const LaserScan& s) override { got.push_back({std::string(id), s}); }
  void AddImage(std::string_view id, const OmniImage& i) override { got.push_back({std::string(id), i}); }
  void AddOdometry(const Odometry& o) override { got.push_back({"", o}); }
};

TEST(LogFormat, RecordBodyRoundTripsEveryType) {
  for (const LogRecord& r : MakeRun(1, 1.0)) {
    const auto body = EncodeRecordBody(r);
    Result<LogRecord> back = DecodeRecordBody(body);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(*back, r);
  }
}

TEST(LogReplay, RecordReplayRecordIsBitIdentical) {
  const std::vector<LogRecord> run = MakeRun(42, 5.0);
  const std::string first = TempPath("first.omlog");
  const std::string second = TempPath("second.omlog");
  ASSERT_TRUE(WriteRun(first, run).ok());

  auto replay = ReplaySource::Open(first);
  ASSERT_TRUE(replay.ok()) << replay.status().message();
  auto recorder = LogRecorder::Create(second);
  ASSERT_TRUE(recorder.ok());
  (*replay)->set_command_listener([&](const VelocityCommand& c) { (*recorder)->AddCommand(c); });
  // Spin in uneven steps, as a consumer would.
  for (Time t = (*replay)->start_time(); !(*replay)->Finished(); t += Duration::FromMilliseconds(37)) {
    ASSERT_TRUE((*replay)->SpinUntil(t, **recorder).ok());
  }
  ASSERT_TRUE((*recorder)->Close().ok());
  EXPECT_EQ((*recorder)->records_written(), static_cast<int64_t>(run.size()));

  auto a = ReadFileBytes(first), b = ReadFileBytes(second);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b) << "replayed log differs from the recorded one";
  EXPECT_FALSE(fs::exists(second + ".partial"));
}

TEST(LogReplay, DeliversInStableTimeOrder) {
  std::vector<LogRecord> run = MakeRun(3, 1.0);
  std::vector<LogRecord> shuffled = run;
  std::mt19937_64 rng(5);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const std::string path = TempPath("shuffled.omlog");
  ASSERT_TRUE(WriteRun(path, shuffled).ok());
  auto replay = ReplaySource::Open(path);
  ASSERT_TRUE(replay.ok());
  Collect sink;
  ASSERT_TRUE((*replay)->SpinUntil(Time::FromSeconds(100), sink).ok());
  ASSERT_GT(sink.got.size(), 10u);
  for (size_t i = 1; i < sink.got.size(); ++i) {
    EXPECT_LE(sink.got[i - 1].stamp(), sink.got[i].stamp());
  }
  EXPECT_TRUE((*replay)->Finished());
}

TEST(LogReplay, SpinUntilDeliversExactlyTheRecordsUpToThatTime) {
  const std::string path = TempPath("partial_spin.omlog");
  const std::vector<LogRecord> run = MakeRun(9, 2.0);
  ASSERT_TRUE(WriteRun(path, run).ok());
  auto replay = ReplaySource::Open(path);
  ASSERT_TRUE(replay.ok());
  Collect sink;
  const Time cut = Time::FromSeconds(1.0);
  ASSERT_TRUE((*replay)->SpinUntil(cut, sink).ok());
  size_t expected = 0;
  for (const LogRecord& r : run) {
    expected += r.stamp() <= cut && r.type() != RecordType::kCommand;
  }
  EXPECT_EQ(sink.got.size(), expected);
  for (const LogRecord& r : sink.got) EXPECT_LE(r.stamp(), cut);
}

TEST(LogReader, RejectsDamagedFilesWithWhere) {
  const std::string good = TempPath("good.omlog");
  ASSERT_TRUE(WriteRun(good, MakeRun(11, 0.5)).ok());
  std::vector<uint8_t> bytes = *ReadFileBytes(good);

  auto read_all = [](const std::string& p) -> Status {
    OM_ASSIGN_OR_RETURN(LogReader r, LogReader::Open(p));
    while (true) {
      OM_ASSIGN_OR_RETURN(auto rec, r.Next());
      if (!rec) return Status::Ok();
    }
  };
  ASSERT_TRUE(read_all(good).ok());

  {  // truncated
    const std::string p = TempPath("truncated.omlog");
    ASSERT_TRUE(WriteFileAtomically(p, std::span(bytes.data(), bytes.size() - 5)).ok());
    const Status s = read_all(p);
    EXPECT_EQ(s.code(), StatusCode::kDataLoss);
    EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
  }
  {  // flipped payload byte -> checksum
    std::vector<uint8_t> bad = bytes;
    bad[bad.size() / 2] ^= 0x40;
    const std::string p = TempPath("flipped.omlog");
    ASSERT_TRUE(WriteFileAtomically(p, bad).ok());
    const Status s = read_all(p);
    EXPECT_EQ(s.code(), StatusCode::kDataLoss);
    EXPECT_NE(s.message().find("record"), std::string::npos) << s.message();
  }
  {  // newer version
    std::vector<uint8_t> bad = bytes;
    bad[8] = 99;
    const std::string p = TempPath("newer.omlog");
    ASSERT_TRUE(WriteFileAtomically(p, bad).ok());
    const Status s = read_all(p);
    EXPECT_NE(s.message().find("version 99"), std::string::npos) << s.message();
  }
  {  // foreign file
    const std::string p = TempPath("foreign.omlog");
    ASSERT_TRUE(WriteFileAtomically(p, std::string("FLASER 3 1 2 3\n")).ok());
    EXPECT_NE(read_all(p).message().find("not an omnimerge log"), std::string::npos);
  }
}

// A version-1 file (no time_increment in its scans) is still read: its
// scans' beams all at the stamp.
TEST(LogReader, ReadsVersionOneScansWithoutTimeIncrement) {
  LaserScan s;
  s.stamp = Time::FromSeconds(2);
  s.X_BL = {0.17, 0, 0};
  s.angle_min = -2.0f;
  s.angle_increment = 0.01f;
  s.range_max = 4;
  s.ranges = {1.0f, LaserScan::kNoReturn, 2.5f};
  std::vector<uint8_t> body = EncodeRecordBody({"laser_front", s});
  // Version 1 lacks the f32 after range_max: type, stamp, id, pose, 4 x f32.
  const size_t at = 1 + 8 + 2 + std::string("laser_front").size() + 3 * 8 + 4 * 4;
  body.erase(body.begin() + at, body.begin() + at + 4);
  const std::string path = TempPath("v1.omlog");
  {
    std::ofstream out(path, std::ios::binary);
    const uint32_t version = 1, len = static_cast<uint32_t>(body.size()), crc = Crc32(body);
    out.write(kLogMagic, sizeof(kLogMagic));
    out.write(reinterpret_cast<const char*>(&version), 4);
    out.write(reinterpret_cast<const char*>(&len), 4);
    out.write(reinterpret_cast<const char*>(body.data()), len);
    out.write(reinterpret_cast<const char*>(&crc), 4);
  }
  auto r = LogReader::Open(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->version(), 1u);
  auto rec = r->Next();
  ASSERT_TRUE(rec.ok() && rec->has_value()) << rec.status().message();
  EXPECT_EQ(std::get<LaserScan>((*rec)->data), s);
  // The same body read as version 2 is one f32 short.
  EXPECT_FALSE(DecodeRecordBody(body, 2).ok());
}

TEST(LogFormat, BadTimeIncrementIsRefusedByTheWriterAndTheReader) {
  LaserScan s;
  s.angle_increment = 0.01f;
  s.range_max = 4;
  s.ranges = {1.0f};
  s.time_increment = -1e-4f;
  const std::string path = TempPath("bad_dt.omlog");
  auto w = LogWriter::Create(path);
  ASSERT_TRUE(w.ok());
  const Status st = w->Write({"laser_front", s});
  EXPECT_NE(st.message().find("time_increment"), std::string::npos) << st.message();
  const Result<LogRecord> back = DecodeRecordBody(EncodeRecordBody({"laser_front", s}));
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.status().message().find("time_increment"), std::string::npos);
}

// NaN anywhere in a record is corruption: the writer does not record it and
// the reader does not decode it (the run-log fuzz target's property: what is
// read writes back to the same bytes; this is what the rest may assume).
TEST(LogFormat, NonFiniteGeometryOdometryAndCommandsAreRefusedByTheWriterAndTheReader) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  LaserScan s;
  s.angle_increment = 0.01f;
  s.range_max = std::numeric_limits<float>::infinity();  // no limit: allowed
  s.ranges = {1.0f};
  LaserScan bad_mount = s;
  bad_mount.X_BL.theta = kNaN;
  LaserScan bad_angle = s;
  bad_angle.angle_increment = std::numeric_limits<float>::infinity();
  const std::vector<std::pair<LogRecord, std::string>> bad = {
      {{"laser_front", bad_mount}, "scan geometry"},
      {{"laser_front", bad_angle}, "scan geometry"},
      {{"", Odometry{.left_m = kNaN}}, "odometry"},
      {{"", Odometry{.X_OB = {0, std::numeric_limits<double>::infinity(), 0}}}, "odometry"},
      {{"", VelocityCommand{.angular_radps = kNaN}}, "command"},
  };
  const std::string path = TempPath("bad_numbers.omlog");
  auto w = LogWriter::Create(path);
  ASSERT_TRUE(w.ok());
  EXPECT_TRUE(w->Write({"laser_front", s}).ok());
  EXPECT_TRUE(DecodeRecordBody(EncodeRecordBody({"laser_front", s})).ok());
  for (const auto& [record, what] : bad) {
    const Status st = w->Write(record);
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument) << what;
    EXPECT_NE(st.message().find(what), std::string::npos) << st.message();
    const Result<LogRecord> back = DecodeRecordBody(EncodeRecordBody(record));
    ASSERT_FALSE(back.ok()) << what;
    EXPECT_NE(back.status().message().find(what), std::string::npos) << back.status().message();
  }
}

TEST(LogFormat, NanRangeIsRejectedOnLoad) {
  LaserScan s;
  s.angle_increment = 0.01f;
  s.range_max = 4;
  s.ranges = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  const auto body = EncodeRecordBody({"laser_front", s});
  const Result<LogRecord> back = DecodeRecordBody(body);
  ASSERT_FALSE(back.ok());
  EXPECT_NE(back.status().message().find("range 1 is NaN"), std::string::npos);
}

TEST(LogRecorder, SkipsAndCountsNanScansAndKeepsRecording) {
  const std::string path = TempPath("nan.omlog");
  auto recorder = LogRecorder::Create(path);
  ASSERT_TRUE(recorder.ok());
  LaserScan bad;
  bad.ranges = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  (*recorder)->AddScan("laser_front", bad);
  (*recorder)->AddOdometry(Odometry{Time::FromSeconds(1), 0.1, 0.1, {0.1, 0, 0}});
  ASSERT_TRUE((*recorder)->Close().ok());
  EXPECT_EQ((*recorder)->rejected(), 1);
  EXPECT_NE((*recorder)->first_rejection().find("range 1 is NaN"), std::string::npos);
  auto replay = ReplaySource::Open(path);
  ASSERT_TRUE(replay.ok());
  EXPECT_EQ((*replay)->size(), 1u);
}

}  // namespace
}  // namespace omnimerge
