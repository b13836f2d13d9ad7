// libFuzzer target: scan preprocessing and Polar Scan Matching
// (nav/scan/polar_scan.h, psm.h) on laser scans built from arbitrary bytes:
// any beam layout, any ranges (NaN, negative, infinite, huge), any mounting
// pose, motion and initial guess. Bad input must come back as an error, and
// what comes back as a match must be finite. Build and run with `make fuzz`.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nav/scan/polar_scan.h"
#include "nav/scan/psm.h"

namespace {

using omnimerge::LaserScan;
using omnimerge::Pose2;

Pose2 TakePose(FuzzedDataProvider& in) {
  const double x = in.ConsumeFloatingPoint<float>();
  const double y = in.ConsumeFloatingPoint<float>();
  const double theta = in.ConsumeFloatingPoint<float>();
  return {x, y, theta};
}

LaserScan TakeScan(FuzzedDataProvider& in) {
  LaserScan s;
  s.X_BL = TakePose(in);
  s.angle_min = in.ConsumeFloatingPoint<float>();
  s.angle_increment = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(1e-4f, 0.1f)
                                       : in.ConsumeFloatingPoint<float>();
  s.range_min = in.ConsumeFloatingPoint<float>();
  s.range_max = in.ConsumeFloatingPoint<float>();
  s.time_increment = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(0, 2e-4f)
                                      : in.ConsumeFloatingPoint<float>();
  const size_t beams = in.ConsumeIntegralInRange<size_t>(0, 1500);
  s.ranges.resize(beams);
  // Ranges as a walk (surfaces), with a byte now and then to set any float.
  float r = 2;
  for (float& v : s.ranges) {
    if (in.ConsumeIntegralInRange<int>(0, 15) == 0) {
      r = in.ConsumeFloatingPoint<float>();
    } else {
      r = std::fabs(r) + in.ConsumeFloatingPointInRange<float>(-0.05f, 0.05f);
    }
    v = r;
  }
  return s;
}

omnimerge::nav::ScanMotion TakeMotion(FuzzedDataProvider& in) {
  if (!in.ConsumeBool()) return {};
  return {.X_BB0 = TakePose(in),
          .speed_mps = in.ConsumeFloatingPoint<float>(),
          .turn_radps = in.ConsumeFloatingPoint<float>(),
          .accel_mps2 = in.ConsumeFloatingPoint<float>(),
          .turn_accel_radps2 = in.ConsumeFloatingPoint<float>()};
}

void CheckPolar(const omnimerge::nav::PolarScan& p) {
  if (!(p.angle_increment > 0) || !std::isfinite(p.angle_min) || !p.X_BS.IsFinite()) __builtin_trap();
  int valid = 0;
  for (int i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p.range[i]) || p.range[i] < 0) __builtin_trap();
    valid += p.Valid(i);
  }
  if (valid != p.valid) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace nav = omnimerge::nav;
  FuzzedDataProvider in(data, size);
  const LaserScan a = TakeScan(in);
  const LaserScan b = in.ConsumeBool() ? a : TakeScan(in);
  const auto motion_a = TakeMotion(in);
  const auto motion_b = TakeMotion(in);
  const Pose2 guess = TakePose(in);
  const bool combine = in.ConsumeBool();

  omnimerge::Result<nav::PolarScan> ref = combine ? nav::CombineScans({&a, &b}, {}, 0, {motion_a, motion_b})
                                                   : nav::PrepareScan(a, {}, motion_a);
  omnimerge::Result<nav::PolarScan> cur = combine ? nav::CombineScans({&b, &a}, {}, 0, {motion_b, motion_a})
                                                   : nav::PrepareScan(b, {}, motion_b);
  if (!ref.ok() || !cur.ok()) return 0;
  CheckPolar(*ref);
  CheckPolar(*cur);
  if (ref->size() != cur->size()) return 0;  // layouts differ: not a pair PSM is asked to match
  const nav::PsmMatch m = nav::PolarScanMatcher().Match(*ref, *cur, guess);
  if (m.ok() && (!m.X_RC.IsFinite() || !m.covariance.allFinite())) __builtin_trap();
  if (!m.ok() && m.why.empty()) __builtin_trap();
  return 0;
}
