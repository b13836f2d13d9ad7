#include "nav/slam/scan_signature.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace omnimerge::nav {

Status ScanSignatureOptions::Validate() const {
  if (!(bin_rad > 0.001 && bin_rad < std::numbers::pi) || !(max_shift_rad >= 0) ||
      !(max_shift_rad <= std::numbers::pi) || !(clamp_m > 0) || !(min_common > 0 && min_common <= 1)) {
    return InvalidArgument("scan signature: need 0.001 < bin < pi rad, 0 <= max_shift <= pi, clamp > 0, "
                           "0 < min_common <= 1");
  }
  return Status::Ok();
}

ScanSignature MakeScanSignature(const PolarScan& scan, const ScanSignatureOptions& o) {
  ScanSignature s;
  s.bin_rad = o.bin_rad;
  s.angle_min = scan.angle_min;
  s.full_circle = scan.full_circle;
  const double span = scan.size() * scan.angle_increment;
  const int bins = std::max(1, static_cast<int>(std::lround(span / o.bin_rad)));
  s.range.assign(bins, 0.0f);
  std::vector<std::vector<float>> in(bins);
  for (int i = 0; i < scan.size(); ++i) {
    if (!scan.Valid(i)) continue;
    const int b = std::min(bins - 1, static_cast<int>((i + 0.5) * scan.angle_increment / o.bin_rad));
    in[b].push_back(scan.range[i]);
  }
  // A bin needs a third of its beams (and at least one): one stray return is not a surface.
  const double min_beams = std::max(1.0, o.bin_rad / scan.angle_increment / 3);
  for (int b = 0; b < bins; ++b) {
    if (in[b].size() < min_beams) continue;
    auto mid = in[b].begin() + in[b].size() / 2;
    std::nth_element(in[b].begin(), mid, in[b].end());
    s.range[b] = *mid;
  }
  return s;
}

SignatureMatch CompareSignatures(const ScanSignature& a, const ScanSignature& b,
                                 const ScanSignatureOptions& o) {
  SignatureMatch best{std::numeric_limits<double>::infinity(), 0};
  const int n = static_cast<int>(a.range.size());
  if (n == 0 || b.range.size() != a.range.size() || std::abs(a.bin_rad - b.bin_rad) > 1e-9 ||
      std::abs(a.angle_min - b.angle_min) > 1e-6 || a.full_circle != b.full_circle) {
    return best;
  }
  const int max_shift = static_cast<int>(std::floor(o.max_shift_rad / a.bin_rad + 1e-9));
  for (int k = -max_shift; k <= max_shift; ++k) {
    // Bin i of b looks along bearing i * bin + theta in a: b's bin i is a's bin i + k.
    double sum = 0;
    int both = 0, either = 0;
    for (int i = 0; i < n; ++i) {
      int j = i + k;
      if (a.full_circle) {
        j = (j % n + n) % n;
      } else if (j < 0 || j >= n) {
        continue;
      }
      const float ra = a.range[j], rb = b.range[i];
      if (ra > 0 && rb > 0) {
        sum += std::min<double>(std::abs(ra - rb), o.clamp_m);
        ++both;
        ++either;
      } else if (ra > 0 || rb > 0) {
        sum += o.clamp_m;
        ++either;
      }
    }
    if (either == 0 || both < o.min_common * n) continue;
    const double d = sum / either;
    if (d < best.distance_m) best = {d, k * a.bin_rad};
  }
  return best;
}

}  // namespace omnimerge::nav
