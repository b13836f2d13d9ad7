// What the device emulators share: the pseudo-terminal they serve on, the
// emulator thread, and the fault requests (thread-safe). What a fault does to
// a reply is the emulator's business; this holds how many are pending.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <random>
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
  EmulatedDevice(std::unique_ptr<PtyDevice> pty, uint64_t seed) : pty_(std::move(pty)), rng_(seed) {}

  // The faults the next reply carries; takes one of each pending. Call with
  // mu_ held.
  struct ReplyFaults {
    bool corrupt = false, drop = false, garbage = false;
    bool any() const { return corrupt || drop || garbage; }
  };
  ReplyFaults TakeReplyFaultsLocked();
  // Applies the byte-level faults to an encoded reply: one byte dropped, and
  // junk_min + up to junk_spread random bytes in front of it. (Corrupting a
  // checksum is protocol-specific and left to the emulator.)
  void DropAndGarbage(const ReplyFaults& f, size_t junk_min, size_t junk_spread, std::string* out);

  std::unique_ptr<PtyDevice> pty_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;  // guards the fault requests and what derived classes add
  int corrupt_ = 0, drop_ = 0, garbage_ = 0;
  std::chrono::steady_clock::time_point stall_until_{};
  Duration replug_ = Duration();
  bool replug_pending_ = false;
  std::mt19937_64 rng_;    // fault positions and junk (emulator thread)
};

}  // namespace omnimerge::hw
