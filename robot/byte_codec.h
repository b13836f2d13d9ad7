// Little-endian binary encoding shared by every versioned file format of the
// project (run logs, maps, databases). Readers never read past the end: each
// Get returns false instead, and the caller reports a DataLoss with context.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "robot/check.h"
#include "robot/pose2.h"

namespace omnimerge {

static_assert(std::endian::native == std::endian::little,
              "the binary codecs assume a little-endian host");

class ByteWriter {
 public:
  template <typename T>
    requires std::is_arithmetic_v<T>
  void Put(T v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void PutString(const std::string& s) {
    OM_CHECK(s.size() <= 0xFFFF);
    Put<uint16_t>(static_cast<uint16_t>(s.size()));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  void PutPose(const Pose2& p) { Put(p.x); Put(p.y); Put(p.theta); }
  void PutBytes(std::span<const uint8_t> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  size_t size() const { return bytes_.size(); }
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  std::vector<uint8_t> Take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> b) : b_(b) {}
  template <typename T>
    requires std::is_arithmetic_v<T>
  bool Get(T* v) {
    if (b_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetString(std::string* s) {
    uint16_t n = 0;
    if (!Get(&n) || b_.size() - pos_ < n) return false;
    s->assign(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += n;
    return true;
  }
  bool GetPose(Pose2* p) { return Get(&p->x) && Get(&p->y) && Get(&p->theta); }
  bool GetBytes(size_t n, std::vector<uint8_t>* out) {
    if (b_.size() - pos_ < n) return false;
    out->assign(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
                b_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
    return true;
  }
  // A view of the next n bytes (false if fewer remain).
  bool GetSpan(size_t n, std::span<const uint8_t>* out) {
    if (b_.size() - pos_ < n) return false;
    *out = b_.subspan(pos_, n);
    pos_ += n;
    return true;
  }
  size_t remaining() const { return b_.size() - pos_; }
  size_t position() const { return pos_; }

 private:
  std::span<const uint8_t> b_;
  size_t pos_ = 0;
};

}  // namespace omnimerge
