// Hokuyo URG-04LX driver over SCIP 2.0 (see hw/scip.h for the protocol).
//
// UrgDriver is synchronous: Connect() opens the port raw and exclusive, puts
// the sensor in SCIP 2.0, reads VV/PP/II, aligns the sensor clock with the
// host's (TM0/TM1/TM2), switches the laser on (BM) and starts continuous MD;
// ReadScan() returns the next good scan, counting and skipping corrupted
// replies. UrgDevice runs it on a thread: it reconnects when the device hangs
// up, stops sending scans or sends only garbage, and reports that in its
// health.
//
// Time stamps: the sensor stamps each scan with a 24-bit millisecond clock.
// At connection, TM1 is asked several times; the sample with the shortest
// round trip gives offset = (t_sent + t_received) / 2 - t_sensor. Scan stamps
// are host = offset + unwrapped sensor time (the 24-bit wrap, every 4.66 h,
// is unwrapped against the previous scan). A stamp later than the host time
// the reply was read is impossible, so it is clamped to it (clock drift).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "hw/scip.h"
#include "hw/serial_port.h"
#include "robot/measurements.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::hw {

struct UrgOptions {
  std::string port = "/dev/ttyACM0";  // device path
  int baud = 115200;                  // bit/s (ignored by USB CDC-ACM)
  Pose2 X_BL;                         // mounting pose of the laser in the base frame
  int start_step = -1;                // first step of MD; -1 = AMIN
  int end_step = -1;                  // last step of MD; -1 = AMAX
  int cluster = 1;                    // steps per reading (1..99)
  double reply_timeout_s = 0.3;       // s, for one command's reply
  double scan_timeout_s = 0.6;        // s without a good scan: the device is dead
  double reconnect_period_s = 0.3;    // s between reconnection attempts
  int time_samples = 3;               // TM1 requests used for clock alignment

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("port", port, "device path");
    v("baud", baud, "bit/s");
    v("start_step", start_step, "step (-1 = AMIN)");
    v("end_step", end_step, "step (-1 = AMAX)");
    v("cluster", cluster, "steps per reading");
    v("reply_timeout", reply_timeout_s, "s");
    v("scan_timeout", scan_timeout_s, "s");
    v("reconnect_period", reconnect_period_s, "s");
    v("time_samples", time_samples, "TM1 requests");
  }
};

struct UrgStats {
  int64_t scans = 0;          // good scans returned
  int64_t corrupted = 0;      // replies dropped: bad checksum, wrong length, garbage, partial
  int64_t stray = 0;          // well-formed replies nobody waited for
  int64_t overflows = 0;      // garbage runs without a message end, discarded
  int64_t connects = 0;       // successful Connect()s
  int64_t failed_connects = 0;
  int64_t disconnects = 0;    // sessions ended by hang-up, stall or too much garbage
  std::string last_error;     // most recent problem, for a person
};

class UrgDriver {
 public:
  explicit UrgDriver(UrgOptions options, std::function<Time()> clock = WallTime);

  Status Connect();
  // The next good scan within `timeout`; nullopt on timeout; Unavailable when
  // the device hung up (call Connect() again).
  Result<std::optional<LaserScan>> ReadScan(Duration timeout);
  // Stops streaming (QT), resets the sensor (RS) and closes the port.
  Status Stop();
  void Disconnect();
  bool connected() const { return port_.is_open(); }

  const UrgStats& stats() const { return stats_; }
  const scip::SensorParams& params() const { return params_; }
  const std::map<std::string, std::string>& version() const { return version_; }
  const std::map<std::string, std::string>& status_info() const { return status_; }
  uint32_t last_sensor_ms() const { return last_sensor_ms_; }  // 24-bit sensor clock of the last scan
  Duration clock_offset() const { return Duration::FromNanoseconds(offset_ns_); }
  const UrgOptions& options() const { return options_; }

 private:
  // Sends `command` and waits for the reply whose echo matches, skipping
  // others. Fails unless the status is one of `ok_statuses`.
  Result<scip::Message> Command(const std::string& command,
                                std::initializer_list<const char*> ok_statuses = {"00"});
  Result<std::optional<scip::Message>> NextMessage(Duration timeout);
  Status AlignClock();
  LaserScan MakeScan(const scip::ScanData& data, Time received);

  UrgOptions options_;
  std::function<Time()> clock_;
  SerialPort port_;
  scip::MessageSplitter splitter_;
  scip::SensorParams params_;
  scip::ScanRequest request_;
  std::map<std::string, std::string> version_;
  std::map<std::string, std::string> status_;
  UrgStats stats_;
  int64_t offset_ns_ = 0;       // host ns = offset + sensor ms * 1e6
  int64_t sensor_ms_full_ = 0;  // unwrapped sensor clock of the last scan, ms
  uint32_t last_sensor_ms_ = 0;
};

// Health of a device thread, for reports and tests.
struct DeviceHealth {
  bool connected = false;
  Time last_data;             // host time of the last good measurement
  int64_t dead_reports = 0;   // times the device was declared dead
  std::string last_error;
};

// UrgDriver on its own thread with reconnection. Scans go to `on_scan` from
// that thread.
class UrgDevice {
 public:
  UrgDevice(UrgOptions options, std::function<void(const LaserScan&)> on_scan,
            std::function<Time()> clock = WallTime);
  ~UrgDevice();
  void Start();
  void Shutdown();  // stops the thread, sends QT/RS, closes the port
  DeviceHealth health() const;
  UrgStats stats() const;

 private:
  void Run();
  UrgDriver driver_;
  std::function<void(const LaserScan&)> on_scan_;
  std::function<Time()> clock_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mu_;
  DeviceHealth health_;
  UrgStats stats_;
};

}  // namespace omnimerge::hw
