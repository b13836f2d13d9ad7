#include "hw/p2os_protocol.h"

#include <algorithm>

namespace omnimerge::hw::p2os {
namespace {

void Put16(std::vector<uint8_t>& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v & 0xFF));
  out.push_back(static_cast<uint8_t>(v >> 8));
}

uint16_t Get16(std::span<const uint8_t> p, size_t i) {
  return static_cast<uint16_t>(p[i] | (p[i + 1] << 8));
}

}  // namespace

uint16_t Checksum(std::span<const uint8_t> payload) {
  uint32_t c = 0;
  size_t i = 0;
  for (; i + 1 < payload.size(); i += 2) {
    c += static_cast<uint32_t>(payload[i] << 8) | payload[i + 1];
    c &= 0xFFFF;
  }
  if (i < payload.size()) c ^= payload[i];
  return static_cast<uint16_t>(c);
}

std::string Frame(std::span<const uint8_t> payload) {
  std::string out;
  out.reserve(payload.size() + 5);
  out += static_cast<char>(kHeader0);
  out += static_cast<char>(kHeader1);
  out += static_cast<char>(payload.size() + 2);
  out.append(reinterpret_cast<const char*>(payload.data()), payload.size());
  const uint16_t c = Checksum(payload);
  out += static_cast<char>(c >> 8);
  out += static_cast<char>(c & 0xFF);
  return out;
}

std::string CommandPacket(uint8_t command) {
  const uint8_t p[1] = {command};
  return Frame(p);
}

std::string CommandPacket(uint8_t command, int argument) {
  argument = std::clamp(argument, -32767, 32767);
  const int mag = argument < 0 ? -argument : argument;
  const uint8_t p[4] = {command, argument < 0 ? kArgNegInt : kArgInt, static_cast<uint8_t>(mag & 0xFF),
                        static_cast<uint8_t>(mag >> 8)};
  return Frame(p);
}

Result<ClientCommand> ParseCommand(std::span<const uint8_t> payload) {
  if (payload.empty()) return DataLoss("P2OS command packet is empty");
  ClientCommand c;
  c.command = payload[0];
  if (payload.size() == 1) return c;
  if (payload.size() < 4) return DataLoss("P2OS command " + std::to_string(c.command) + ": argument truncated");
  if (payload[1] == kArgString) {
    c.has_argument = false;  // string arguments carry no integer
    return c;
  }
  if (payload[1] != kArgInt && payload[1] != kArgNegInt) {
    return DataLoss("P2OS command " + std::to_string(c.command) + ": unknown argument type " +
                    std::to_string(payload[1]));
  }
  c.has_argument = true;
  c.argument = Get16(payload, 2);
  if (payload[1] == kArgNegInt) c.argument = -c.argument;
  return c;
}

bool IsSip(std::span<const uint8_t> payload) {
  return !payload.empty() && (payload[0] & 0xF0) == 0x30;
}

Result<Sip> ParseSip(std::span<const uint8_t> p) {
  if (!IsSip(p)) return DataLoss("not a P2OS server information packet");
  if (p.size() < 20) return DataLoss("P2OS SIP has " + std::to_string(p.size()) + " bytes, at least 20 needed");
  Sip s;
  s.moving = p[0] == 0x33;
  s.x_raw = Get16(p, 1) & 0x7FFF;
  s.y_raw = Get16(p, 3) & 0x7FFF;
  s.th_raw = Get16(p, 5) & 0x0FFF;
  s.left_mmps = static_cast<int16_t>(Get16(p, 7));
  s.right_mmps = static_cast<int16_t>(Get16(p, 9));
  s.battery_dv = p[11];
  s.stall_bumpers = Get16(p, 12);
  s.control = static_cast<int16_t>(Get16(p, 14));
  s.flags = Get16(p, 16);
  s.compass = p[18];
  const size_t n = p[19];
  size_t i = 20;
  if (p.size() < i + 3 * n) return DataLoss("P2OS SIP: " + std::to_string(n) + " sonar readings announced, packet too short");
  for (size_t k = 0; k < n; ++k, i += 3) s.sonars.push_back({p[i], Get16(p, i + 1)});
  if (p.size() >= i + 10) {
    s.has_extension = true;
    s.battery_x10 = Get16(p, i + 5);
    s.rotvel_ddps = static_cast<int16_t>(Get16(p, i + 8));
  }
  return s;
}

std::vector<uint8_t> EncodeSip(const Sip& s) {
  std::vector<uint8_t> out;
  out.push_back(s.moving ? 0x33 : 0x32);
  Put16(out, s.x_raw & 0x7FFF);
  Put16(out, s.y_raw & 0x7FFF);
  Put16(out, s.th_raw & 0x0FFF);
  Put16(out, static_cast<uint16_t>(s.left_mmps));
  Put16(out, static_cast<uint16_t>(s.right_mmps));
  out.push_back(s.battery_dv);
  Put16(out, s.stall_bumpers);
  Put16(out, static_cast<uint16_t>(s.control));
  Put16(out, s.flags);
  out.push_back(s.compass);
  const size_t n = std::min<size_t>(s.sonars.size(), 32);
  out.push_back(static_cast<uint8_t>(n));
  for (size_t k = 0; k < n; ++k) {
    out.push_back(s.sonars[k].first);
    Put16(out, s.sonars[k].second);
  }
  if (s.has_extension) {
    for (int k = 0; k < 5; ++k) out.push_back(0);  // grip, anport, analog, digin, digout
    Put16(out, s.battery_x10);
    out.push_back(0);                                // chargestate
    Put16(out, static_cast<uint16_t>(s.rotvel_ddps));
  }
  return out;
}

void PacketReader::Append(std::string_view bytes) {
  buffer_.append(bytes);
  if (buffer_.size() > 64 * 1024) {  // nobody drains: keep the tail
    skipped_bytes_ += static_cast<int64_t>(buffer_.size() - 1024);
    buffer_.erase(0, buffer_.size() - 1024);
  }
}

std::optional<std::vector<uint8_t>> PacketReader::Next() {
  while (true) {
    size_t start = 0;
    while (start + 1 < buffer_.size() &&
           !(static_cast<uint8_t>(buffer_[start]) == kHeader0 && static_cast<uint8_t>(buffer_[start + 1]) == kHeader1)) {
      ++start;
    }
    if (start > 0) {
      skipped_bytes_ += static_cast<int64_t>(start);
      buffer_.erase(0, start);
    }
    if (buffer_.size() < 3) return std::nullopt;
    const int count = static_cast<uint8_t>(buffer_[2]);
    if (count < kMinCount || count > kMaxCount) {  // not a header after all
      buffer_.erase(0, 1);
      ++skipped_bytes_;
      continue;
    }
    if (buffer_.size() < static_cast<size_t>(count) + 3) return std::nullopt;
    const auto* b = reinterpret_cast<const uint8_t*>(buffer_.data());
    std::span<const uint8_t> payload(b + 3, static_cast<size_t>(count) - 2);
    const uint16_t got = static_cast<uint16_t>((b[count + 1] << 8) | b[count + 2]);
    if (Checksum(payload) != got) {
      ++bad_checksums_;
      buffer_.erase(0, 1);
      ++skipped_bytes_;
      continue;
    }
    std::vector<uint8_t> out(payload.begin(), payload.end());
    buffer_.erase(0, static_cast<size_t>(count) + 3);
    return out;
  }
}

}  // namespace omnimerge::hw::p2os
