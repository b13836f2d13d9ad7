// Scans prepared for Polar Scan Matching (Diosi & Kleeman 2005, 2007).
//
// A PolarScan is a range image on a uniform bearing grid about one origin S
// (a laser, or the base centre for a combined 360-degree scan), after the
// preprocessing PSM needs: range gating, a median filter against isolated
// outliers, and segmentation at depth discontinuities (points of short segments
// are dropped: they are usually mixed pixels or clutter).
//
// Front and rear URG-04LX scans become one 360-degree scan about the base
// origin with CombineScans(): each laser's points are projected into the base
// polar frame and resampled on the combined bearing grid (interpolated inside
// segments, nearest surface kept), which is the same projection PSM uses.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "robot/measurements.h"
#include "robot/options.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct ScanPrepOptions {
  double min_range_m = 0.05;        // m; closer readings are dropped
  double max_range_m = 30.0;        // m; farther readings are dropped (range gating)
  int median_window = 5;            // beams (odd; 1 = no median filter)
  double segment_jump_m = 0.15;     // m; range jump that starts a new segment ...
  double segment_jump_rel = 0.05;   // ... plus this fraction of the range (far points are sparser)
  int min_segment_points = 3;       // points; shorter segments are dropped

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("min_range", min_range_m, "m");
    v("max_range", max_range_m, "m");
    v("median_window", median_window, "beams, odd");
    v("segment_jump", segment_jump_m, "m");
    v("segment_jump_rel", segment_jump_rel, "fraction of range");
    v("min_segment_points", min_segment_points, "points");
  }
};

struct PolarScan {
  Pose2 X_BS;                 // polar origin S in base frame B
  double angle_min = 0;       // rad, bearing of bin 0 in S
  double angle_increment = 0; // rad per bin (> 0)
  bool full_circle = false;   // bins cover 2 pi and wrap around
  bool single_viewpoint = true;  // every reading is a ray from S (false: combined from lasers elsewhere)
  std::vector<float> range;   // m per bin; 0 = no valid reading
  std::vector<int32_t> segment;  // segment id per bin, -1 = no valid reading
  std::vector<float> cos_b, sin_b;  // cos/sin of each bin's bearing
  int valid = 0;              // bins with a valid reading

  int size() const { return static_cast<int>(range.size()); }
  bool Valid(int i) const { return segment[i] >= 0; }
  double Bearing(int i) const { return angle_min + i * angle_increment; }
  // Valid points in S as x, y (m).
  std::vector<Point2> Points() const;
};

// How the base moved while a scan was taken, for a scan to be used in a base
// frame B other than the one at its stamp (the base at its first beam, B0),
// and for a laser that sweeps (LaserScan::time_increment > 0: beam i taken
// at stamp + i * time_increment) to have each beam put where it was taken.
// The base is read as moving forward and turning with a speed and a turn rate
// that change at constant rates over the sweep (a URG-04LX sweeps 240 degrees
// in 67 ms; a base ramping its turn rate at 3.5 rad/s^2 changes it by 0.23
// rad/s meanwhile); with both rates of change 0, on an arc.
struct ScanMotion {
  Pose2 X_BB0;                    // the base at the scan's stamp in the frame B the scan is wanted in
  double speed_mps = 0;           // m/s, the base's forward speed at the stamp
  double turn_radps = 0;          // rad/s, its turn rate at the stamp (counter-clockwise)
  double accel_mps2 = 0;          // m/s^2, the speed's rate of change over the sweep
  double turn_accel_radps2 = 0;   // rad/s^2, the turn rate's

  // The base at t_s after the stamp, in B.
  Pose2 X_BBt(double t_s) const;
  bool Finite() const;
};

// Preprocesses one laser scan (polar origin = the laser: X_BS = X_BB0 X_BL).
// With a sweeping scan (time_increment > 0) and a moving base, every beam's
// point is moved from where the base was at its time to where it was at the
// stamp, and the points are resampled on the scan's own bearing grid (joined
// within segments, nearest surface kept, as ProjectScan); the segments are
// found again after. A scan that did not sweep, or a base that stood still,
// is used as it came.
// Errors: no beams, a non-positive or non-finite increment, a negative or
// non-finite time_increment or a sweep over 1 s, more than 100000 beams, a
// non-finite motion.
Result<PolarScan> PrepareScan(const LaserScan& scan, const ScanPrepOptions& options = {},
                              const ScanMotion& motion = {});

