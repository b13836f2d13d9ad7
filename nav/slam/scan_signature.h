// Laser place signatures: which earlier scan was taken near this one, when
// the map's own estimate is too far off to say (a loop after hundreds of
// metres of drift). Used by the pose graph's place search (pose_graph.h);
// PSM validates every candidate.
//
// A signature is the scan's range profile on a coarse bearing grid
// (`bin_rad`, 5 degrees), each bin the median of the valid ranges in it, in
// the polar frame of the scan's origin S. Two signatures are compared over
// bearing shifts of up to `max_shift_rad` (a revisit with another heading):
// the distance is the mean over bins valid in both of min(|r_a - r_b|,
// `clamp_m`), and the shift with the smallest distance gives the heading of b
// in a's frame. Bins valid in only one count as `clamp_m` (what one sees and
// the other does not is a difference too), and a shift where fewer than
// `min_common` of the bins are valid in both is not compared.
// Read as a 1-D analogue of seed 000's column-shifted image signatures; the
// range profile is not rotation invariant over more than the shift window,
// which is what a 180-degree laser can match anyway.
#pragma once

#include <vector>

#include "nav/scan/polar_scan.h"

namespace omnimerge::nav {

struct ScanSignatureOptions {
  double bin_rad = 0.0872664626;     // rad (5 degrees)
  double max_shift_rad = 0.5235988;  // rad (30 degrees), largest heading difference compared
  double clamp_m = 1.0;              // m, largest per-bin difference
  double min_common = 0.3;           // fraction of bins valid in both

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("bin", bin_rad, "rad");
    v("max_shift", max_shift_rad, "rad");
    v("clamp", clamp_m, "m");
    v("min_common", min_common, "fraction");
  }
};

struct ScanSignature {
  double angle_min = 0;       // rad, bearing of bin 0 in S
  double bin_rad = 0;         // rad per bin
  bool full_circle = false;   // the bins wrap around
  std::vector<float> range;   // m per bin, 0 = no valid reading
};

struct SignatureMatch {
  double distance_m = 0;  // m, mean clamped difference at the best shift (+inf: not comparable)
  double theta_rad = 0;   // rad, heading of b's origin in a's origin frame at that shift
};

ScanSignature MakeScanSignature(const PolarScan& scan, const ScanSignatureOptions& options = {});

// Best shift of b against a; +inf distance when the grids differ or no shift
// has enough common bins.
SignatureMatch CompareSignatures(const ScanSignature& a, const ScanSignature& b,
                                 const ScanSignatureOptions& options = {});

}  // namespace omnimerge::nav
