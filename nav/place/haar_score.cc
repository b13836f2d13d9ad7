#include "nav/place/haar_score.h"

// GCC 12 warns inside its own AVX-512 reduction intrinsics (a known false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "robot/file_io.h"

namespace omnimerge::nav {
namespace {

constexpr const char* kWeightsMagic = "omnimerge-haar-weights";
constexpr int kWeightsVersion = 1;

__attribute__((target("popcnt"))) inline int Pc32(uint32_t x) { return __builtin_popcount(x); }
__attribute__((target("popcnt"))) inline int Pc64(uint64_t x) { return __builtin_popcountll(x); }

__attribute__((target("popcnt"))) double MismatchScalar(const uint64_t* q, const uint64_t* t,
                                                        const float* v, bool colour) {
  double sum = 0;
  const int small_words = colour ? 6 : 2;
  for (int w = 0; w < small_words; ++w) {
    const uint64_t x = q[w] ^ t[w];
    sum += v[2 * w] * Pc32(static_cast<uint32_t>(x)) + v[2 * w + 1] * Pc32(static_cast<uint32_t>(x >> 32));
  }
  const int channels = colour ? kChannels : 1;
  for (int c = 0; c < channels; ++c) {
    int n = 0;
    for (int w = 8 + 12 * c; w < 20 + 12 * c; ++w) n += Pc64(q[w] ^ t[w]);
    sum += static_cast<double>(v[16 + 24 * c]) * n;
  }
  return sum;
}

double DcTermOf(const HaarWeights& w, const float* qdc, const float* tdc, bool colour) {
  double s = 0;
  const int channels = colour ? kChannels : 1;
  for (int c = 0; c < channels; ++c) s -= w.w[c][0] * std::abs(double{qdc[c]} - double{tdc[c]});
  return s;
}

__attribute__((target("avx512f,avx512dq,avx512vpopcntdq"))) void BestShiftAvx512(
    const ShiftedSignatures& query, const TargetBlock& tb, const LaneScorer& ls,
    const HaarWeights& w, float* best_score, int* best_shift) {
  const int ns = static_cast<int>(query.shifted.size());
  __m512 vw[2][6];
  for (int m = 0; m < 2; ++m) {
    const float* v = ls.lane_weights(m == 1);
    for (int k = 0; k < 6; ++k) vw[m][k] = _mm512_load_ps(v + 16 * k);
  }
  const bool qcolour = query.shifted[0].colour;
  for (size_t i = 0; i < tb.count; ++i) {
    const uint64_t* t = tb.bits + i * kSignatureWords;
    const bool colour = qcolour && tb.colour[i] != 0;
    const __m512* wv = vw[colour ? 1 : 0];
    __m512i tz[6];
    for (int k = 0; k < 6; ++k) tz[k] = _mm512_loadu_si512(t + 8 * k);
    float best = std::numeric_limits<float>::infinity();
    int bs = 0;
    for (int s = 0; s < ns; ++s) {
      const uint64_t* q = query.shifted[s].bits.data();
      __m512 acc = _mm512_setzero_ps();
      for (int k = 0; k < 6; ++k) {
        const __m512i x = _mm512_xor_si512(_mm512_loadu_si512(q + 8 * k), tz[k]);
        acc = _mm512_fmadd_ps(_mm512_cvtepi32_ps(_mm512_popcnt_epi32(x)), wv[k], acc);
      }
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
      const float m = _mm512_reduce_add_ps(acc);
#pragma GCC diagnostic pop
      if (m < best) {
        best = m;
        bs = s;
      }
    }
    best_score[i] = static_cast<float>(ls.ConstantTerm(colour) +
                                       DcTermOf(w, query.shifted[0].dc.data(), tb.dc + i * kChannels,
                                                colour) +
                                       best);
    best_shift[i] = bs;
  }
}

void UnpackTarget(const TargetBlock& tb, size_t i, HaarSignature& out) {
  std::copy_n(tb.bits + i * kSignatureWords, kSignatureWords, out.bits.begin());
  std::copy_n(tb.dc + i * kChannels, kChannels, out.dc.begin());
  out.colour = tb.colour[i] != 0;
}

int BinOf(int x, int y) { return std::min(std::max(x, y), 5); }

}  // namespace

HaarWeights HaarWeights::Table1() {
  HaarWeights h;
  h.w[0] = {-30.9657, 0.6369, 0.9599, 0.7929, 0.6542, 0.08416};
  h.w[1] = {-9.1906, 0.4206, 0.8220, 0.4761, 0.5790, 0.0991};
  h.w[2] = {-144.8866, 0.8616, 1.2840, 0.8645, 1.0526, 0.1687};
  return h;
}

Status HaarWeights::Validate() const {
  for (int c = 0; c < kChannels; ++c) {
    for (int b = 0; b < kNumBins; ++b) {
      if (!std::isfinite(w[c][b])) {
        return InvalidArgument("Haar weight for channel " + std::to_string(c) + " bin " +
                               std::to_string(b) + " is not finite");
      }
    }
  }
  return Status::Ok();
}

Status SaveWeights(const std::string& path, const HaarWeights& w) {
  OM_RETURN_IF_ERROR(w.Validate());
  std::ostringstream os;
  os.precision(std::numeric_limits<double>::max_digits10);  // reads back to the same doubles
  os << kWeightsMagic << " " << kWeightsVersion << "\n";
  for (int c = 0; c < kChannels; ++c) {
    for (int b = 0; b < kNumBins; ++b) os << (b ? " " : "") << w.w[c][b];
    os << "\n";
  }
  return WriteFileAtomically(path, os.str());
}

Result<HaarWeights> LoadWeights(const std::string& path) {
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, ReadFileBytes(path));
  std::istringstream is(std::string(bytes.begin(), bytes.end()));
  std::string magic;
  int version = 0;
  if (!(is >> magic >> version) || magic != kWeightsMagic) {
    return DataLoss(path + ": not an omnimerge Haar weights file (expected '" +
                    std::string(kWeightsMagic) + " 1' on line 1)");
  }
  if (version != kWeightsVersion) {
    return DataLoss(path + ": Haar weights version " + std::to_string(version) +
                    " is not supported (this build reads version 1)");
  }
  HaarWeights w;
  for (int c = 0; c < kChannels; ++c) {
    for (int b = 0; b < kNumBins; ++b) {
      if (!(is >> w.w[c][b])) {
        return DataLoss(path + ": line " + std::to_string(c + 2) + " needs 6 numbers (bins 0-5)");
      }
    }
  }
  std::string extra;
  if (is >> extra) return DataLoss(path + ": unexpected text '" + extra + "' after 18 weights");
  OM_RETURN_IF_ERROR(w.Validate().WithContext(path));
  return w;
}

