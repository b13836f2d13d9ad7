#include "nav/scan/polar_scan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "robot/differential_drive.h"

namespace omnimerge::nav {
namespace {

constexpr int kMaxBeams = 100000;
constexpr double kMaxSweepS = 1.0;  // s, first beam to last: no scanning laser turns slower

void SamplePoints(const PolarScan& src, const std::vector<float>& xs, const std::vector<float>& ys,
                  const std::vector<float>& us, const PolarScan& dst, std::vector<float>* out_range,
                  std::vector<int32_t>* out_segment, bool keep_ends = false);

void FillTrig(PolarScan* s) {
  const int n = s->size();
  s->cos_b.resize(n);
  s->sin_b.resize(n);
  for (int i = 0; i < n; ++i) {
    s->cos_b[i] = static_cast<float>(std::cos(s->Bearing(i)));
    s->sin_b[i] = static_cast<float>(std::sin(s->Bearing(i)));
  }
}

// Segments `s` in place: consecutive valid bins join while the range jump is
// below the threshold; segments shorter than min_segment_points are dropped.
void Segment(const ScanPrepOptions& o, PolarScan* s) {
  const int n = s->size();
  s->segment.assign(n, -1);
  int id = -1;
  int start = -1;
  auto close = [&](int end) {  // [start, end)
    if (start < 0) return;
    if (end - start < o.min_segment_points) {
      for (int k = start; k < end; ++k) {
        s->segment[k] = -1;
        s->range[k] = 0;
      }
    }
    start = -1;
  };
  for (int i = 0; i < n; ++i) {
    const float r = s->range[i];
    if (r <= 0) {
      close(i);
      continue;
    }
    const bool joins = i > 0 && s->range[i - 1] > 0 &&
                       std::abs(r - s->range[i - 1]) <=
                           o.segment_jump_m + o.segment_jump_rel * std::min(r, s->range[i - 1]);
    if (!joins) {
      close(i);
      start = i;
      ++id;
    }
    s->segment[i] = id;
  }
  close(n);
  s->valid = 0;
  for (int i = 0; i < n; ++i) s->valid += s->segment[i] >= 0 ? 1 : 0;
}

Result<PolarScan> PrepareRaw(const LaserScan& scan, const ScanPrepOptions& o) {
  if (scan.ranges.empty()) return InvalidArgument("scan has no beams");
  if (scan.ranges.size() > kMaxBeams) {
    return InvalidArgument("scan has " + std::to_string(scan.ranges.size()) + " beams (max " +
                           std::to_string(kMaxBeams) + ")");
  }
  if (!(scan.angle_increment > 0) || !std::isfinite(scan.angle_increment) ||
      !std::isfinite(scan.angle_min)) {
    return InvalidArgument("scan angle_min/angle_increment must be finite with increment > 0");
  }
  if (!scan.X_BL.IsFinite()) return InvalidArgument("scan mounting pose X_BL is not finite");
  if (!std::isfinite(scan.time_increment) || scan.time_increment < 0) {
    return InvalidArgument("scan time_increment must be finite and >= 0");
  }
  if (scan.BeamTime(scan.ranges.size() - 1) > kMaxSweepS) {
    return InvalidArgument("scan sweeps for " + std::to_string(scan.BeamTime(scan.ranges.size() - 1)) +
                           " s (time_increment x beams; at most " + std::to_string(kMaxSweepS) + " s)");
  }
  PolarScan s;
  s.X_BS = scan.X_BL;
  s.angle_min = scan.angle_min;
  s.angle_increment = scan.angle_increment;
  const int n = static_cast<int>(scan.ranges.size());
  s.full_circle = n * static_cast<double>(scan.angle_increment) >= 2 * std::numbers::pi - 1e-6;
  const double hi = scan.range_max > 0 ? std::min<double>(o.max_range_m, scan.range_max)
                                       : o.max_range_m;
  std::vector<float> raw(n);
  for (int i = 0; i < n; ++i) {
    const float r = scan.ranges[i];
    raw[i] = (std::isfinite(r) && r >= o.min_range_m && r <= hi) ? r : 0.0f;
  }
  s.range = raw;
  // Median over the window, invalid readings counted as +inf: an isolated
  // return among no-returns is removed, an isolated dropout among returns is
  // filled, and a lone outlier takes its neighbours' value.
  const int half = o.median_window / 2;
  if (half > 0) {
    std::array<float, 64> w{};
    for (int i = 0; i < n; ++i) {
      int m = 0;
      for (int k = i - half; k <= i + half; ++k) {
        if (k < 0 || k >= n) continue;
        w[m++] = raw[k] > 0 ? raw[k] : std::numeric_limits<float>::infinity();
      }
      std::nth_element(w.begin(), w.begin() + m / 2, w.begin() + m);
      const float med = w[m / 2];
      s.range[i] = std::isfinite(med) ? med : 0.0f;
    }
  }
  Segment(o, &s);
  FillTrig(&s);
  return s;
}

}  // namespace

Status ScanPrepOptions::Validate() const {
  if (!(min_range_m >= 0) || !(max_range_m > min_range_m) || !std::isfinite(max_range_m)) {
    return InvalidArgument("scan prep: need 0 <= min_range < max_range (finite)");
  }
  if (median_window < 1 || median_window > 63 || median_window % 2 == 0) {
    return InvalidArgument("scan prep: median_window must be odd in [1, 63], got " +
                           std::to_string(median_window));
  }
  if (!(segment_jump_m > 0) || !(segment_jump_rel >= 0)) {
    return InvalidArgument("scan prep: segment_jump must be > 0 and segment_jump_rel >= 0");
  }
  if (min_segment_points < 1) return InvalidArgument("scan prep: min_segment_points must be >= 1");
  return Status::Ok();
}

std::vector<Point2> PolarScan::Points() const {
  std::vector<Point2> p;
  p.reserve(valid);
  for (int i = 0; i < size(); ++i) {
    if (Valid(i)) p.push_back({range[i] * cos_b[i], range[i] * sin_b[i]});
  }
  return p;
}

std::array<double, 3> ReadingsToward(const PolarScan& s, const Point2& p_S) {
  const int n = s.size();
  std::array<double, 3> r{0, 0, 0};
  if (n == 0 || !(s.angle_increment > 0)) return r;
  double u = (std::atan2(p_S.y, p_S.x) - s.angle_min) / s.angle_increment;  // bins from bin 0
  const double turn = 2 * std::numbers::pi / s.angle_increment;               // bins per turn
  u -= turn * std::floor(u / turn);                                           // 0 <= u < one turn
  const int i = static_cast<int>(std::lround(u));
  for (int d = -1; d <= 1; ++d) {
    int j = i + d;
    if (s.full_circle) j = ((j % n) + n) % n;
    if (j >= 0 && j < n && s.Valid(j)) r[d + 1] = s.range[j];
  }
  return r;
}

std::vector<uint8_t> SeenThrough(const PolarScan& a, const PolarScan& b, const Pose2& X_BA,
                                 double margin_m, double margin_rel) {
  std::vector<uint8_t> out(a.size(), 0);
  if (!b.single_viewpoint) return out;
  const double c = std::cos(X_BA.theta), s = std::sin(X_BA.theta);
  for (int k = 0; k < a.size(); ++k) {
    if (!a.Valid(k)) continue;
    const double ax = a.range[k] * a.cos_b[k], ay = a.range[k] * a.sin_b[k];
    const Point2 p{X_BA.x + c * ax - s * ay, X_BA.y + s * ax + c * ay};
    const double rho = std::hypot(p.x, p.y);
    const double need = rho + margin_m + margin_rel * rho;
    const std::array<double, 3> r = ReadingsToward(b, p);
    out[k] = r[0] > need && r[1] > need && r[2] > need;
  }
  return out;
}

MutualSeenThrough SeenThroughEachOther(const PolarScan& ref, const PolarScan& cur, const Pose2& X_RC,
                                       double margin_m, double margin_rel) {
  const Pose2 X_SrSc = ref.X_BS.Inverse() * X_RC * cur.X_BS;
  MutualSeenThrough m;
  m.cur = SeenThrough(cur, ref, X_SrSc, margin_m, margin_rel);
  m.ref = SeenThrough(ref, cur, X_SrSc.Inverse(), margin_m, margin_rel);
  m.count = static_cast<int>(std::count(m.cur.begin(), m.cur.end(), 1) + std::count(m.ref.begin(), m.ref.end(), 1));
  return m;
}

double SeenThroughFraction(const PolarScan& ref, const PolarScan& cur, const Pose2& X_RC, double margin_m,
                           double margin_rel) {
  const int points = ref.valid + cur.valid;
  return points > 0 ? static_cast<double>(SeenThroughEachOther(ref, cur, X_RC, margin_m, margin_rel).count) / points
                    : 0.0;
}

PolarScan WithoutBins(const PolarScan& scan, const std::vector<uint8_t>& drop) {
  PolarScan out = scan;
  for (int k = 0; k < out.size() && k < static_cast<int>(drop.size()); ++k) {
    if (!drop[k] || !out.Valid(k)) continue;
    out.range[k] = 0;
    out.segment[k] = -1;
    --out.valid;
  }
  return out;
}

void ProjectScan(const PolarScan& src, const Pose2& X_DS, const PolarScan& dst,
                 std::vector<float>* out_range, std::vector<int32_t>* out_segment) {
  const float c = static_cast<float>(std::cos(X_DS.theta));
  const float s = static_cast<float>(std::sin(X_DS.theta));
  const float tx = static_cast<float>(X_DS.x), ty = static_cast<float>(X_DS.y);
  const float inv_inc = static_cast<float>(1.0 / dst.angle_increment);
  const float a0 = static_cast<float>(dst.angle_min);
  const float fn = static_cast<float>(dst.size());
  // Pass 1, branch-free over every src bin (so it vectorises): each point in
  // dst's frame and its fractional dst bin u. Invalid bins are skipped below.
  const int m = src.size();
  std::vector<float> xs(m), ys(m), us(m);
  const float wrap_add = dst.full_circle ? fn : 0.0f;
  for (int i = 0; i < m; ++i) {
    const float lx = src.range[i] * src.cos_b[i], ly = src.range[i] * src.sin_b[i];
    const float x = c * lx - s * ly + tx, y = s * lx + c * ly + ty;
    const float u = (FastAtan2(y, x) - a0) * inv_inc;
    xs[i] = x;
    ys[i] = y;
    us[i] = u + (u < 0 ? wrap_add : (u >= fn ? -wrap_add : 0.0f));
  }
  SamplePoints(src, xs, ys, us, dst, out_range, out_segment);
}

namespace {

// Pass 2 of a projection: src's points already in dst's frame (xs, ys) with
// their fractional dst bins (us); consecutive points of a segment are joined
// and the joining line sampled at the dst bearings it spans. With
// `keep_ends`, a segment's line is also sampled up to half a bin beyond its
// first and last points, so that a segment resampled on its own grid keeps
// the bins of its ends (ApplyMotion).
void SamplePoints(const PolarScan& src, const std::vector<float>& xs, const std::vector<float>& ys,
                  const std::vector<float>& us, const PolarScan& dst, std::vector<float>* out_range,
                  std::vector<int32_t>* out_segment, bool keep_ends) {
  const int n = dst.size();
  constexpr float kNone = std::numeric_limits<float>::infinity();  // 0 on return
  out_range->assign(n, kNone);
  if (out_segment) out_segment->assign(n, -1);
  const float max_span = static_cast<float>(0.35 / dst.angle_increment);  // bins
  const float fn = static_cast<float>(n);
  const int m = src.size();
  bool have_prev = false, prev_first = false;  // prev_first: the previous point began its segment
  float px = 0, py = 0, pu = 0;
  int32_t pseg = -1;
  for (int i = 0; i < m; ++i) {
    if (!src.Valid(i)) {
      have_prev = false;
      continue;
    }
    const float x = xs[i], y = ys[i], u = us[i];
    const int32_t seg = src.segment[i];
    const bool joined = have_prev && seg == pseg;
    if (joined) {
      float du = u - pu;
      if (dst.full_circle) {
        if (du < -fn / 2) du += fn;
        if (du > fn / 2) du -= fn;
      }
      if (du > 0 && du < max_span) {
        const float dx = x - px, dy = y - py;
        const float num = px * dy - py * dx;
        const bool last = keep_ends && (i + 1 >= m || !src.Valid(i + 1) || src.segment[i + 1] != seg);
        const float before = keep_ends && prev_first ? 0.5f : 0.0f, after = last ? 0.5f : 0.0f;
        int j0 = static_cast<int>(std::ceil(pu - before));
        const int j1 = static_cast<int>(std::floor(pu + du + after));
        for (int jj = j0; jj <= j1; ++jj) {
          int j = jj;
          if (dst.full_circle) {
            if (j >= n) j -= n;
            if (j < 0) j += n;
          } else if (j < 0 || j >= n) {
            continue;
          }
          // A line through the dst origin (den = 0) gives r = +-inf or NaN,
          // which neither comparison lets in.
          const float r = num / (dst.cos_b[j] * dy - dst.sin_b[j] * dx);
          float& o = (*out_range)[j];
          if (r > 0 && r < o) {
            o = r;
            if (out_segment) (*out_segment)[j] = seg;
          }
        }
      }
    }
    prev_first = !joined;
    have_prev = true;
    px = x;
    py = y;
    pu = u;
    pseg = seg;
  }
  for (float& o : *out_range) o = o == kNone ? 0.0f : o;
}

// Below this the motion is none (m, rad): the scan is used as it came, bit for bit.
constexpr double kStill = 1e-9;

bool Moves(const Pose2& p) { return std::abs(p.x) > kStill || std::abs(p.y) > kStill || std::abs(p.theta) > kStill; }

// `s` (prepared from `scan`, origin at the laser) with the motion applied:
// the origin moved by X_BB0, and each beam's point moved from the laser at
// its time to the laser at the stamp, then resampled on s's own grid.
Result<PolarScan> ApplyMotion(PolarScan s, const LaserScan& scan, const ScanMotion& motion,
                              const ScanPrepOptions& o) {
  if (!motion.Finite()) return InvalidArgument("scan motion is not finite");
  s.X_BS = Moves(motion.X_BB0) ? motion.X_BB0 * scan.X_BL : scan.X_BL;
  const double sweep = scan.BeamTime(scan.ranges.size() - 1);
  // A base that moves less than kStill over the sweep: the scan as it came.
  const bool still = std::abs(motion.speed_mps) * sweep <= kStill && std::abs(motion.turn_radps) * sweep <= kStill &&
                     std::abs(motion.accel_mps2) * sweep * sweep <= kStill &&
                     std::abs(motion.turn_accel_radps2) * sweep * sweep <= kStill;
  if (!(sweep > 0) || still) return s;
  // Point of beam i in the laser at the stamp: X_LB X_B0Bt X_BL p, with
  // X_B0Bt = (R(theta_i), p_i): rotation R(theta_i), translation
  // R_L^T (p_i + R(theta_i) t_L - t_L). From beam i to i + 1 the heading
  // turns by delta_i = w dt + alpha dt^2 (i + 1/2) (exact for a turn rate
  // changing at the constant rate alpha), and the base moves v_i dt along the
  // heading half way through the turn, v_i its speed half way between the two
  // beams. delta_i steps by alpha dt^2 per beam, so the cosines and sines of
  // theta_i, delta_i and delta_i / 2 are all stepped by rotation.
  const int m = s.size();
  std::vector<float> xs(m), ys(m), us(m);
  const double dt = scan.time_increment;
  const double cl = std::cos(scan.X_BL.theta), sl = std::sin(scan.X_BL.theta);
  const double tx = scan.X_BL.x, ty = scan.X_BL.y;
  const double d0 = (motion.turn_radps + 0.5 * motion.turn_accel_radps2 * dt) * dt;  // delta_0
  const double dd = motion.turn_accel_radps2 * dt * dt;                                // delta_i+1 - delta_i
  const double cdd = std::cos(dd), sdd = std::sin(dd), chdd = std::cos(0.5 * dd), shdd = std::sin(0.5 * dd);
  // Of delta_i and delta_i / 2:
  double cd = std::cos(d0), sd = std::sin(d0), chd = std::cos(0.5 * d0), shd = std::sin(0.5 * d0);
  double c = 1, sn = 0, px = 0, py = 0;  // of theta_i; p_i
  const float inv_inc = static_cast<float>(1.0 / s.angle_increment), a0 = static_cast<float>(s.angle_min);
  for (int i = 0; i < m; ++i) {
    const double bx = px + c * tx - sn * ty - tx, by = py + sn * tx + c * ty - ty;  // in B0
    const double ox = cl * bx + sl * by, oy = -sl * bx + cl * by;                  // in L
    const double lx = s.range[i] * s.cos_b[i], ly = s.range[i] * s.sin_b[i];
    const double x = ox + c * lx - sn * ly, y = oy + sn * lx + c * ly;
    xs[i] = static_cast<float>(x);
    ys[i] = static_cast<float>(y);
    float u = (FastAtan2(ys[i], xs[i]) - a0) * inv_inc;
    if (s.full_circle) u -= static_cast<float>(m) * std::floor(u / static_cast<float>(m));
    us[i] = u;
    const double step = (motion.speed_mps + motion.accel_mps2 * dt * (i + 0.5)) * dt;
    px += step * (c * chd - sn * shd);
    py += step * (sn * chd + c * shd);
    const double c2 = c * cd - sn * sd, s2 = sn * cd + c * sd;
    c = c2, sn = s2;
    const double cd2 = cd * cdd - sd * sdd, sd2 = sd * cdd + cd * sdd;
    const double chd2 = chd * chdd - shd * shdd, shd2 = shd * chdd + chd * shdd;
    cd = cd2, sd = sd2, chd = chd2, shd = shd2;
  }
  PolarScan out = s;
  SamplePoints(s, xs, ys, us, s, &out.range, nullptr, /*keep_ends=*/true);
  for (float& v : out.range) {
    if (v > o.max_range_m || v < o.min_range_m) v = 0;
  }
  Segment(o, &out);
  return out;
}

}  // namespace

Pose2 ScanMotion::X_BBt(double t_s) const {
  if (accel_mps2 == 0 && turn_accel_radps2 == 0) return X_BB0 * MidHeadingStep(speed_mps * t_s, turn_radps * t_s);
  // Changing rates: in 64 steps, each moving along the heading half way
  // through its turn (the heading itself is exact).
  constexpr int kSteps = 64;
  const double h = t_s / kSteps;
  double x = 0, y = 0;
  for (int k = 0; k < kSteps; ++k) {
    const double t = (k + 0.5) * h;
    const double heading = turn_radps * t + 0.5 * turn_accel_radps2 * t * t;
    const double step = (speed_mps + accel_mps2 * t) * h;
    x += step * std::cos(heading);
    y += step * std::sin(heading);
  }
  return X_BB0 * Pose2{x, y, turn_radps * t_s + 0.5 * turn_accel_radps2 * t_s * t_s};
}

bool ScanMotion::Finite() const {
  return X_BB0.IsFinite() && std::isfinite(speed_mps) && std::isfinite(turn_radps) && std::isfinite(accel_mps2) &&
         std::isfinite(turn_accel_radps2);
}

Result<PolarScan> PrepareScan(const LaserScan& scan, const ScanPrepOptions& options, const ScanMotion& motion) {
  OM_RETURN_IF_ERROR(options.Validate());
  OM_ASSIGN_OR_RETURN(PolarScan s, PrepareRaw(scan, options));
  return ApplyMotion(std::move(s), scan, motion, options);
}

Result<PolarScan> CombineScans(const std::vector<const LaserScan*>& scans,
                               const ScanPrepOptions& options, int bins,
                               const std::vector<ScanMotion>& motions) {
  OM_RETURN_IF_ERROR(options.Validate());
  if (scans.empty()) return InvalidArgument("CombineScans: no scans");
  if (!motions.empty() && motions.size() != scans.size()) {
    return InvalidArgument("CombineScans: " + std::to_string(motions.size()) + " motions for " +
                           std::to_string(scans.size()) + " scans");
  }
  std::vector<PolarScan> parts;
  int total = 0;
  for (size_t k = 0; k < scans.size(); ++k) {
    OM_CHECK(scans[k] != nullptr);
    auto p = PrepareRaw(*scans[k], options);
    if (p.ok()) p = ApplyMotion(std::move(p).value(), *scans[k], motions.empty() ? ScanMotion{} : motions[k], options);
    if (!p.ok()) return p.status().WithContext("CombineScans: scan " + std::to_string(k));
    total += p->size();
    parts.push_back(std::move(p).value());
  }
  if (bins <= 0) bins = total;
  if (bins > kMaxBeams) return InvalidArgument("CombineScans: too many bins");
  PolarScan out;
  out.X_BS = Pose2::Identity();
  out.angle_min = -std::numbers::pi;
  out.angle_increment = 2 * std::numbers::pi / bins;
  out.full_circle = true;
  // One laser at the base origin is still a scan of rays from S.
  out.single_viewpoint = parts.size() == 1 && std::hypot(parts[0].X_BS.x, parts[0].X_BS.y) < 1e-9;
  out.range.assign(bins, 0.0f);
  out.segment.assign(bins, -1);
  FillTrig(&out);
  std::vector<float> r;
  for (const PolarScan& p : parts) {
    ProjectScan(p, p.X_BS, out, &r, nullptr);
    for (int j = 0; j < bins; ++j) {
      if (r[j] > 0 && (out.range[j] == 0 || r[j] < out.range[j])) out.range[j] = r[j];
    }
  }
  // Gate again (a laser mounted off-centre can project past max_range).
  for (float& v : out.range) {
    if (v > options.max_range_m || v < options.min_range_m) v = 0;
  }
  Segment(options, &out);
  return out;
}

}  // namespace omnimerge::nav
