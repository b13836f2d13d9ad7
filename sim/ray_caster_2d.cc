#include "sim/ray_caster_2d.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "robot/check.h"

namespace omnimerge::sim {
namespace {

constexpr double kTMin = 1e-9;  // m; hits closer than this are the origin itself
constexpr double kTwoPi = 2 * std::numbers::pi;

// Liang-Barsky: does segment a + s e, s in [0, 1], touch the box?
bool SegmentTouchesBox(double ax, double ay, double ex, double ey, double x0, double y0,
                       double x1, double y1) {
  double s0 = 0, s1 = 1;
  const double p[4] = {-ex, ex, -ey, ey};
  const double q[4] = {ax - x0, x1 - ax, ay - y0, y1 - ay};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0) s0 = std::max(s0, r);
    else s1 = std::min(s1, r);
    if (s0 > s1) return false;
  }
  return true;
}

// atan2 to within 2.1e-4 rad (polynomial on [0, 1] plus octant
// folding); the fan's candidate beams carry a one-beam (6e-3 rad) margin.
inline double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0) return 0;
  const double a = mn / mx, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = 1.57079637 - r;
  if (x < 0) r = 3.14159274 - r;
  return y < 0 ? -r : r;
}

// Ray o + t d against segment a + u e; returns t or +inf. With cull, only
// front faces (solid on the segment's left, ray coming from its right) count.
inline double Intersect(double ox, double oy, double dx, double dy, double ax, double ay,
                        double ex, double ey, bool cull = false) {
  const double denom = dx * ey - dy * ex;
  if (denom == 0 || (cull && denom > 0)) return std::numeric_limits<double>::infinity();
  const double wx = ax - ox, wy = ay - oy;
  const double t = (wx * ey - wy * ex) / denom;
  const double u = (wx * dy - wy * dx) / denom;
  if (t > kTMin && u >= 0 && u <= 1) return t;
  return std::numeric_limits<double>::infinity();
}

}  // namespace

FanTable::FanTable(double angle_min_rad, double angle_increment_rad, int beams)
    : angle_min(angle_min_rad), angle_increment(angle_increment_rad) {
  OM_CHECK(beams >= 0 && angle_increment_rad > 0);
  cos_k.resize(beams);
  sin_k.resize(beams);
  for (int k = 0; k < beams; ++k) {
    const double a = angle_min + k * angle_increment;
    cos_k[k] = std::cos(a);
    sin_k[k] = std::sin(a);
  }
}

SegmentGrid::SegmentGrid(std::vector<worlds::Segment2> segments, const GridOptions& options)
    : segments_(std::move(segments)), cell_(options.cell_size_m), cull_(options.cull_back_faces) {
  OM_CHECK(cell_ > 0);
  seg_.reserve(segments_.size());
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
  bool first = true;
  for (const worlds::Segment2& s : segments_) {
    seg_.push_back({s.a.x, s.a.y, s.b.x - s.a.x, s.b.y - s.a.y});
    for (const Point2& p : {s.a, s.b}) {
      if (first) {
        x0 = x1 = p.x;
        y0 = y1 = p.y;
        first = false;
      }
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
  }
  min_x_ = x0 - cell_;
  min_y_ = y0 - cell_;
  nx_ = static_cast<int>(std::ceil((x1 - min_x_) / cell_)) + 2;
  ny_ = static_cast<int>(std::ceil((y1 - min_y_) / cell_)) + 2;
  OM_CHECK(static_cast<int64_t>(nx_) * ny_ < (int64_t{1} << 28));  // ~ 13 km x 13 km at 0.5 m
  // Two passes (count, fill) of every segment over the cells of its bounding
  // box that the segment really touches (boxes grown by 1 nm for robustness).
  std::vector<uint32_t> count(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      cell_start_.assign(count.size(), 0);
      for (size_t c = 0; c + 1 < count.size(); ++c) cell_start_[c + 1] = cell_start_[c] + count[c];
      cell_items_.resize(cell_start_.back());
      std::fill(count.begin(), count.end(), 0);
    }
    for (size_t i = 0; i < seg_.size(); ++i) {
      const Seg& s = seg_[i];
      const int cx0 = CellX(std::min(s.ax, s.ax + s.ex) - 1e-9);
      const int cx1 = CellX(std::max(s.ax, s.ax + s.ex) + 1e-9);
      const int cy0 = CellY(std::min(s.ay, s.ay + s.ey) - 1e-9);
      const int cy1 = CellY(std::max(s.ay, s.ay + s.ey) + 1e-9);
      for (int cy = cy0; cy <= cy1; ++cy) {
        for (int cx = cx0; cx <= cx1; ++cx) {
          const double bx = min_x_ + cx * cell_, by = min_y_ + cy * cell_;
          if (!SegmentTouchesBox(s.ax, s.ay, s.ex, s.ey, bx - 1e-9, by - 1e-9, bx + cell_ + 1e-9,
                                 by + cell_ + 1e-9)) {
            continue;
          }
          const size_t c = static_cast<size_t>(cy) * nx_ + cx;
          if (pass == 1) cell_items_[cell_start_[c] + count[c]] = static_cast<uint32_t>(i);
          ++count[c];
        }
      }
    }
  }
}