namespace {

// The straightforward reading of Eq. (1): one sign (+1/-1) per box coefficient.
struct Unpacked {
  std::array<std::array<int8_t, kBoxWidth * kBoxHeight>, kChannels> sign{};
  std::array<float, kChannels> dc{};
  bool colour = true;
};

Unpacked Unpack(const HaarSignature& s) {
  Unpacked u;
  for (int c = 0; c < kChannels; ++c)
    for (int y = 0; y < kBoxHeight; ++y)
      for (int x = 0; x < kBoxWidth; ++x) u.sign[c][y * kBoxWidth + x] = static_cast<int8_t>(SignatureSign(s, c, x, y));
  u.dc = s.dc;
  u.colour = s.colour;
  return u;
}

double ScoreUnpacked(const Unpacked& q, const Unpacked& t, const HaarWeights& w) {
  const bool colour = q.colour && t.colour;
  const int channels = colour ? kChannels : 1;
  double sum = 0;
  for (int c = 0; c < channels; ++c) {
    sum += w.w[c][0] * std::abs(double{q.dc[c]} - double{t.dc[c]});
    for (int y = 0; y < kBoxHeight; ++y) {
      for (int x = 0; x < kBoxWidth; ++x) {
        if (x == 0 && y == 0) continue;
        if (q.sign[c][y * kBoxWidth + x] == t.sign[c][y * kBoxWidth + x]) sum += w.w[c][BinOf(x, y)];
      }
    }
  }
  return -sum;
}

}  // namespace

