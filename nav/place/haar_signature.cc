#include "nav/place/haar_signature.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace omnimerge::nav {
namespace {

constexpr double kSignEps = 1e-6;  // |coefficient| below this counts as zero (bit 0)
constexpr double kMinYRange = 0.5 / 255.0;  // Y range below this: constant panorama

struct SlotTable {
  std::array<std::array<std::array<BoxSlot, kBoxWidth>, kBoxHeight>, kChannels> slot;
  SlotTable() {
    for (int c = 0; c < kChannels; ++c) {
      std::array<int, kNumBins> next{};
      for (int y = 0; y < kBoxHeight; ++y) {
        for (int x = 0; x < kBoxWidth; ++x) {
          BoxSlot s;
          s.bin = std::min(std::max(x, y), 5);
          const int k = next[s.bin]++;
          if (s.bin == 0) {
            s.lane = -1;
          } else if (s.bin < 5) {
            s.lane = 4 * c + s.bin - 1;
            s.bit = k;
          } else {
            s.lane = 16 + 24 * c + k / 32;
            s.bit = k % 32;
          }
          slot[c][y][x] = s;
        }
      }
    }
  }
};

const SlotTable& Slots() {
  static const SlotTable table;
  return table;
}

void SetBit(HaarSignature& s, int lane, int bit) {
  s.bits[lane / 2] |= uint64_t{1} << (32 * (lane % 2) + bit);
}

// Coefficient k of the full orthonormal Haar transform of a length-n signal
// with prefix sums `p` (p[0] = 0, p[i] = sum of the first i values; circular
// shift `d` uses a prefix over the doubled signal).
double CoefficientFromPrefix(const double* p, int n, int k, int d) {
  if (k == 0) return (p[d + n] - p[d]) / std::sqrt(static_cast<double>(n));
  const int h = 1 << (31 - __builtin_clz(static_cast<unsigned>(k)));
  const int len = n / h;
  const int a = d + (k - h) * len;
  const double first = p[a + len / 2] - p[a];
  const double second = p[a + len] - p[a + len / 2];
  return (first - second) / std::sqrt(static_cast<double>(len));
}

Result<PreparedPanorama> PrepareFromFloatRgb(const cv::Mat& rgb, bool colour) {
  PreparedPanorama out;
  out.colour = colour;
  const int n = kPanoramaWidth * kPanoramaHeight;
  out.yiq.assign(static_cast<size_t>(kChannels) * n, 0.f);
  float ymin = 1e9f, ymax = -1e9f;
  double imax = 0, qmax = 0;
  for (int y = 0; y < kPanoramaHeight; ++y) {
    const cv::Vec3f* row = rgb.ptr<cv::Vec3f>(y);
    for (int x = 0; x < kPanoramaWidth; ++x) {
      const float r = row[x][0], g = row[x][1], b = row[x][2];
      const int i = y * kPanoramaWidth + x;
      const float Y = 0.299f * r + 0.587f * g + 0.114f * b;
      const float I = 0.596f * r - 0.274f * g - 0.322f * b;
      const float Q = 0.211f * r - 0.523f * g + 0.312f * b;
      out.yiq[i] = Y;
      out.yiq[n + i] = I;
      out.yiq[2 * n + i] = Q;
      ymin = std::min(ymin, Y);
      ymax = std::max(ymax, Y);
      imax = std::max(imax, std::abs(static_cast<double>(I)));
      qmax = std::max(qmax, std::abs(static_cast<double>(Q)));
    }
  }
  if (!(ymax - ymin >= kMinYRange)) {
    return InvalidArgument("panorama is " + std::string(ymax < kMinYRange ? "black" : "constant") +
                           " (luminance range " + std::to_string(ymax - ymin) +
                           "): no Haar signature can describe it");
  }
  // A colour image whose chrominance is zero everywhere is grey.
  if (colour && imax < 1e-4 && qmax < 1e-4) out.colour = false;
  if (!out.colour) {
    std::fill(out.yiq.begin() + n, out.yiq.end(), 0.f);
  }
  // Column transform of every column; keep the first 14 rows.
  out.column_coeffs.assign(static_cast<size_t>(kChannels) * kBoxHeight * kPanoramaWidth, 0.0);
  std::vector<double> col(kPanoramaHeight + 1);
  for (int c = 0; c < kChannels; ++c) {
    const float* plane = out.yiq.data() + static_cast<size_t>(c) * n;
    for (int x = 0; x < kPanoramaWidth; ++x) {
      col[0] = 0;
      for (int y = 0; y < kPanoramaHeight; ++y) col[y + 1] = col[y] + plane[y * kPanoramaWidth + x];
      for (int k = 0; k < kBoxHeight; ++k) {
        out.column_coeffs[(static_cast<size_t>(c) * kBoxHeight + k) * kPanoramaWidth + x] =
            CoefficientFromPrefix(col.data(), kPanoramaHeight, k, 0);
      }
    }
  }
  return out;
}

// Fills `sig` from the box coefficients coeff[c][y][x].
template <class Coeff>
HaarSignature PackSignature(const Coeff& coeff, bool colour) {
  HaarSignature sig;
  sig.colour = colour;
  const SlotTable& t = Slots();
  for (int c = 0; c < kChannels; ++c) {
    for (int y = 0; y < kBoxHeight; ++y) {
      for (int x = 0; x < kBoxWidth; ++x) {
        const double v = coeff(c, x, y);
        const BoxSlot& s = t.slot[c][y][x];
        if (s.lane < 0) {
          sig.dc[c] = static_cast<float>(v / std::sqrt(double{kPanoramaWidth} * kPanoramaHeight));
        } else if (v > kSignEps && (colour || c == 0)) {
          SetBit(sig, s.lane, s.bit);
        }
      }
    }
  }
  return sig;
}

}  // namespace

