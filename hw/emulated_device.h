// What the device emulators share: the pseudo-terminal they serve on, the
// emulator thread, and the fault requests (thread-safe). What a fault does to
// a reply is the emulator's business; this holds how many are pending.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "hw/pty_device.h"
#include "robot/time.h"

namespace omnimerge::hw {

class EmulatedDevice {
 public:
  virtual ~EmulatedDevice() = default;
  EmulatedDevice(const EmulatedDevice&) = delete;
  EmulatedDevice& operator=(const EmulatedDevice&) = delete;

  std::string device_path() const { return pty_->path(); }
  // Faults; each applies to the next `n` replies.
  void CorruptChecksums(int n);
  void DropBytes(int n);
  void InjectGarbage(int n);          // `n` bursts of random bytes before replies
  void SetSplitWrites(bool on);
  void Stall(Duration d);             // answers nothing for `d`, then resumes
  void Disconnect(Duration unplugged = Duration::FromMilliseconds(50));
  // Stops the emulator thread (derived destructors call it first).
  void Shutdown();

 protected:
  explicit EmulatedDevice(std::unique_ptr<PtyDevice> pty) : pty_(std::move(pty)) {}

  std::unique_ptr<PtyDevice> pty_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;  // guards the fault requests and what derived classes add
  int corrupt_ = 0, drop_ = 0, garbage_ = 0;
  std::chrono::steady_clock::time_point stall_until_{};
  Duration replug_ = Duration();
  bool replug_pending_ = false;
};

}  // namespace omnimerge::hw
