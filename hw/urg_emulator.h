// A Hokuyo URG-04LX on a pseudo-terminal, answering SCIP 2.0 (hw/scip.h) with
// scans from a ScanSource (a simulator, a log), so a driver - ours or any
// other tool - can be pointed at it. `omnimerge hw emulate urg` runs one.
//
// Commands answered: SCIP2.0 (the device starts in SCIP 1.1 unless told
// otherwise), VV, PP, II, BM, QT, RS, TM0/TM1/TM2, MD (continuous and
// counted); anything else gets status "0E". The sensor clock is 24 bits of
// milliseconds starting at `clock_start_ms`, so the wrap can be exercised.
// Ranges are rounded to millimetres; +inf, NaN, negative, below DMIN or
// above DMAX become error code 0 (no return).
//
// Faults, injected at any time from another thread: corrupted checksums,
// dropped bytes, garbage between replies, split writes, stalls, disconnects
// (the pty is closed and reopened behind the same link).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hw/emulated_device.h"
#include "hw/pty_device.h"
#include "hw/scip.h"
#include "robot/status.h"
#include "robot/time.h"

namespace omnimerge::hw {

// Ranges (m) for steps AMIN..AMAX of scan `index` at emulator time `t_s`
// (s since start). Shorter vectors are padded with no-return, longer cut.
using ScanSource = std::function<std::vector<float>(int64_t index, double t_s)>;

struct UrgEmulatorOptions {
  scip::SensorParams params;          // what PP reports
  double scan_period_s = 0.1;         // s per scan (600 rpm)
  uint32_t clock_start_ms = 0;        // sensor clock at start, ms (24 bits)
  bool start_in_scip2 = false;        // false: starts in SCIP 1.1 like old firmware
  std::string link;                   // symlink kept pointing at the pty ("" = none)
  uint64_t seed = 1;                  // for fault positions
  std::string serial = "H0000001";    // SERI in VV
};

// What the emulator sent, for comparison with what a driver received.
struct SentScan {
  int64_t index = 0;
  uint32_t timestamp_ms = 0;          // 24-bit sensor clock
  std::vector<uint32_t> ranges_mm;    // as encoded, for the requested steps
  bool faulty = false;                // a fault was injected into this reply
};

class UrgEmulator : public EmulatedDevice {
 public:
  static Result<std::unique_ptr<UrgEmulator>> Start(UrgEmulatorOptions options, ScanSource source);
  ~UrgEmulator() override;

  std::vector<SentScan> sent() const;
  int64_t commands() const { return commands_; }

 private:
  UrgEmulator(UrgEmulatorOptions options, ScanSource source, std::unique_ptr<PtyDevice> pty);
  void Run();
  void Handle(const std::string& line);
  void SendScan();
  void Reply(const std::string& echo, const std::string& status, const std::string& body = "");
  uint32_t SensorMs() const;
  double Elapsed() const;

  UrgEmulatorOptions options_;
  ScanSource source_;
  std::chrono::steady_clock::time_point start_;
  std::vector<SentScan> sent_;
  std::atomic<int64_t> commands_{0};
  // Device state (emulator thread only).
  bool scip2_ = false, laser_on_ = false, time_mode_ = false, streaming_ = false;
  scip::ScanRequest request_;
  std::string md_echo_;
  int remaining_ = 0;
  int64_t index_ = 0;
  std::chrono::steady_clock::time_point next_scan_{};
  std::string inbox_;
};

}  // namespace omnimerge::hw