// One 360-degree scan about the base origin from two (or more) lasers, each
// placed by its X_BL (and its motion, one per scan or none). `bins` = 0 gives
// one bin per input beam in total (682 + 682 = 1364 for two URG-04LX). Errors
// as PrepareScan.
Result<PolarScan> CombineScans(const std::vector<const LaserScan*>& scans,
                               const ScanPrepOptions& options = {}, int bins = 0,
                               const std::vector<ScanMotion>& motions = {});

// Projection of `src` into the polar grid of `dst` (same bin layout, X_BS
// ignored): `X_DS` places src's origin in dst's origin frame. Consecutive points
// of one src segment are joined and the joining line is sampled at every dst
// bearing it spans (nearest surface kept, surfaces seen from behind skipped).
// `out_range` gets 0 where nothing projects; `out_segment` the src segment or -1.
void ProjectScan(const PolarScan& src, const Pose2& X_DS, const PolarScan& dst,
                 std::vector<float>* out_range, std::vector<int32_t>* out_segment);

// The readings of `s` toward `p_S` (a point in its polar frame): the bin
// nearest that bearing and both its neighbours (wrapping on a full circle),
// m, 0 where a bin has no valid reading or lies outside the field of view.
std::array<double, 3> ReadingsToward(const PolarScan& s, const Point2& p_S);

// Points of `a` that lie in the free space `b` observed: placed by `X_BA`
// (a's origin S in b's origin S), a's point is nearer to b's origin than b's
// own readings on that bearing's bin and both neighbours by more than
// `margin_m` + `margin_rel` * its range, so b's beams passed where it was (it
// moved: a person; or the pose is wrong). Per bin of `a`, 1 = such a point.
// Only for a `b` whose readings are rays from its polar origin
// (single_viewpoint; else all 0): in a combined scan a beam came from a laser
// off that origin, and the edge of a door recess seen past by it looks seen
// through. Bins of b with no valid reading say nothing (no return is not
// free space), nor do bearings outside b's field of view.
std::vector<uint8_t> SeenThrough(const PolarScan& a, const PolarScan& b, const Pose2& X_BA,
                                 double margin_m, double margin_rel);
// SeenThrough both ways, with cur's base placed in ref's base by `X_RC`:
// per bin of each scan, and how many bins of both.
struct MutualSeenThrough {
  std::vector<uint8_t> ref, cur;
  int count = 0;
};
MutualSeenThrough SeenThroughEachOther(const PolarScan& ref, const PolarScan& cur, const Pose2& X_RC,
                                       double margin_m, double margin_rel);
// That count as a fraction of both scans' valid points (0 when neither is
// single_viewpoint).
double SeenThroughFraction(const PolarScan& ref, const PolarScan& cur, const Pose2& X_RC, double margin_m,
                           double margin_rel);
// `scan` without the bins `drop` marks (as if they had no reading).
PolarScan WithoutBins(const PolarScan& scan, const std::vector<uint8_t>& drop);

// Fast atan2 (max error about 1e-5 rad), used in the projection hot loop:
// atan on [0, 1] by a minimax polynomial in z^2. Inline and select-only, so
// that loops calling it vectorise (given -fno-trapping-math: nav/CMakeLists.txt).
inline float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  const float z = mn / std::max(mx, 1e-30f);
  const float z2 = z * z;
  float a = ((((-0.0117212f * z2 + 0.05265332f) * z2 - 0.11643287f) * z2 + 0.19354346f) * z2 -
             0.33262347f) * z2 + 0.99997726f;
  a *= z;
  a = ay > ax ? static_cast<float>(std::numbers::pi / 2) - a : a;
  a = x < 0 ? static_cast<float>(std::numbers::pi) - a : a;
  return y < 0 ? -a : a;
}

}  // namespace omnimerge::nav