double ScoreNaive(const HaarSignature& q, const HaarSignature& t, const HaarWeights& w) {
  return ScoreUnpacked(Unpack(q), Unpack(t), w);
}

std::array<double, kChannels * kNumBins> PairFeatures(const HaarSignature& q,
                                                      const HaarSignature& t) {
  std::array<double, kChannels * kNumBins> f{};
  const bool colour = q.colour && t.colour;
  const int channels = colour ? kChannels : 1;
  for (int c = 0; c < channels; ++c) {
    f[kNumBins * c] = std::abs(double{q.dc[c]} - double{t.dc[c]});
    for (int b = 1; b < 5; ++b) {
      const int lane = 4 * c + b - 1;
      const uint64_t x = (q.bits[lane / 2] ^ t.bits[lane / 2]) >> (32 * (lane % 2));
      f[kNumBins * c + b] = kBinCounts[b] - Pc32(static_cast<uint32_t>(x));
    }
    int mismatch = 0;
    for (int w = 8 + 12 * c; w < 20 + 12 * c; ++w) mismatch += Pc64(q.bits[w] ^ t.bits[w]);
    f[kNumBins * c + 5] = kBinCounts[5] - mismatch;
  }
  return f;
}

const char* ScorerName(ScorerKind k) {
  switch (k) {
    case ScorerKind::kAuto: return "auto";
    case ScorerKind::kNaive: return "naive";
    case ScorerKind::kPopcount: return "popcount";
    case ScorerKind::kAvx512: return "avx512";
  }
  return "?";
}

bool CpuHasAvx512Popcount() {
  static const bool has = __builtin_cpu_supports("avx512f") &&
                          __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("avx512vpopcntdq");
  return has;
}

ScorerKind ResolveScorer(ScorerKind k) {
  if (k == ScorerKind::kAvx512 && !CpuHasAvx512Popcount()) return ScorerKind::kPopcount;
  if (k != ScorerKind::kAuto) return k;
  return CpuHasAvx512Popcount() ? ScorerKind::kAvx512 : ScorerKind::kPopcount;
}

LaneScorer::LaneScorer(const HaarWeights& w) : w_(w) {
  for (int c = 0; c < kChannels; ++c) {
    for (int b = 1; b < kNumBins; ++b) {
      c_colour_ -= w.w[c][b] * kBinCounts[b];
      if (c == 0) c_grey_ -= w.w[c][b] * kBinCounts[b];
    }
    for (int b = 1; b < 5; ++b) {
      lane_colour_[4 * c + b - 1] = static_cast<float>(w.w[c][b]);
      if (c == 0) lane_grey_[b - 1] = static_cast<float>(w.w[c][b]);
    }
    for (int l = 16 + 24 * c; l < 40 + 24 * c; ++l) {
      lane_colour_[l] = static_cast<float>(w.w[c][5]);
      if (c == 0) lane_grey_[l] = static_cast<float>(w.w[c][5]);
    }
  }
}

double LaneScorer::MismatchTerm(const uint64_t* q, const uint64_t* t, bool colour) const {
  return MismatchScalar(q, t, lane_weights(colour), colour);
}

double LaneScorer::DcTerm(const HaarSignature& q, const HaarSignature& t, bool colour) const {
  return DcTermOf(w_, q.dc.data(), t.dc.data(), colour);
}

double LaneScorer::Score(const HaarSignature& q, const HaarSignature& t) const {
  const bool colour = q.colour && t.colour;
  return ConstantTerm(colour) + DcTerm(q, t, colour) +
         MismatchTerm(q.bits.data(), t.bits.data(), colour);
}

