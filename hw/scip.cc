#include "hw/scip.h"

#include <cmath>
#include <numbers>

namespace omnimerge::hw::scip {
namespace {

bool AllDigits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

int Digits(std::string_view s) {
  int v = 0;
  for (char c : s) v = v * 10 + (c - '0');
  return v;
}

std::string Quote(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) {
    if (c >= 0x20 && c < 0x7F) {
      out += c;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(c));
      out += buf;
    }
  }
  if (s.size() > 40) out += "...";
  return "'" + out + "'";
}

}  // namespace

char Checksum(std::string_view payload) {
  unsigned sum = 0;
  for (char c : payload) sum += static_cast<unsigned char>(c);
  return static_cast<char>((sum & 0x3F) + 0x30);
}

std::string Encode(uint32_t value, int chars) {
  std::string out(static_cast<size_t>(chars), '0');
  for (int i = chars - 1; i >= 0; --i) {
    out[static_cast<size_t>(i)] = static_cast<char>((value & 0x3F) + 0x30);
    value >>= 6;
  }
  return out;
}

std::optional<uint32_t> Decode(std::string_view text) {
  if (text.empty() || text.size() > 4) return std::nullopt;
  uint32_t v = 0;
  for (char c : text) {
    const int d = static_cast<unsigned char>(c) - 0x30;
    if (d < 0 || d > 0x3F) return std::nullopt;
    v = (v << 6) | static_cast<uint32_t>(d);
  }
  return v;
}

Result<Message> ParseMessage(std::string_view text) {
  std::vector<std::string_view> parts;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) {
      parts.push_back(text.substr(begin));
      break;
    }
    parts.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  if (parts.size() < 2) return DataLoss("SCIP reply " + Quote(text) + " has no status line");
  Message m;
  m.echo = std::string(parts[0]);
  const std::string_view status = parts[1];
  if (status.size() == 1) {
    m.status = std::string(status);  // SCIP 1.1 answer to "SCIP2.0"
  } else if (status.size() == 3) {
    if (Checksum(status.substr(0, 2)) != status[2]) {
      return DataLoss("SCIP reply to " + Quote(m.echo) + ": bad status checksum in " + Quote(status));
    }
    m.status = std::string(status.substr(0, 2));
  } else {
    return DataLoss("SCIP reply to " + Quote(m.echo) + ": status line " + Quote(status) +
                    " has the wrong length");
  }
  for (size_t i = 2; i < parts.size(); ++i) {
    if (parts[i].empty()) return DataLoss("SCIP reply to " + Quote(m.echo) + ": empty data line");
    m.lines.emplace_back(parts[i]);
  }
  return m;
}

Result<std::string_view> DataLinePayload(std::string_view line) {
  if (line.size() < 2) return DataLoss("SCIP data line " + Quote(line) + " is too short");
  const std::string_view payload = line.substr(0, line.size() - 1);
  if (Checksum(payload) != line.back()) {
    return DataLoss("SCIP data line " + Quote(line) + " has a bad checksum");
  }
  return payload;
}

Result<std::map<std::string, std::string>> ParseKeyValues(const Message& message) {
  std::map<std::string, std::string> kv;
  for (const std::string& line : message.lines) {
    // "KEY:value;c": the checksum covers "KEY:value", not the ';'.
    if (line.size() < 4 || line[line.size() - 2] != ';') {
      return DataLoss("SCIP " + message.echo + " line " + Quote(line) + " is not 'KEY:value;sum'");
    }
    const std::string_view payload = std::string_view(line).substr(0, line.size() - 2);
    if (Checksum(payload) != line.back()) {
      return DataLoss("SCIP " + message.echo + " line " + Quote(line) + " has a bad checksum");
    }
    const size_t colon = payload.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      return DataLoss("SCIP " + message.echo + " line " + Quote(line) + " has no 'KEY:'");
    }
    kv[std::string(payload.substr(0, colon))] = std::string(payload.substr(colon + 1));
  }
  return kv;
}

Status SensorParams::Validate() const {
  if (dmin_mm < 0 || dmax_mm <= dmin_mm) return InvalidArgument("DMIN/DMAX out of order");
  if (ares <= 0 || ares > 65536) return InvalidArgument("ARES must be positive");
  if (amin < 0 || amax < amin || amax >= ares * 2) return InvalidArgument("AMIN/AMAX out of order");
  if (afrt < amin || afrt > amax) return InvalidArgument("AFRT outside AMIN..AMAX");
  if (scan_rpm <= 0 || scan_rpm > 100000) return InvalidArgument("SCAN must be positive");
  return Status::Ok();
}

double SensorParams::StepAngle(int step) const {
  return (step - afrt) * 2.0 * std::numbers::pi / ares;
}

std::string SensorParams::ToPp() const {
  std::string out;
  auto line = [&](const std::string& payload) { out += payload + ";" + Checksum(payload) + "\n"; };
  line("MODL:URG-04LX(Hokuyo Automatic Co.,Ltd.)");
  line("DMIN:" + std::to_string(dmin_mm));
  line("DMAX:" + std::to_string(dmax_mm));
  line("ARES:" + std::to_string(ares));
  line("AMIN:" + std::to_string(amin));
  line("AMAX:" + std::to_string(amax));
  line("AFRT:" + std::to_string(afrt));
  line("SCAN:" + std::to_string(scan_rpm));
  return out;
}