int SegmentGrid::CellX(double x) const {
  return std::clamp(static_cast<int>(std::floor((x - min_x_) / cell_)), 0, nx_ - 1);
}
int SegmentGrid::CellY(double y) const {
  return std::clamp(static_cast<int>(std::floor((y - min_y_) / cell_)), 0, ny_ - 1);
}

RayHit SegmentGrid::CastRayBruteForce(const Point2& o, double heading, double max_range) const {
  const double dx = std::cos(heading), dy = std::sin(heading);
  RayHit best;
  for (size_t i = 0; i < seg_.size(); ++i) {
    const Seg& s = seg_[i];
    const double t = Intersect(o.x, o.y, dx, dy, s.ax, s.ay, s.ex, s.ey, cull_);
    if (t <= max_range && t < best.distance) best = {t, static_cast<int32_t>(i)};
  }
  return best;
}

RayHit SegmentGrid::CastRay(const Point2& o, double heading, double max_range) const {
  RayHit best;
  if (seg_.empty() || !(max_range > 0)) return best;
  const double dx = std::cos(heading), dy = std::sin(heading);
  // Enter the grid box (the origin may lie outside it).
  const double gx1 = min_x_ + nx_ * cell_, gy1 = min_y_ + ny_ * cell_;
  double t0 = 0, t1 = max_range;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {o.x - min_x_, gx1 - o.x, o.y - min_y_, gy1 - o.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return best;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, r);
    else t1 = std::min(t1, r);
    if (t0 > t1) return best;
  }
  int cx = CellX(o.x + t0 * dx), cy = CellY(o.y + t0 * dy);
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double tdx = dx != 0 ? cell_ / std::abs(dx) : inf;
  const double tdy = dy != 0 ? cell_ / std::abs(dy) : inf;
  double tmx = dx != 0 ? (min_x_ + (cx + (sx > 0 ? 1 : 0)) * cell_ - o.x) / dx : inf;
  double tmy = dy != 0 ? (min_y_ + (cy + (sy > 0 ? 1 : 0)) * cell_ - o.y) / dy : inf;
  while (true) {
    const size_t c = static_cast<size_t>(cy) * nx_ + cx;
    for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const uint32_t i = cell_items_[k];
      const Seg& s = seg_[i];
      const double t = Intersect(o.x, o.y, dx, dy, s.ax, s.ay, s.ex, s.ey, cull_);
      if (t <= max_range && t < best.distance) best = {t, static_cast<int32_t>(i)};
    }
    const double t_exit = std::min(tmx, tmy);
    if (best.distance <= t_exit + 1e-9 || t_exit > t1) break;
    if (tmx < tmy) {
      cx += sx;
      tmx += tdx;
      if (cx < 0 || cx >= nx_) break;
    } else {
      cy += sy;
      tmy += tdy;
      if (cy < 0 || cy >= ny_) break;
    }
  }
  return best;
}

