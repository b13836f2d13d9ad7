#include "hw/urg_driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

namespace omnimerge::hw {
namespace {

constexpr int64_t kWrapMs = int64_t{1} << 24;  // 24-bit sensor clock
constexpr size_t kReadChunk = 4096;

Duration Seconds(double s) { return Duration::FromSeconds(s); }

void SleepInterruptible(const std::atomic<bool>& stop, Duration d) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::nanoseconds(d.nanoseconds());
  while (!stop && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

Status UrgOptions::Validate() const {
  if (port.empty()) return InvalidArgument("laser port is empty");
  if (BaudConstant(baud) == 0) return InvalidArgument("laser baud " + std::to_string(baud) + " is not a standard rate");
  if (!X_BL.IsFinite()) return InvalidArgument("laser pose is not finite");
  if (cluster < 1 || cluster > 99) return InvalidArgument("laser cluster must be 1..99");
  if (start_step < -1 || end_step < -1 || (end_step >= 0 && start_step > end_step)) {
    return InvalidArgument("laser start_step/end_step out of order");
  }
  if (!(reply_timeout_s > 0) || !(scan_timeout_s > 0) || !(reconnect_period_s > 0)) {
    return InvalidArgument("laser timeouts must be positive");
  }
  if (time_samples < 1 || time_samples > 50) return InvalidArgument("laser time_samples must be 1..50");
  return Status::Ok();
}

UrgDriver::UrgDriver(UrgOptions options, std::function<Time()> clock)
    : options_(std::move(options)), clock_(std::move(clock)) {}

Result<std::optional<scip::Message>> UrgDriver::NextMessage(Duration timeout) {
  const Time deadline = clock_() + timeout;
  while (true) {
    if (std::optional<std::string> text = splitter_.Next()) {
      Result<scip::Message> m = scip::ParseMessage(*text);
      if (m.ok()) return std::optional<scip::Message>(std::move(m).value());
      ++stats_.corrupted;
      stats_.last_error = m.status().message();
      continue;
    }
    const Duration left = deadline - clock_();
    if (left <= Duration()) return std::optional<scip::Message>();
    OM_ASSIGN_OR_RETURN(const std::string bytes, port_.Read(kReadChunk, left));
    const int64_t before = splitter_.overflows();
    splitter_.Append(bytes);
    if (splitter_.overflows() != before) {
      ++stats_.overflows;
      ++stats_.corrupted;
      stats_.last_error = "garbage without a message end on '" + options_.port + "' discarded";
    }
  }
}

Result<scip::Message> UrgDriver::Command(const std::string& command,
                                         std::initializer_list<const char*> ok_statuses) {
  OM_RETURN_IF_ERROR(port_.Write(command + "\n", Seconds(options_.reply_timeout_s)));
  const Time deadline = clock_() + Seconds(options_.reply_timeout_s);
  while (true) {
    const Duration left = deadline - clock_();
    if (left <= Duration()) break;
    OM_ASSIGN_OR_RETURN(std::optional<scip::Message> m, NextMessage(left));
    if (!m) break;
    if (m->echo != command) {
      ++stats_.stray;
      continue;
    }
    for (const char* ok : ok_statuses) {
      if (m->status == ok) return std::move(*m);
    }
    return Unavailable("URG '" + options_.port + "': " + command + " answered status '" + m->status + "'");
  }
  return Unavailable("URG '" + options_.port + "': no reply to " + command + " within " +
                     std::to_string(options_.reply_timeout_s) + " s");
}

Status UrgDriver::AlignClock() {
  OM_RETURN_IF_ERROR(Command("TM0", {"00", "02"}).status());  // 02: already in time mode
  int64_t best_rtt = INT64_MAX;
  for (int i = 0; i < options_.time_samples; ++i) {
    const Time t0 = clock_();
    OM_ASSIGN_OR_RETURN(const scip::Message m, Command("TM1"));
    const Time t1 = clock_();
    if (m.lines.size() != 1) return DataLoss("URG '" + options_.port + "': TM1 reply has no time");
    OM_ASSIGN_OR_RETURN(const std::string_view ts, scip::DataLinePayload(m.lines[0]));
    if (ts.size() != 4) return DataLoss("URG '" + options_.port + "': TM1 time is not 4 characters");
    const uint32_t sensor_ms = *scip::Decode(ts);
    const int64_t rtt = (t1 - t0).nanoseconds();
    if (rtt < best_rtt) {
      best_rtt = rtt;
      offset_ns_ = t0.nanoseconds() + rtt / 2 - int64_t{sensor_ms} * 1000000;
      sensor_ms_full_ = sensor_ms;
      last_sensor_ms_ = sensor_ms;
    }
  }
  return Command("TM2", {"00", "03"}).status();  // 03: not in time mode
}

Status UrgDriver::Connect() {
  Disconnect();
  splitter_.Clear();
  Status s = [&]() -> Status {
    OM_ASSIGN_OR_RETURN(port_, SerialPort::Open(options_.port, options_.baud));
    // A sensor left streaming by a previous session: stop it, drop its output.
    OM_RETURN_IF_ERROR(port_.Write("QT\n", Seconds(options_.reply_timeout_s)));
    (void)NextMessage(Duration::FromMilliseconds(20));
    port_.Flush();
    splitter_.Clear();
    // "0": switched from SCIP 1.1; "0E"/"00": already in SCIP 2.0.
    OM_RETURN_IF_ERROR(Command("SCIP2.0", {"0", "00", "0E"}).status());
    OM_ASSIGN_OR_RETURN(const scip::Message vv, Command("VV"));
    OM_ASSIGN_OR_RETURN(version_, scip::ParseKeyValues(vv));
    OM_ASSIGN_OR_RETURN(const scip::Message pp, Command("PP"));
    OM_ASSIGN_OR_RETURN(const auto pkv, scip::ParseKeyValues(pp));
    OM_ASSIGN_OR_RETURN(params_, scip::ParseParams(pkv));
    OM_ASSIGN_OR_RETURN(const scip::Message ii, Command("II"));
    OM_ASSIGN_OR_RETURN(status_, scip::ParseKeyValues(ii));
    OM_RETURN_IF_ERROR(AlignClock());
    OM_RETURN_IF_ERROR(Command("BM", {"00", "02"}).status());  // 02: laser already on
    request_ = {};
    request_.start_step = options_.start_step < 0 ? params_.amin : options_.start_step;
    request_.end_step = options_.end_step < 0 ? params_.amax : options_.end_step;
    request_.cluster = options_.cluster;
    if (request_.start_step < params_.amin || request_.end_step > params_.amax ||
        request_.start_step > request_.end_step) {
      return InvalidArgument("URG '" + options_.port + "': steps " + std::to_string(request_.start_step) +
                             ".." + std::to_string(request_.end_step) + " outside the sensor's " +
                             std::to_string(params_.amin) + ".." + std::to_string(params_.amax));
    }
    return Command(request_.Command()).status();
  }();
  if (!s.ok()) {
    ++stats_.failed_connects;
    stats_.last_error = s.message();
    Disconnect();
    return s;
  }
  ++stats_.connects;
  return Status::Ok();
}

LaserScan UrgDriver::MakeScan(const scip::ScanData& data, Time received) {
  // Unwrap the 24-bit clock against the previous scan (signed difference).
  int64_t diff = (int64_t{data.timestamp_ms} - (sensor_ms_full_ % kWrapMs) + kWrapMs) % kWrapMs;
  if (diff >= kWrapMs / 2) diff -= kWrapMs;
  sensor_ms_full_ += diff;
  last_sensor_ms_ = data.timestamp_ms;
  int64_t stamp_ns = offset_ns_ + sensor_ms_full_ * 1000000;
  if (stamp_ns > received.nanoseconds()) {  // drift: a scan cannot predate its arrival
    offset_ns_ -= stamp_ns - received.nanoseconds();
    stamp_ns = received.nanoseconds();
  }
  LaserScan scan;
  scan.stamp = Time::FromNanoseconds(stamp_ns);
  scan.X_BL = options_.X_BL;
  const double step = 2.0 * std::numbers::pi / params_.ares;
  scan.angle_min = static_cast<float>(params_.StepAngle(request_.start_step) +
                                      0.5 * (request_.cluster - 1) * step);
  scan.angle_increment = static_cast<float>(step * request_.cluster);
  scan.range_min = static_cast<float>(params_.dmin_mm * 1e-3);
  scan.range_max = static_cast<float>(params_.dmax_mm * 1e-3);
  // The mirror turns once per 60 / scan_rpm s, ares steps per turn: a cluster
  // of steps is that many step times apart. The stamp (the sensor's clock) is
  // read as the first measured step's time.
  if (params_.scan_rpm > 0) {
    const double step_s = 60.0 / (params_.scan_rpm * static_cast<double>(params_.ares));  // s per step
    scan.time_increment = static_cast<float>(step_s * request_.cluster);
  }
  scan.ranges.reserve(data.ranges_mm.size());
  for (uint32_t mm : data.ranges_mm) {
    // Readings below DMIN are error codes (URG-04LX: 0..19): no return.
    scan.ranges.push_back(static_cast<int>(mm) < params_.dmin_mm ? LaserScan::kNoReturn
                                                                  : static_cast<float>(mm * 1e-3));
  }
  return scan;
}

Result<std::optional<LaserScan>> UrgDriver::ReadScan(Duration timeout) {
  if (!port_.is_open()) return Unavailable("URG '" + options_.port + "' is not connected");
  const Time deadline = clock_() + timeout;
  while (true) {
    const Duration left = deadline - clock_();
    if (left <= Duration()) return std::optional<LaserScan>();
    Result<std::optional<scip::Message>> m = NextMessage(left);
    if (!m.ok()) {
      ++stats_.disconnects;
      stats_.last_error = m.status().message();
      Disconnect();
      return m.status();
    }
    if (!*m) return std::optional<LaserScan>();
    const scip::Message& msg = **m;
    if (msg.echo.size() < 2 || msg.echo.compare(0, 2, "MD") != 0) {
      // A reply to a command we did not send is stray; a scan whose echo is
      // not an MD command (garbage glued to it) is corrupted.
      const bool printable = std::all_of(msg.echo.begin(), msg.echo.end(),
                                         [](char c) { return c >= 0x20 && c < 0x7F; });
      if (msg.status == "99" || !printable) {
        ++stats_.corrupted;
        stats_.last_error = "URG '" + options_.port + "': reply with a garbled echo dropped";
      } else {
        ++stats_.stray;
      }
      continue;
    }
    if (msg.status == "00") continue;  // the acknowledgement of MD itself
    Result<scip::ScanData> data = scip::ParseScanData(msg);
    if (!data.ok()) {
      ++stats_.corrupted;
      stats_.last_error = "URG '" + options_.port + "': " + data.status().message();
      continue;
    }
    Result<scip::ScanRequest> req = scip::ParseScanCommand(msg.echo);
    if (req->start_step != request_.start_step || req->end_step != request_.end_step ||
        req->cluster != request_.cluster) {
      ++stats_.stray;  // a scan of somebody else's request
      continue;
    }
    ++stats_.scans;
    return std::optional<LaserScan>(MakeScan(*data, clock_()));
  }
}

Status UrgDriver::Stop() {
  if (!port_.is_open()) return Status::Ok();
  Status s = Command("QT").status();
  if (s.ok()) s = Command("RS").status();
  Disconnect();
  return s;
}

void UrgDriver::Disconnect() {
  port_.Close();
  splitter_.Clear();
}

UrgDevice::UrgDevice(UrgOptions options, std::function<void(const LaserScan&)> on_scan,
                     std::function<Time()> clock)
    : driver_(std::move(options), clock), on_scan_(std::move(on_scan)), clock_(std::move(clock)) {}

UrgDevice::~UrgDevice() { Shutdown(); }

void UrgDevice::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void UrgDevice::Shutdown() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

DeviceHealth UrgDevice::health() const {
  std::lock_guard<std::mutex> lock(mu_);
  return health_;
}

UrgStats UrgDevice::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void UrgDevice::Run() {
  const UrgOptions& o = driver_.options();
  Time last_scan = clock_();
  auto publish = [&](bool connected, const std::string& error, bool dead) {
    std::lock_guard<std::mutex> lock(mu_);
    health_.connected = connected;
    if (!error.empty()) health_.last_error = error;
    if (dead) ++health_.dead_reports;
    stats_ = driver_.stats();
  };
  while (!stop_) {
    if (!driver_.connected()) {
      const Status s = driver_.Connect();
      if (!s.ok()) {
        publish(false, s.message(), false);
        SleepInterruptible(stop_, Seconds(o.reconnect_period_s));
        continue;
      }
      last_scan = clock_();
      publish(true, "", false);
    }
    Result<std::optional<LaserScan>> r = driver_.ReadScan(Duration::FromMilliseconds(50));
    if (!r.ok()) {
      publish(false, r.status().message() + "; reconnecting", true);
      SleepInterruptible(stop_, Seconds(o.reconnect_period_s));
      continue;
    }
    if (*r) {
      last_scan = clock_();
      on_scan_(**r);
      std::lock_guard<std::mutex> lock(mu_);
      health_.last_data = last_scan;
      stats_ = driver_.stats();
    } else if (clock_() - last_scan > Seconds(o.scan_timeout_s)) {
      driver_.Disconnect();
      publish(false, "URG '" + o.port + "': no good scan for " + std::to_string(o.scan_timeout_s) +
                         " s; device declared dead, reconnecting", true);
    } else {
      publish(true, "", false);
    }
  }
  (void)driver_.Stop();
  publish(false, "", false);
}

}  // namespace omnimerge::hw