Result<SensorParams> ParseParams(const std::map<std::string, std::string>& kv) {
  SensorParams p;
  auto get = [&](const char* key, int* out) -> Status {
    auto it = kv.find(key);
    if (it == kv.end()) return DataLoss(std::string("PP reply has no ") + key);
    // Values may carry a unit suffix ("SCAN:600[rpm]" on some firmware).
    std::string_view v = it->second;
    size_t n = 0;
    while (n < v.size() && v[n] >= '0' && v[n] <= '9') ++n;
    if (n == 0 || n > 7) return DataLoss(std::string("PP ") + key + " is not a number: " + Quote(v));
    *out = Digits(v.substr(0, n));
    return Status::Ok();
  };
  OM_RETURN_IF_ERROR(get("DMIN", &p.dmin_mm));
  OM_RETURN_IF_ERROR(get("DMAX", &p.dmax_mm));
  OM_RETURN_IF_ERROR(get("ARES", &p.ares));
  OM_RETURN_IF_ERROR(get("AMIN", &p.amin));
  OM_RETURN_IF_ERROR(get("AMAX", &p.amax));
  OM_RETURN_IF_ERROR(get("AFRT", &p.afrt));
  OM_RETURN_IF_ERROR(get("SCAN", &p.scan_rpm));
  const Status s = p.Validate();
  if (!s.ok()) return DataLoss("PP parameters are inconsistent: " + s.message());
  return p;
}

std::string ScanRequest::Command(char prefix) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "M%c%04d%04d%02d%01d%02d", prefix, start_step, end_step, cluster,
                interval, count);
  return buf;
}

Result<ScanRequest> ParseScanCommand(std::string_view echo) {
  const size_t semi = echo.find(';');
  const std::string_view cmd = echo.substr(0, semi);
  if (cmd.size() != 15 || cmd[0] != 'M' || (cmd[1] != 'D' && cmd[1] != 'S') ||
      !AllDigits(cmd.substr(2))) {
    return DataLoss("not an MD/MS command: " + Quote(echo));
  }
  ScanRequest r;
  r.start_step = Digits(cmd.substr(2, 4));
  r.end_step = Digits(cmd.substr(6, 4));
  r.cluster = Digits(cmd.substr(10, 2));
  r.interval = Digits(cmd.substr(12, 1));
  r.count = Digits(cmd.substr(13, 2));
  if (r.end_step < r.start_step) return DataLoss("MD end step before start step in " + Quote(echo));
  if (r.cluster == 0) r.cluster = 1;  // 00 means 1 in the specification
  return r;
}

Result<ScanData> ParseScanData(const Message& message, int encoding_chars) {
  OM_ASSIGN_OR_RETURN(const ScanRequest req, ParseScanCommand(message.echo));
  if (message.status != "99") {
    return DataLoss("MD reply status '" + message.status + "' carries no scan");
  }
  if (message.lines.empty()) return DataLoss("MD reply has no time stamp line");
  OM_ASSIGN_OR_RETURN(const std::string_view ts, DataLinePayload(message.lines[0]));
  if (ts.size() != 4) return DataLoss("MD time stamp line " + Quote(message.lines[0]) + " is not 4 characters");
  ScanData out;
  out.timestamp_ms = *Decode(ts);
  const size_t expected = static_cast<size_t>(req.Readings()) * static_cast<size_t>(encoding_chars);
  std::string data;
  data.reserve(expected);
  for (size_t i = 1; i < message.lines.size(); ++i) {
    OM_ASSIGN_OR_RETURN(const std::string_view payload, DataLinePayload(message.lines[i]));
    const bool last = i + 1 == message.lines.size();
    if (payload.size() > kMaxDataLine || (!last && payload.size() != kMaxDataLine)) {
      return DataLoss("MD data line " + std::to_string(i) + " has " + std::to_string(payload.size()) +
                      " characters (blocks are 64)");
    }
    data.append(payload);
  }
  if (data.size() != expected) {
    return DataLoss("MD reply has " + std::to_string(data.size()) + " data characters, " +
                    std::to_string(expected) + " expected for " + std::to_string(req.Readings()) +
                    " readings");
  }
  out.ranges_mm.reserve(static_cast<size_t>(req.Readings()));
  for (size_t i = 0; i < data.size(); i += static_cast<size_t>(encoding_chars)) {
    const std::optional<uint32_t> v = Decode(std::string_view(data).substr(i, static_cast<size_t>(encoding_chars)));
    if (!v) return DataLoss("MD reading " + std::to_string(i / encoding_chars) + " is not SCIP-encoded");
    out.ranges_mm.push_back(*v);
  }
  return out;
}

void MessageSplitter::Append(std::string_view bytes) {
  buffer_.append(bytes);
  if (buffer_.size() > kMaxMessage && buffer_.find("\n\n") == std::string::npos) {
    // Garbage with no message end in sight: keep only a trailing LF, which may
    // be the first half of the next terminator.
    const bool lf = buffer_.back() == '\n';
    buffer_.clear();
    if (lf) buffer_ = "\n";
    ++overflows_;
  }
}

std::optional<std::string> MessageSplitter::Next() {
  size_t start = 0;
  while (start < buffer_.size() && buffer_[start] == '\n') ++start;  // stray blank lines
  if (start > 0) buffer_.erase(0, start);
  const size_t end = buffer_.find("\n\n");
  if (end == std::string::npos) return std::nullopt;
  std::string message = buffer_.substr(0, end);
  buffer_.erase(0, end + 2);
  return message;
}

}  // namespace omnimerge::hw::scip
