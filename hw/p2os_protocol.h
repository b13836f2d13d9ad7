// Pioneer P2OS / ARCOS packets, free of I/O so the parser can be fuzzed
// (hw/fuzz/p2os_fuzz.cc).
//
// Read from the ActivMedia/MobileRobots "Pioneer 3 Operations Manual" (ARCOS):
//  - Packet: 0xFA 0xFB, byte count N (the bytes that follow, checksum
//    included; 3..200), N-2 payload bytes, 16-bit checksum sent high byte
//    first. Checksum: the payload read as big-endian byte pairs summed in 16
//    bits; an odd last byte is XOR-ed into the sum.
//    We compare the received checksum as ((hi << 8) | lo) == computed: Player's
//    p2os driver writes `chksum == packet[size-2] << 8 | packet[size-1]`,
//    which parses as `(chksum == hi << 8) | lo` and accepts any packet whose
//    last byte is non-zero (tested in hw/p2os_test.cc).
//  - Client command payload: command number, then for commands with an
//    argument a type byte (0x3B positive integer, 0x1B negative integer, 0x2B
//    string) and the absolute value as a 16-bit little-endian integer.
//  - Server information packet (standard SIP), all integers little-endian:
//      type 0x32 (stopped) / 0x33 (moving), XPOS, YPOS (mm, 15 bits, wrap at
//      32768), THPOS (2 pi / 4096 rad per unit, 12 bits), L VEL, R VEL (int16
//      mm/s), BATTERY (uint8, 0.1 V), STALL AND BUMPERS (uint16: bit 0 left
//      wheel stalled, bit 8 right wheel stalled), CONTROL (int16), FLAGS
//      (uint16, bit 0 motors enabled), COMPASS (uint8), SONAR COUNT (uint8)
//      and that many (number uint8, range uint16 mm); then optionally
//      GRIP_STATE, ANPORT, ANALOG, DIGIN, DIGOUT (uint8 each), BATTERYX10
//      (uint16, 0.1 V), CHARGESTATE (uint8), ROTVEL (int16, 0.1 deg/s).
//    Reading of the manual: THPOS is taken as 12-bit "angle units" with the
//    P3-DX conversion factor 0.001534 rad = 2 pi / 4096 (Player's table).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "robot/status.h"

namespace omnimerge::hw::p2os {

inline constexpr uint8_t kHeader0 = 0xFA;
inline constexpr uint8_t kHeader1 = 0xFB;
inline constexpr int kMinCount = 3;    // one payload byte + checksum
inline constexpr int kMaxCount = 200;  // bytes after the count byte

// Client command numbers.
enum Command : uint8_t {
  kSync0 = 0, kPulse = 0, kSync1 = 1, kOpen = 1, kSync2 = 2, kClose = 2, kEnable = 4,
  kSetA = 5, kSetV = 6, kSetRv = 10, kVel = 11, kRvel = 21, kSetRa = 23, kStop = 29,
  kVel2 = 32, kEStop = 55,
};
inline constexpr uint8_t kArgInt = 0x3B;
inline constexpr uint8_t kArgNegInt = 0x1B;
inline constexpr uint8_t kArgString = 0x2B;

uint16_t Checksum(std::span<const uint8_t> payload);
// The framed packet for `payload` (1..198 bytes).
std::string Frame(std::span<const uint8_t> payload);
std::string CommandPacket(uint8_t command);
// `argument` is clamped to -32767..32767.
std::string CommandPacket(uint8_t command, int argument);

struct ClientCommand {
  uint8_t command = 0;
  bool has_argument = false;
  int argument = 0;
};
Result<ClientCommand> ParseCommand(std::span<const uint8_t> payload);

struct Sip {
  bool moving = false;
  uint16_t x_raw = 0;       // mm mod 32768
  uint16_t y_raw = 0;       // mm mod 32768
  uint16_t th_raw = 0;      // 2 pi / 4096 rad, mod 4096
  int16_t left_mmps = 0;    // mm/s
  int16_t right_mmps = 0;   // mm/s
  uint8_t battery_dv = 0;   // 0.1 V
  uint16_t stall_bumpers = 0;
  int16_t control = 0;
  uint16_t flags = 0;
  uint8_t compass = 0;
  std::vector<std::pair<uint8_t, uint16_t>> sonars;  // (number, range mm)
  bool has_extension = false;  // the optional fields below were present
  uint16_t battery_x10 = 0;    // 0.1 V
  int16_t rotvel_ddps = 0;     // 0.1 deg/s

  bool left_stalled() const { return stall_bumpers & 0x0001; }
  bool right_stalled() const { return stall_bumpers & 0x0100; }
  bool motors_enabled() const { return flags & 0x0001; }
  double battery_v() const { return has_extension && battery_x10 ? battery_x10 * 0.1 : battery_dv * 0.1; }
};
bool IsSip(std::span<const uint8_t> payload);  // type byte 0x3s
Result<Sip> ParseSip(std::span<const uint8_t> payload);
std::vector<uint8_t> EncodeSip(const Sip& sip);

// Cuts packets out of a byte stream. After garbage, a bad count or a bad
// checksum it drops one byte and searches for the next 0xFA 0xFB, so it
// resynchronises on the next good packet.
class PacketReader {
 public:
  void Append(std::string_view bytes);
  // The payload of the next packet with a good checksum, if complete.
  std::optional<std::vector<uint8_t>> Next();
  void Clear() { buffer_.clear(); }
  int64_t bad_checksums() const { return bad_checksums_; }
  int64_t skipped_bytes() const { return skipped_bytes_; }

 private:
  std::string buffer_;
  int64_t bad_checksums_ = 0;
  int64_t skipped_bytes_ = 0;
};

}  // namespace omnimerge::hw::p2os