int ShiftColumns(int shift) {
  return static_cast<int>(std::lround(static_cast<double>(shift) * kPanoramaWidth / kNumShifts)) %
         kPanoramaWidth;
}

double RelativeHeadingRad(int shift) {
  double a = -static_cast<double>(shift) * 2.0 * std::numbers::pi / kNumShifts;
  while (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  while (a > std::numbers::pi) a -= 2.0 * std::numbers::pi;
  return a;
}

const BoxSlot& BoxSlotOf(int channel, int x, int y) {
  OM_CHECK(channel >= 0 && channel < kChannels && x >= 0 && x < kBoxWidth && y >= 0 &&
           y < kBoxHeight);
  return Slots().slot[channel][y][x];
}

int SignatureSign(const HaarSignature& s, int channel, int x, int y) {
  const BoxSlot& b = BoxSlotOf(channel, x, y);
  if (b.lane < 0) return 0;
  const uint64_t w = s.bits[b.lane / 2] >> (32 * (b.lane % 2) + b.bit);
  return (w & 1) ? 1 : -1;
}

void HaarTransform1d(double* v, int n, int stride, std::vector<double>& scratch) {
  scratch.resize(n);
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
  for (int h = n; h > 1; h /= 2) {
    const int half = h / 2;
    for (int i = 0; i < half; ++i) {
      const double a = v[(2 * i) * stride], b = v[(2 * i + 1) * stride];
      scratch[i] = (a + b) * inv_sqrt2;
      scratch[half + i] = (a - b) * inv_sqrt2;
    }
    for (int i = 0; i < h; ++i) v[i * stride] = scratch[i];
  }
}

Result<PreparedPanorama> PreparePanorama(const cv::Mat& image) {
  if (image.empty()) return InvalidArgument("panorama image is empty");
  if (image.depth() != CV_8U) {
    return InvalidArgument("panorama image must have 8-bit channels (got OpenCV depth " +
                           std::to_string(image.depth()) + ")");
  }
  const int ch = image.channels();
  if (ch != 1 && ch != 3 && ch != 4) {
    return InvalidArgument("panorama image has " + std::to_string(ch) +
                           " channels; 1, 3 (BGR) or 4 (BGRA) supported");
  }
  cv::Mat rgb;
  if (ch == 1) cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB);
  else if (ch == 3) cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  else cv::cvtColor(image, rgb, cv::COLOR_BGRA2RGB);
  cv::Mat f, resized;
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  cv::resize(f, resized, cv::Size(kPanoramaWidth, kPanoramaHeight), 0, 0, cv::INTER_AREA);
  return PrepareFromFloatRgb(resized, ch != 1);
}

Result<PreparedPanorama> PreparePanorama(const PanoramaView& view) {
  if (view.width <= 0 || view.height <= 0) {
    return InvalidArgument("panorama size " + std::to_string(view.width) + " x " +
                           std::to_string(view.height) + " px is empty");
  }
  if (view.channels != 1 && view.channels != 3 && view.channels != 4) {
    return InvalidArgument("panorama has " + std::to_string(view.channels) +
                           " channels; 1, 3 or 4 supported");
  }
  const size_t expected = static_cast<size_t>(view.width) * view.height * view.channels;
  if (view.pixels.size() != expected) {
    return InvalidArgument("panorama of " + std::to_string(view.width) + " x " +
                           std::to_string(view.height) + " x " + std::to_string(view.channels) +
                           " needs " + std::to_string(expected) + " bytes, got " +
                           std::to_string(view.pixels.size()));
  }
  const int type = view.channels == 1 ? CV_8UC1 : (view.channels == 3 ? CV_8UC3 : CV_8UC4);
  const cv::Mat wrapped(view.height, view.width, type, const_cast<uint8_t*>(view.pixels.data()));
  if (view.channels == 1 || view.order == PixelOrder::kBgr) return PreparePanorama(wrapped);
  cv::Mat bgr;
  cv::cvtColor(wrapped, bgr, view.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGRA);
  return PreparePanorama(bgr);
}

