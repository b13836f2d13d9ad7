// A serial line opened the way a device driver needs it: raw 8N1 (no echo, no
// canonical mode, no flow control, no CR/LF translation), exclusive (TIOCEXCL),
// non-blocking, with reads and writes bounded by timeouts so a hung device or
// pseudo-terminal never hangs the caller.
//
// Works on real ports (RS-232, USB CDC-ACM) and on pseudo-terminal slaves
// (the emulators in hw/*_emulator.h), where the baud rate is stored but has no
// effect on the bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "robot/status.h"
#include "robot/time.h"

namespace omnimerge::hw {

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens `path` raw 8N1 at `baud` (one of the standard rates, e.g. 9600,
  // 19200, 38400, 57600, 115200) and takes it exclusively. Unavailable when the
  // device is absent or busy, InvalidArgument for an unsupported baud rate.
  static Result<SerialPort> Open(const std::string& path, int baud);

  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }

  Status SetBaud(int baud);
  // Discards bytes received and not read, and bytes written and not sent.
  void Flush();
  // Writes all of `data` within `timeout`; Unavailable on hang-up or timeout.
  Status Write(std::string_view data, Duration timeout);
  // Waits up to `timeout` for bytes and reads what is there (at most `max`).
  // Returns "" on timeout, Unavailable when the device hung up.
  Result<std::string> Read(size_t max, Duration timeout);
  void Close();

 private:
  int fd_ = -1;
  std::string path_;
};

// Maps a baud rate in bit/s to its termios constant; 0 when unsupported.
unsigned BaudConstant(int baud);
// The baud rate (bit/s) a termios-configured descriptor is set to; 0 if unknown.
int CurrentBaud(int fd);

// Host wall clock (Unix epoch), the clock of every hardware measurement.
Time WallTime();

}  // namespace omnimerge::hw