void SegmentGrid::CastFan(const Pose2& X_WF, const FanTable& fan, double max_range,
                          Scratch* scratch, std::vector<RayHit>* out) const {
  const int n = fan.size();
  out->assign(n, RayHit{});
  if (seg_.empty() || !(max_range > 0) || n == 0) return;
  if (scratch->stamp.size() != seg_.size()) {
    scratch->stamp.assign(seg_.size(), 0);
    scratch->epoch = 0;
  }
  if (++scratch->epoch == 0) {
    std::fill(scratch->stamp.begin(), scratch->stamp.end(), 0);
    scratch->epoch = 1;
  }
  const uint32_t epoch = scratch->epoch;
  std::vector<uint32_t>& cand = scratch->candidates;
  cand.clear();
  const int cx0 = CellX(X_WF.x - max_range), cx1 = CellX(X_WF.x + max_range);
  const int cy0 = CellY(X_WF.y - max_range), cy1 = CellY(X_WF.y + max_range);
  for (int cy = cy0; cy <= cy1; ++cy) {
    const size_t row = static_cast<size_t>(cy) * nx_;
    for (uint32_t k = cell_start_[row + cx0]; k < cell_start_[row + cx1 + 1]; ++k) {
      const uint32_t i = cell_items_[k];
      if (scratch->stamp[i] != epoch) {
        scratch->stamp[i] = epoch;
        cand.push_back(i);
      }
    }
  }
  const double c = std::cos(X_WF.theta), s = std::sin(X_WF.theta);
  const double inc = fan.angle_increment;
  const double r2 = max_range * max_range;
  RayHit* hits = out->data();
  for (uint32_t i : cand) {
    const Seg& g = seg_[i];
    // Segment in the fan frame F (origin at the laser).
    const double wx = g.ax - X_WF.x, wy = g.ay - X_WF.y;
    const double px = c * wx + s * wy, py = -s * wx + c * wy;
    const double ex = c * g.ex + s * g.ey, ey = -s * g.ex + c * g.ey;
    // Back face: the origin lies on the solid's side (cross(p, e) >= 0).
    if (cull_ && px * ey - py * ex >= 0) continue;
    // Closest point of the segment to the origin: skip what is out of range.
    const double ee = ex * ex + ey * ey;
    double u = ee > 0 ? -(px * ex + py * ey) / ee : 0;
    u = std::clamp(u, 0.0, 1.0);
    const double cxp = px + u * ex, cyp = py + u * ey;
    if (cxp * cxp + cyp * cyp > r2) continue;
    double a0 = FastAtan2(py, px) - fan.angle_min;
    double a1 = FastAtan2(py + ey, px + ex) - fan.angle_min;
    a0 -= kTwoPi * std::floor(a0 / kTwoPi);
    a1 -= kTwoPi * std::floor(a1 / kTwoPi);
    // The segment covers the shorter arc [start, end] (end - start <= pi) of
    // relative angles; beams lie at k * inc in [0, 2 pi). Candidate beams are
    // those within one increment of the arc, taken once as is and once
    // shifted by 2 pi (the arc may run past 2 pi); the exact test decides.
    double start = std::min(a0, a1), end = std::max(a0, a1);
    if (end - start > std::numbers::pi) {
      std::swap(start, end);
      end += kTwoPi;
    }
    int ranges[2][2] = {
        {static_cast<int>(std::floor(start / inc)) - 1, static_cast<int>(std::ceil(end / inc)) + 1},
        {static_cast<int>(std::floor((start - kTwoPi) / inc)) - 1,
         static_cast<int>(std::ceil((end - kTwoPi) / inc)) + 1}};
    const int nr = 2;
    for (int r = 0; r < nr; ++r) {
      const int k0 = std::max(ranges[r][0], 0), k1 = std::min(ranges[r][1], n - 1);
      for (int k = k0; k <= k1; ++k) {
        const double t = Intersect(0, 0, fan.cos_k[k], fan.sin_k[k], px, py, ex, ey, cull_);
        if (t <= max_range && t < hits[k].distance) hits[k] = {t, static_cast<int32_t>(i)};
      }
    }
  }
}

double SegmentGrid::IncidenceCos(int32_t segment, double heading) const {
  const Seg& g = seg_[segment];
  const double len = std::hypot(g.ex, g.ey);
  if (len == 0) return 0;
  // |cos(angle to normal)| = |sin(angle to segment)| = |cross(d, e)| / |e|.
  return std::abs(std::cos(heading) * g.ey - std::sin(heading) * g.ex) / len;
}

}  // namespace omnimerge::sim
