// Hokuyo SCIP 2.0 (URG-04LX): encoding, checksums and message parsing, free of
// any I/O so the parser can be fuzzed (hw/fuzz/scip_fuzz.cc).
//
// The protocol as read from the "URG Series Communication Protocol
// Specification SCIP 2.0" (Hokuyo):
//  - A command is ASCII terminated by LF. The reply is the echo of the command
//    line, a status line, zero or more data lines, and an empty line, so every
//    message ends with "\n\n".
//  - Status line: two characters and their checksum ("00P"); SCIP 1.1 devices
//    answer one character without checksum ("0") to "SCIP2.0".
//  - Every data line is payload + one checksum character,
//    checksum = (sum of payload bytes & 0x3F) + 0x30. In VV/PP/II lines
//    ("DMIN:20;4") the payload is "KEY:value" and the ';' is not summed.
//  - Numbers are encoded N characters of 6 bits each, each + 0x30, most
//    significant first: 2 (MS), 3 (MD, ranges up to 262143 mm) or 4 (time
//    stamps, 24 bits of milliseconds that wrap every 4.66 hours).
//  - MD/MS range data come in lines of at most 64 payload characters; one
//    3-character value may straddle two lines, so lines are joined before
//    decoding.
//  - URG-04LX readings below 20 mm are error codes (no return).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "robot/status.h"

namespace omnimerge::hw::scip {

inline constexpr size_t kMaxDataLine = 64;   // payload characters per data line
inline constexpr size_t kMaxMessage = 16384; // bytes; a longer "message" is garbage

char Checksum(std::string_view payload);
// Encodes `value` (0 <= value < 64^chars) in `chars` characters.
std::string Encode(uint32_t value, int chars);
// Decodes 1-4 characters; nullopt when a character is outside 0x30..0x6F.
std::optional<uint32_t> Decode(std::string_view text);

// One reply, split at LF (the final empty line removed).
struct Message {
  std::string echo;                // the command line as echoed
  std::string status;              // status characters without checksum ("00", "99", "0")
  std::vector<std::string> lines;  // data lines with their checksum character
};

// Splits "echo\nstatus\n(data\n)*" (the message without its final "\n") and
// checks the status checksum (absent for one-character SCIP 1.1 statuses).
Result<Message> ParseMessage(std::string_view text);

// Checks the checksum of a data line and returns its payload.
Result<std::string_view> DataLinePayload(std::string_view line);

// "KEY:value;c" lines of VV, PP and II into a map; bad lines are errors.
Result<std::map<std::string, std::string>> ParseKeyValues(const Message& message);

// The parameters PP reports (URG-04LX values as defaults).
struct SensorParams {
  int dmin_mm = 20;      // mm, shorter readings are error codes
  int dmax_mm = 5600;    // mm, usable maximum
  int ares = 1024;       // steps per revolution
  int amin = 44;         // first usable step
  int amax = 725;        // last usable step
  int afrt = 384;        // step pointing forward (angle 0)
  int scan_rpm = 600;    // motor speed, rev/min
  Status Validate() const;
  double StepAngle(int step) const;  // rad, counter-clockwise, 0 = forward
  std::string ToPp() const;          // PP reply body lines (for the emulator)
};
Result<SensorParams> ParseParams(const std::map<std::string, std::string>& kv);

// An MD/MS request: MDsssseeeeccsnn.
struct ScanRequest {
  int start_step = 44;
  int end_step = 725;
  int cluster = 1;       // steps merged into one reading (1-99)
  int interval = 0;      // scans skipped between two sent (0-9)
  int count = 0;         // scans to send, 0 = until QT (0-99)
  std::string Command(char prefix = 'D') const;  // "MD0044072501000"
  int Readings() const { return (end_step - start_step) / cluster + 1; }
};
Result<ScanRequest> ParseScanCommand(std::string_view echo);

// A decoded MD data reply.
struct ScanData {
  uint32_t timestamp_ms = 0;        // 24-bit sensor clock, ms
  std::vector<uint32_t> ranges_mm;  // raw values, error codes included
};
// Decodes the data lines of an MD reply (status "99"): the time stamp line
// and range lines with checksums, values straddling lines, and the count
// the echoed request implies. Any defect is DataLoss naming it.
Result<ScanData> ParseScanData(const Message& message, int encoding_chars = 3);

// Accumulates bytes from the line and yields complete messages; resynchronises
// after garbage by dropping everything up to the next "\n\n" and caps the
// buffer so a stream of garbage without blank lines cannot grow it.
class MessageSplitter {
 public:
  void Append(std::string_view bytes);
  // The next complete message (without the final blank line), if any.
  std::optional<std::string> Next();
  void Clear() { buffer_.clear(); }
  int64_t overflows() const { return overflows_; }

 private:
  std::string buffer_;
  int64_t overflows_ = 0;
};

}  // namespace omnimerge::hw::scip
