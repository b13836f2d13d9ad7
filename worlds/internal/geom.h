// 2D geometry helpers shared by the worlds layer (not public API).
#pragma once

#include <cmath>
#include <vector>

#include "robot/pose2.h"

namespace omnimerge::worlds::internal {

inline Point2 Sub(const Point2& a, const Point2& b) { return {a.x - b.x, a.y - b.y}; }
inline Point2 Add(const Point2& a, const Point2& b) { return {a.x + b.x, a.y + b.y}; }
inline Point2 Mul(const Point2& a, double s) { return {a.x * s, a.y * s}; }
inline double Dot(const Point2& a, const Point2& b) { return a.x * b.x + a.y * b.y; }
inline double Cross(const Point2& a, const Point2& b) { return a.x * b.y - a.y * b.x; }
inline double Norm(const Point2& a) { return std::hypot(a.x, a.y); }
inline double Dist(const Point2& a, const Point2& b) { return Norm(Sub(a, b)); }
inline bool Finite(const Point2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Distance from p to segment ab (m) and the parameter t in [0, 1] of the foot.
double PointSegmentDistance(const Point2& p, const Point2& a, const Point2& b, double* t = nullptr);

// True when closed segments ab and cd share a point.
bool SegmentsIntersect(const Point2& a, const Point2& b, const Point2& c, const Point2& d);

// Signed area (m^2), positive for counter-clockwise.
double SignedArea(const std::vector<Point2>& polygon);

// Index pair (i, j) of the first two non-adjacent edges of a polyline (closed:
// polygon) that intersect, or (-1, -1). Also reports a segment that folds
// back onto the previous one (collinear reversal) as intersecting.
struct EdgePair {
  int i = -1, j = -1;
};
EdgePair FirstSelfIntersection(const std::vector<Point2>& points, bool closed);

}  // namespace omnimerge::worlds::internal
