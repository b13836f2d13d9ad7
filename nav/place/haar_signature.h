// Haar-wavelet image signatures of panoramas (Jacobs et al. 1995, as adapted
// to panoramas by Ho & Jarvis 2008 and used by Tungadi et al. 2010 (seed 000)
// and Lui & Jarvis 2012 (seed 001)).
//
// Pipeline (seed 001 section 4, seed 000 section IV.A):
//  1. The panorama (any size, grey or colour) is resized to 512 x 128 (area
//     interpolation) and converted to YIQ (NTSC matrix; Y in [0,1], I in
//     [-0.596,0.596], Q in [-0.523,0.523]).
//  2. Standard 2D Haar decomposition per channel: the full orthonormal 1D
//     transform of every row (all 9 levels), then of every column (all 7).
//     Coefficient (x, y) = column x, row y of the decomposed image; (0,0) is
//     the DC term.
//  3. The signature keeps the coefficients of the 56 x 14 box from the origin
//     (x < 56, y < 14). "Quantised and stored into a bit array (location of
//     coefficient is not required)" is read as: every box coefficient other
//     than DC is kept as its sign (bit = coefficient > 1e-6; 783 bits per
//     channel), plus the DC value per channel, stored as the channel mean
//     (= coefficient(0,0) / 256 for the orthonormal transform).
//  4. Rotation: the seeds store 36 signatures per image, the panorama shifted
//     by 10 degrees each time. Here the DATABASE keeps one signature per image
//     and the QUERY is shifted (36 signatures, same 2,052-per-57-images
//     comparisons as the seeds). Shift s means the query panorama circularly
//     shifted LEFT by round(s * 512 / 36) columns of the 512-wide image:
//     Q_s(x) = Q(x + d_s). A best shift s says Q(x) ~ T(x - d_s): the query
//     shows the target's content moved right by s * 10 degrees of azimuth.
//     With columns whose azimuth grows counter-clockwise, the query robot's
//     heading is the target's minus s * 10 degrees (RelativeHeadingRad).
//
// Speed: the column transform commutes with the row transform and with
// circular column shifts, so it is done once per image (only the 14 rows of
// the box are needed); each shift then needs only the first 56 row
// coefficients of 14 rows, taken from circular prefix sums (Haar coefficients
// are differences of block sums). ComputeSignatureDirect does it the long way
// (full 2D transform of the shifted image) and is the reference in tests.
//
// Input errors (empty, wrong byte count, unsupported channels, a constant or
// black panorama) come back as Status, never as NaN signatures.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "robot/status.h"

namespace cv {
class Mat;
}

