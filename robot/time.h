// One clock for simulation, wall time and replay: integer nanosecond ticks.
//
// The epoch is the source's: 0 at simulator start, the Unix epoch for hardware
// (host wall clock), and whatever a recorded log holds for replay. Integer ticks
// make ordering and equality exact, which record/replay identity depends on.
#pragma once

#include <cstdint>
#include <compare>

namespace omnimerge {

class Duration {
 public:
  constexpr Duration() = default;
  static constexpr Duration FromNanoseconds(int64_t ns) { return Duration(ns); }
  static constexpr Duration FromMicroseconds(int64_t us) { return Duration(us * 1000); }
  static constexpr Duration FromMilliseconds(int64_t ms) { return Duration(ms * 1000000); }
  // Rounded to the nearest nanosecond; saturates at the ticks' reach
  // (+-9.2e9 s, 292 years) instead of overflowing, and NaN reads as 0.
  // Inputs from outside (logs, command lines) are checked against that reach
  // where they are read, with an error naming them.
  static constexpr double kMaxSeconds = 9.2e9;  // s, the ticks' reach (just inside int64's 9.22e18 ns)
  static constexpr Duration FromSeconds(double s) {
    constexpr double kMaxNs = kMaxSeconds * 1e9;  // ns
    const double ns = s * 1e9 + (s >= 0 ? 0.5 : -0.5);
    if (!(ns == ns)) return Duration(0);
    if (ns >= kMaxNs) return Duration(static_cast<int64_t>(kMaxNs));
    if (ns <= -kMaxNs) return Duration(-static_cast<int64_t>(kMaxNs));
    return Duration(static_cast<int64_t>(ns));
  }
  constexpr int64_t nanoseconds() const { return ns_; }
  constexpr double seconds() const { return static_cast<double>(ns_) * 1e-9; }

  constexpr Duration operator+(Duration o) const { return Duration(ns_ + o.ns_); }
  constexpr Duration operator-(Duration o) const { return Duration(ns_ - o.ns_); }
  constexpr Duration operator*(int64_t k) const { return Duration(ns_ * k); }
  constexpr Duration operator-() const { return Duration(-ns_); }
  constexpr auto operator<=>(const Duration&) const = default;

 private:
  explicit constexpr Duration(int64_t ns) : ns_(ns) {}
  int64_t ns_ = 0;  // ns
};

class Time {
 public:
  constexpr Time() = default;
  static constexpr Time FromNanoseconds(int64_t ns) { return Time(ns); }
  static constexpr Time FromSeconds(double s) {
    return Time(Duration::FromSeconds(s).nanoseconds());
  }
  constexpr int64_t nanoseconds() const { return ns_; }  // ns since the source's epoch
  constexpr double seconds() const { return static_cast<double>(ns_) * 1e-9; }

  constexpr Time operator+(Duration d) const { return Time(ns_ + d.nanoseconds()); }
  constexpr Time operator-(Duration d) const { return Time(ns_ - d.nanoseconds()); }
  constexpr Duration operator-(Time o) const { return Duration::FromNanoseconds(ns_ - o.ns_); }
  constexpr Time& operator+=(Duration d) { ns_ += d.nanoseconds(); return *this; }
  constexpr auto operator<=>(const Time&) const = default;

 private:
  explicit constexpr Time(int64_t ns) : ns_(ns) {}
  int64_t ns_ = 0;  // ns
};

}  // namespace omnimerge