namespace {

// Circular prefix sums of the 14 column-transformed rows of every channel:
// prefix[(c * 14 + y) * 1025 + i] = sum of the first i values of the doubled row.
std::vector<double> RowPrefixes(const PreparedPanorama& pano) {
  OM_CHECK(pano.column_coeffs.size() ==
           static_cast<size_t>(kChannels) * kBoxHeight * kPanoramaWidth);
  constexpr int kLen = 2 * kPanoramaWidth + 1;
  std::vector<double> prefix(static_cast<size_t>(kChannels) * kBoxHeight * kLen);
  for (int r = 0; r < kChannels * kBoxHeight; ++r) {
    const double* row = pano.column_coeffs.data() + static_cast<size_t>(r) * kPanoramaWidth;
    double* p = prefix.data() + static_cast<size_t>(r) * kLen;
    p[0] = 0;
    for (int i = 0; i < 2 * kPanoramaWidth; ++i) p[i + 1] = p[i] + row[i % kPanoramaWidth];
  }
  return prefix;
}

HaarSignature SignatureFromPrefixes(const std::vector<double>& prefix, bool colour, int shift) {
  constexpr int kLen = 2 * kPanoramaWidth + 1;
  const int d = ShiftColumns(shift);
  return PackSignature(
      [&](int c, int x, int y) {
        return CoefficientFromPrefix(prefix.data() + static_cast<size_t>(c * kBoxHeight + y) * kLen,
                                     kPanoramaWidth, x, d);
      },
      colour);
}

}  // namespace

HaarSignature ComputeSignature(const PreparedPanorama& pano, int shift) {
  OM_CHECK(shift >= 0 && shift < kNumShifts);
  return SignatureFromPrefixes(RowPrefixes(pano), pano.colour, shift);
}

ShiftedSignatures ComputeShiftedSignatures(const PreparedPanorama& pano, int num_shifts) {
  OM_CHECK(num_shifts >= 1 && num_shifts <= kNumShifts);
  const std::vector<double> prefix = RowPrefixes(pano);
  ShiftedSignatures out;
  out.shifted.reserve(num_shifts);
  for (int s = 0; s < num_shifts; ++s) out.shifted.push_back(SignatureFromPrefixes(prefix, pano.colour, s));
  return out;
}

HaarSignature ComputeSignatureDirect(const PreparedPanorama& pano, int shift) {
  OM_CHECK(shift >= 0 && shift < kNumShifts);
  const int n = kPanoramaWidth * kPanoramaHeight;
  const int d = ShiftColumns(shift);
  std::vector<double> img(static_cast<size_t>(kChannels) * n);
  for (int c = 0; c < kChannels; ++c) {
    for (int y = 0; y < kPanoramaHeight; ++y) {
      for (int x = 0; x < kPanoramaWidth; ++x) {
        img[static_cast<size_t>(c) * n + y * kPanoramaWidth + x] =
            pano.yiq[static_cast<size_t>(c) * n + y * kPanoramaWidth + (x + d) % kPanoramaWidth];
      }
    }
  }
  std::vector<double> scratch;
  for (int c = 0; c < kChannels; ++c) {
    double* plane = img.data() + static_cast<size_t>(c) * n;
    for (int y = 0; y < kPanoramaHeight; ++y) {
      HaarTransform1d(plane + y * kPanoramaWidth, kPanoramaWidth, 1, scratch);
    }
    for (int x = 0; x < kPanoramaWidth; ++x) {
      HaarTransform1d(plane + x, kPanoramaHeight, kPanoramaWidth, scratch);
    }
  }
  return PackSignature(
      [&](int c, int x, int y) { return img[static_cast<size_t>(c) * n + y * kPanoramaWidth + x]; },
      pano.colour);
}

Result<ShiftedSignatures> ComputeShiftedSignatures(const PanoramaView& view, int num_shifts) {
  if (num_shifts < 1 || num_shifts > kNumShifts) {
    return InvalidArgument("num_shifts must be in [1, 36], got " + std::to_string(num_shifts));
  }
  OM_ASSIGN_OR_RETURN(PreparedPanorama p, PreparePanorama(view));
  return ComputeShiftedSignatures(p, num_shifts);
}

Result<ShiftedSignatures> ComputeShiftedSignatures(const cv::Mat& image, int num_shifts) {
  if (num_shifts < 1 || num_shifts > kNumShifts) {
    return InvalidArgument("num_shifts must be in [1, 36], got " + std::to_string(num_shifts));
  }
  OM_ASSIGN_OR_RETURN(PreparedPanorama p, PreparePanorama(image));
  return ComputeShiftedSignatures(p, num_shifts);
}

HaarSignature RandomSignature(std::mt19937_64& rng, bool colour) {
  HaarSignature s;
  s.colour = colour;
  for (int c = 0; c < (colour ? kChannels : 1); ++c) {
    for (int y = 0; y < kBoxHeight; ++y) {
      for (int x = 0; x < kBoxWidth; ++x) {
        const BoxSlot& b = BoxSlotOf(c, x, y);
        if (b.lane >= 0 && (rng() & 1)) s.bits[b.lane / 2] |= uint64_t{1} << (32 * (b.lane % 2) + b.bit);
      }
    }
  }
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  s.dc = {0.5f + u(rng), u(rng), u(rng)};
  return s;
}

}  // namespace omnimerge::nav