namespace omnimerge::nav {

inline constexpr int kPanoramaWidth = 512;   // px, after resizing
inline constexpr int kPanoramaHeight = 128;  // px, after resizing
inline constexpr int kBoxWidth = 56;         // coefficients kept along x (columns)
inline constexpr int kBoxHeight = 14;        // coefficients kept along y (rows)
inline constexpr int kNumShifts = 36;        // 10 degree steps
inline constexpr int kNumBins = 6;           // bin(x,y) = min(max(x,y), 5), Eq. (2) of seed 001
inline constexpr int kChannels = 3;          // Y, I, Q

// Columns of the 512-wide panorama that shift s moves (s in [0, 36)).
int ShiftColumns(int shift);
// Relative heading (rad, in (-pi, pi]) of the query robot with respect to the
// target for a best shift s, for panoramas whose column azimuth grows
// counter-clockwise: -s * 10 degrees, wrapped.
double RelativeHeadingRad(int shift);

// Pixel order of raw colour bytes.
enum class PixelOrder { kRgb, kBgr };

// A panorama as raw bytes, so callers need not share OpenCV types.
struct PanoramaView {
  std::span<const uint8_t> pixels;  // row-major, width * height * channels bytes
  int width = 0;                    // px
  int height = 0;                   // px
  int channels = 0;                 // 1 (grey), 3 or 4 (colour; a 4th byte is ignored)
  PixelOrder order = PixelOrder::kRgb;
};

// Sign bits of one signature, as 96 lanes of 32 bits (48 64-bit words):
//  lanes 0-11: channel c, bin b (1..4) in lane 4c + b - 1 (3, 5, 7, 9 bits);
//  lanes 12-15: zero; lanes 16 + 24c .. 39 + 24c: channel c, bin 5 (759 bits,
//  row-major order of (y, x), skipping bins 0-4); lanes 88-95: zero.
// Every lane has one weight, so a score is a weighted sum of 96 popcounts.
inline constexpr int kSignatureLanes = 96;
inline constexpr int kSignatureWords = kSignatureLanes / 2;

struct HaarSignature {
  std::array<uint64_t, kSignatureWords> bits{};  // sign bits, layout above
  std::array<float, kChannels> dc{};             // channel means (Y, I, Q units)
  bool colour = true;  // false: a grey panorama (I and Q are zero and not scored)
  bool operator==(const HaarSignature&) const = default;
};

// The 36 shifted signatures of one query panorama; shifted[s] is shift s.
struct ShiftedSignatures {
  std::vector<HaarSignature> shifted;
};

// A panorama resized to 512 x 128 and converted to YIQ, column-transformed:
// what every shift of the box signature needs (see "Speed" above).
struct PreparedPanorama {
  // channel c, box row y (< 14), column x (< 512): column-transformed value.
  std::vector<double> column_coeffs;  // kChannels * kBoxHeight * kPanoramaWidth
  std::vector<float> yiq;             // kChannels planes of 512 x 128, row-major
  bool colour = true;
};

Result<PreparedPanorama> PreparePanorama(const PanoramaView& view);
// `image`: CV_8UC1, CV_8UC3 (BGR) or CV_8UC4 (BGRA), any size.
Result<PreparedPanorama> PreparePanorama(const cv::Mat& image);

// Box signature of `pano` circularly shifted by `shift` (0..35).
HaarSignature ComputeSignature(const PreparedPanorama& pano, int shift = 0);
// num_shifts = 36 for panoramas, 1 for perspective images (no rotation).
ShiftedSignatures ComputeShiftedSignatures(const PreparedPanorama& pano,
                                           int num_shifts = kNumShifts);
// Reference path: full 2D Haar transform of the shifted 512 x 128 image.
HaarSignature ComputeSignatureDirect(const PreparedPanorama& pano, int shift = 0);

// Convenience: prepare + the 36 (or num_shifts) signatures.
Result<ShiftedSignatures> ComputeShiftedSignatures(const PanoramaView& view,
                                                   int num_shifts = kNumShifts);
Result<ShiftedSignatures> ComputeShiftedSignatures(const cv::Mat& image,
                                                   int num_shifts = kNumShifts);

// In-place full orthonormal 1D Haar transform (standard decomposition) of
// `n` values spaced `stride` apart; n is a power of two.
void HaarTransform1d(double* v, int n, int stride, std::vector<double>& scratch);

// Where coefficient (x, y) of the box lives: lane and bit, and its bin.
struct BoxSlot {
  int lane = -1;  // -1 for DC
  int bit = 0;
  int bin = 0;
};
const BoxSlot& BoxSlotOf(int channel, int x, int y);
// Number of box coefficients in each bin (bin 0 = DC: 1).
inline constexpr std::array<int, kNumBins> kBinCounts = {1, 3, 5, 7, 9, 759};

// Sign of box coefficient (x, y) of channel c: +1 or -1 (0 for DC).
int SignatureSign(const HaarSignature& s, int channel, int x, int y);

// A signature of independent fair random signs, DC near mid-grey, drawn from
// `rng`: for benchmarks and tests of scoring (its cost and statistics do not
// depend on what an image shows). `colour` false gives a grey signature.
HaarSignature RandomSignature(std::mt19937_64& rng, bool colour = true);

}  // namespace omnimerge::nav
