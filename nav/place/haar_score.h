// The image query metric of Jacobs et al. 1995, Eq. (1) of Lui & Jarvis 2012
// (seed 001), with the Table 1 weights.
//
// Eq. (1) of seed 001, read with the Table 1 weights used as printed (they
// come from a logit model, so the bin-0 weights are negative and the others
// positive):
//   score(Q, T) = - sum_c ( w_c0 |Q_c[0,0] - T_c[0,0]|
//                           + sum_{(x,y) in box, (x,y) != (0,0)} w_c,bin(x,y) [sgn Q_c = sgn T_c] )
//   bin(x, y) = min(max(x, y), 5)                                       (Eq. (2))
// Q_c[0,0] is the channel mean (haar_signature.h). Smaller is better.
// Unrelated places score about -160 to -190 and good matches below -200,
// which is where the seeds put their thresholds (TR = -200; -190 in the
// synthetic test of section 4.2.3).
// When either signature is grey, only channel Y is scored (so grey scores sit
// on a different scale: about a quarter of the colour ones).
//
// Two scorers of the box signature give the same numbers:
//  - ScoreNaive: the equation term by term, coefficient by coefficient.
//  - LaneScorer: 96 popcounts of XORed sign lanes, each lane with one weight
//    (AVX-512 VPOPCNTDQ when the CPU has it, else scalar popcount).
// bench place measures one against the other.
//
// The original top-60 variant of Jacobs et al. 1995 is kept as an option
// (Top60Signature): each channel keeps the 60 largest-magnitude non-DC
// coefficients of the full 512 x 128 transform as (position, sign); the score
// is the same formula with the sum over the query's 60 coefficients,
// counting those the target also keeps with the same sign. Its scores are
// on a smaller scale (at most 60 terms per channel), so TR does not carry over.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "nav/place/haar_signature.h"
#include "robot/status.h"

namespace omnimerge::nav {

// Weights w[c][bin] of Eq. (1); c = Y, I, Q; bin 0 weighs |DC difference|.
struct HaarWeights {
  std::array<std::array<double, kNumBins>, kChannels> w{};

  // Table 1 of Lui & Jarvis 2012.
  static HaarWeights Table1();
  Status Validate() const;  // all finite
  bool operator==(const HaarWeights&) const = default;
};

// Text file: "omnimerge-haar-weights 1" then three lines (Y, I, Q) of six
// numbers (bins 0..5). Written atomically; checked on load.
Status SaveWeights(const std::string& path, const HaarWeights& w);
Result<HaarWeights> LoadWeights(const std::string& path);

// Eq. (1), term by term.
double ScoreNaive(const HaarSignature& q, const HaarSignature& t, const HaarWeights& w);

// Per-pair features of the logit model (seed 001 Eq. (10)): for channel c,
// f[6c + 0] = |Q_c[0,0] - T_c[0,0]| and f[6c + b] = number of box
// coefficients of bin b whose signs agree, so score = -sum_k w_k f_k.
// Channels I and Q are zero when either signature is grey.
std::array<double, kChannels * kNumBins> PairFeatures(const HaarSignature& q,
                                                      const HaarSignature& t);

enum class ScorerKind { kAuto, kNaive, kPopcount, kAvx512 };
const char* ScorerName(ScorerKind k);
// True when this CPU runs the AVX-512 VPOPCNTDQ kernel.
bool CpuHasAvx512Popcount();
// kAuto resolved for this CPU.
ScorerKind ResolveScorer(ScorerKind k);

// Eq. (1) rewritten as score = C - sum_c w_c0 |dDC_c| + sum_lanes v_l popcount(Q_l xor T_l)
// with C = -sum_c sum_b w_cb n_b (all signs agreeing) and v_l the weight of
// the lane's bin: mismatches add back what agreement would have taken off.
class LaneScorer {
 public:
  explicit LaneScorer(const HaarWeights& w);
  double Score(const HaarSignature& q, const HaarSignature& t) const;
  // Sum over lanes of v_l popcount(q_l xor t_l) for colour (all channels) or
  // grey (Y only) weights; the part that depends on the shift.
  double MismatchTerm(const uint64_t* q, const uint64_t* t, bool colour) const;
  double ConstantTerm(bool colour) const { return colour ? c_colour_ : c_grey_; }
  double DcTerm(const HaarSignature& q, const HaarSignature& t, bool colour) const;
  const float* lane_weights(bool colour) const {
    return colour ? lane_colour_.data() : lane_grey_.data();
  }

 private:
  HaarWeights w_;
  alignas(64) std::array<float, kSignatureLanes> lane_colour_{};
  alignas(64) std::array<float, kSignatureLanes> lane_grey_{};
  double c_colour_ = 0, c_grey_ = 0;
};

// For every target t: min over the query shifts of score(Q_s, T_t) and its
// shift. `targets` holds `count` signatures' bits (kSignatureWords each), dc and
// colour flags side by side. kNaive uses ScoreNaive (baseline).
struct TargetBlock {
  const uint64_t* bits = nullptr;      // count * kSignatureWords
  const float* dc = nullptr;           // count * kChannels
  const uint8_t* colour = nullptr;     // count
  size_t count = 0;
};
void ScoreBestShift(const ShiftedSignatures& query, const TargetBlock& targets,
                    const HaarWeights& w, ScorerKind kind, float* best_score, int* best_shift);

// ---- Jacobs et al. 1995 top-60 variant ----
inline constexpr int kTopCoefficients = 60;
struct Top60Signature {
  // Per channel: sorted keys (y * 512 + x) * 2 + (sign > 0) of the 60 largest
  // |coefficient| of the full transform, DC excluded.
  std::array<std::array<int32_t, kTopCoefficients>, kChannels> keys{};
  std::array<float, kChannels> dc{};
  bool colour = true;
};
Top60Signature ComputeTop60Signature(const PreparedPanorama& pano, int shift = 0);
// Bin of a full-transform position: min(max(x, y), 5).
double ScoreTop60(const Top60Signature& q, const Top60Signature& t, const HaarWeights& w);

}  // namespace omnimerge::nav
