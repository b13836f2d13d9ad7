// A small, copyable, hashable random generator for simulated noise.
//
// xoshiro256++ (Blackman & Vigna 2019) seeded through splitmix64, with our own
// normal deviates (Marsaglia polar method, spare cached in the state), so the
// bytes a simulation produces depend only on the seed, not on the standard
// library's distribution implementations. 40 bytes of state: cheap to copy
// into a SimState, to compare and to hash.
#pragma once

#include <cmath>
#include <cstdint>

namespace omnimerge::sim {

// splitmix64 step (also used to derive one stream's seed from a scenario seed).
inline uint64_t SplitMix64(uint64_t* x) {
  uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Seed of noise stream `stream` (a fixed small integer per noise source) of a
// scenario seed: independent generators per source, all from one seed.
inline uint64_t StreamSeed(uint64_t scenario_seed, uint64_t stream) {
  uint64_t x = scenario_seed ^ (0xD1B54A32D192ED03ull * (stream + 1));
  return SplitMix64(&x);
}

class Rng {
 public:
  Rng() : Rng(0) {}
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (uint64_t& w : s_) w = SplitMix64(&x);
  }

  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[0] + s_[3], 23) + s_[0];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  // Standard normal deviate (mean 0, variance 1).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  // Normal deviate truncated to [-limit, limit] (limit > 0) by rejection;
  // limit <= 0 means untruncated.
  double TruncatedNormal(double limit) {
    if (!(limit > 0)) return Normal();
    double z;
    do z = Normal();
    while (std::abs(z) > limit);
    return z;
  }

  // Feeds the whole state into an FNV-1a style hash.
  template <typename H>
  void HashInto(H& h) const {
    for (uint64_t w : s_) h.Add(w);
    h.Add(static_cast<uint64_t>(has_spare_));
    h.Add(spare_);
  }
  bool operator==(const Rng&) const = default;

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

// FNV-1a 64 over the bytes of the values added (doubles by bit pattern).
class StateHasher {
 public:
  void Add(uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h_ ^= (v >> (8 * i)) & 0xFF;
      h_ *= 0x100000001B3ull;
    }
  }
  void Add(int64_t v) { Add(static_cast<uint64_t>(v)); }
  void Add(double v) {
    uint64_t bits;
    static_assert(sizeof(bits) == sizeof(v));
    __builtin_memcpy(&bits, &v, sizeof(v));
    Add(bits);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xCBF29CE484222325ull;
};

}  // namespace omnimerge::sim