void ScoreBestShift(const ShiftedSignatures& query, const TargetBlock& tb, const HaarWeights& w,
                    ScorerKind kind, float* best_score, int* best_shift) {
  OM_CHECK(!query.shifted.empty());
  kind = ResolveScorer(kind);
  const LaneScorer ls(w);
  if (kind == ScorerKind::kAvx512) {
    BestShiftAvx512(query, tb, ls, w, best_score, best_shift);
    return;
  }
  const int ns = static_cast<int>(query.shifted.size());
  const bool qcolour = query.shifted[0].colour;
  HaarSignature target;
  Unpacked target_u;
  std::vector<Unpacked> query_u;
  if (kind == ScorerKind::kNaive) {
    for (const HaarSignature& s : query.shifted) query_u.push_back(Unpack(s));
  }
  for (size_t i = 0; i < tb.count; ++i) {
    const bool colour = qcolour && tb.colour[i] != 0;
    double best = std::numeric_limits<double>::infinity();
    int bs = 0;
    if (kind == ScorerKind::kNaive) {
      UnpackTarget(tb, i, target);
      target_u = Unpack(target);
    }
    for (int s = 0; s < ns; ++s) {
      const double m =
          kind == ScorerKind::kNaive
              ? ScoreUnpacked(query_u[s], target_u, w)
              : ls.MismatchTerm(query.shifted[s].bits.data(), tb.bits + i * kSignatureWords, colour);
      if (m < best) {
        best = m;
        bs = s;
      }
    }
    if (kind != ScorerKind::kNaive) {
      best += ls.ConstantTerm(colour) +
              DcTermOf(w, query.shifted[0].dc.data(), tb.dc + i * kChannels, colour);
    }
    best_score[i] = static_cast<float>(best);
    best_shift[i] = bs;
  }
}

Top60Signature ComputeTop60Signature(const PreparedPanorama& pano, int shift) {
  OM_CHECK(shift >= 0 && shift < kNumShifts);
  const int n = kPanoramaWidth * kPanoramaHeight;
  const int d = ShiftColumns(shift);
  Top60Signature sig;
  sig.colour = pano.colour;
  std::vector<double> plane(n), scratch;
  std::vector<int> idx(n - 1);
  for (int c = 0; c < kChannels; ++c) {
    for (int y = 0; y < kPanoramaHeight; ++y) {
      for (int x = 0; x < kPanoramaWidth; ++x) {
        plane[y * kPanoramaWidth + x] =
            pano.yiq[static_cast<size_t>(c) * n + y * kPanoramaWidth + (x + d) % kPanoramaWidth];
      }
    }
    for (int y = 0; y < kPanoramaHeight; ++y) HaarTransform1d(&plane[y * kPanoramaWidth], kPanoramaWidth, 1, scratch);
    for (int x = 0; x < kPanoramaWidth; ++x) HaarTransform1d(&plane[x], kPanoramaHeight, kPanoramaWidth, scratch);
    sig.dc[c] = static_cast<float>(plane[0] / std::sqrt(double{n}));
    for (int i = 1; i < n; ++i) idx[i - 1] = i;
    // Ties broken by position so the choice is deterministic.
    std::nth_element(idx.begin(), idx.begin() + kTopCoefficients, idx.end(), [&](int a, int b) {
      const double ma = std::abs(plane[a]), mb = std::abs(plane[b]);
      return ma != mb ? ma > mb : a < b;
    });
    for (int k = 0; k < kTopCoefficients; ++k) {
      const int i = idx[k];
      sig.keys[c][k] = i * 2 + (plane[i] > 0 ? 1 : 0);
    }
    std::sort(sig.keys[c].begin(), sig.keys[c].end());
  }
  return sig;
}

double ScoreTop60(const Top60Signature& q, const Top60Signature& t, const HaarWeights& w) {
  const bool colour = q.colour && t.colour;
  const int channels = colour ? kChannels : 1;
  double sum = 0;
  for (int c = 0; c < channels; ++c) {
    sum += w.w[c][0] * std::abs(double{q.dc[c]} - double{t.dc[c]});
    const auto& a = q.keys[c];
    const auto& b = t.keys[c];
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
      if (a[i] < b[j]) {
        ++i;
      } else if (b[j] < a[i]) {
        ++j;
      } else {
        const int pos = a[i] / 2;
        sum += w.w[c][BinOf(pos % kPanoramaWidth, pos / kPanoramaWidth)];
        ++i;
        ++j;
      }
    }
  }
  return -sum;
}

}  // namespace omnimerge::nav
