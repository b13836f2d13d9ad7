// The device side of an emulated serial device: a pseudo-terminal (openpty)
// whose slave is what a driver opens, plus the faults a real line shows.
//
// The slave is put in raw mode at once (so nothing is echoed back before the
// driver configures it) and the emulator keeps it open, so the master never
// reads EIO while no driver is attached. With `link` set, a symbolic link is
// kept pointing at the current slave: Replug() closes the pty (the driver sees
// a hang-up, as when a USB cable is pulled) and opens a new one behind the
// same link, as a re-enumerated USB device would appear.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <string_view>

#include "robot/status.h"
#include "robot/time.h"

namespace omnimerge::hw {

class PtyDevice {
 public:
  ~PtyDevice();
  static Result<std::unique_ptr<PtyDevice>> Create(const std::string& link, uint64_t seed);
  PtyDevice(const PtyDevice&) = delete;
  PtyDevice& operator=(const PtyDevice&) = delete;

  // The path a driver should open: the link if any, else the slave's name.
  std::string path() const;
  const std::string& slave_name() const { return slave_name_; }
  int master_fd() const { return master_; }
  // Baud rate the driver has set on the slave (bit/s; 0 if unknown).
  int driver_baud() const;

  // Waits up to `timeout` for bytes from the driver; "" on timeout.
  std::string Read(Duration timeout);
  // Writes `bytes` to the driver (split when split_writes is on). Bytes that
  // cannot be written for 200 ms (nobody reading) are dropped.
  void Write(std::string_view bytes);
  // Closes the pty and, after `unplugged`, opens a new one behind the link.
  Status Replug(Duration unplugged);
  void set_split_writes(bool on) { split_writes_ = on; }

 private:
  PtyDevice() = default;
  Status OpenPty();
  void ClosePty();

  std::string link_;
  std::string slave_name_;
  int master_ = -1;
  int slave_ = -1;
  bool split_writes_ = false;
  std::mt19937_64 rng_;
};

}  // namespace omnimerge::hw
