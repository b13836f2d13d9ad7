#include "worlds/internal/geom.h"

#include <algorithm>

namespace omnimerge::worlds::internal {

double PointSegmentDistance(const Point2& p, const Point2& a, const Point2& b, double* t_out) {
  const Point2 ab = Sub(b, a);
  const double len2 = Dot(ab, ab);
  double t = len2 > 0 ? Dot(Sub(p, a), ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  if (t_out) *t_out = t;
  return Dist(p, Add(a, Mul(ab, t)));
}

namespace {
int Orient(const Point2& a, const Point2& b, const Point2& c) {
  const double v = Cross(Sub(b, a), Sub(c, a));
  const double scale = std::max({std::abs(b.x - a.x), std::abs(b.y - a.y), std::abs(c.x - a.x),
                                 std::abs(c.y - a.y), 1e-300});
  if (std::abs(v) <= 1e-12 * scale * scale) return 0;
  return v > 0 ? 1 : -1;
}
bool OnSegment(const Point2& a, const Point2& b, const Point2& p) {
  return std::min(a.x, b.x) - 1e-12 <= p.x && p.x <= std::max(a.x, b.x) + 1e-12 &&
         std::min(a.y, b.y) - 1e-12 <= p.y && p.y <= std::max(a.y, b.y) + 1e-12;
}
}  // namespace

bool SegmentsIntersect(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const int o1 = Orient(a, b, c), o2 = Orient(a, b, d), o3 = Orient(c, d, a), o4 = Orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && OnSegment(a, b, c)) return true;
  if (o2 == 0 && OnSegment(a, b, d)) return true;
  if (o3 == 0 && OnSegment(c, d, a)) return true;
  if (o4 == 0 && OnSegment(c, d, b)) return true;
  return false;
}

double SignedArea(const std::vector<Point2>& polygon) {
  double a = 0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    a += Cross(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * a;
}

EdgePair FirstSelfIntersection(const std::vector<Point2>& points, bool closed) {
  const int n = static_cast<int>(points.size());
  const int edges = closed ? n : n - 1;
  auto P = [&](int i) { return points[((i % n) + n) % n]; };
  for (int i = 0; i < edges; ++i) {
    // Fold-back onto the previous edge.
    if (i > 0 || closed) {
      const Point2 d0 = Sub(P(i), P(i - 1)), d1 = Sub(P(i + 1), P(i));
      const double c = Cross(d0, d1), dot = Dot(d0, d1);
      if (dot < 0 && std::abs(c) <= 1e-9 * Norm(d0) * Norm(d1)) return {i - 1 < 0 ? edges - 1 : i - 1, i};
    }
    for (int j = i + 2; j < edges; ++j) {
      if (closed && i == 0 && j == edges - 1) continue;  // adjacent through the wrap
      if (SegmentsIntersect(P(i), P(i + 1), P(j), P(j + 1))) return {i, j};
    }
  }
  return {};
}

}  // namespace omnimerge::worlds::internal
