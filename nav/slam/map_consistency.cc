#include "nav/slam/map_consistency.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <nanoflann.hpp>

#include "nav/slam/parallel_for.h"

namespace omnimerge::nav {
namespace {

// One scan's valid points in its polar frame S, in bin order, with what
// says which of them a line joins.
struct SurfacePoints {
  std::vector<Point2> p;
  std::vector<int> bin, segment;
  size_t kdtree_get_point_count() const { return p.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return d == 0 ? p[i].x : p[i].y; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, SurfacePoints>,
                                                 SurfacePoints, 2>;

// The tree refers to the points: both live on the heap, so a Surface moves.
struct Surface {
  std::unique_ptr<SurfacePoints> pts;
  std::unique_ptr<Tree> tree;
};

Surface MakeSurface(const PolarScan& s) {
  Surface out;
  out.pts = std::make_unique<SurfacePoints>();
  for (int i = 0; i < s.size(); ++i) {
    if (!s.Valid(i)) continue;
    out.pts->p.push_back({s.range[i] * s.cos_b[i], s.range[i] * s.sin_b[i]});
    out.pts->bin.push_back(i);
    out.pts->segment.push_back(s.segment[i]);
  }
  if (out.pts->p.empty()) return out;  // no tree: nanoflann refuses an empty one; nothing to score
  out.tree = std::make_unique<Tree>(2, *out.pts, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  out.tree->buildIndex();
  return out;
}

double SegmentDistance(const Point2& q, const Point2& a, const Point2& b) {
  const double ex = b.x - a.x, ey = b.y - a.y, len2 = ex * ex + ey * ey;
  const double t = len2 > 0 ? std::clamp(((q.x - a.x) * ex + (q.y - a.y) * ey) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(q.x - a.x - t * ex, q.y - a.y - t * ey);
}

// Distances (m) from the points of `from`, placed in `to`'s frame by X_TF,
// to `to`'s surface; those within max_m are appended.
void ScoreInto(const Surface& from, const Surface& to, const Pose2& X_TF, double max_m, std::vector<double>* out) {
  if (!to.tree) return;
  const SurfacePoints& tp = *to.pts;
  for (const Point2& f : from.pts->p) {
    const Point2 q = X_TF * f;
    const double query[2] = {q.x, q.y};
    size_t i = 0;
    double d2 = 0;
    nanoflann::KNNResultSet<double> rs(1);
    rs.init(&i, &d2);
    to.tree->findNeighbors(rs, query, nanoflann::SearchParams());
    double d = std::sqrt(d2);
    if (d > max_m) continue;
    for (const size_t j : {i - 1, i + 1}) {  // i - 1 wraps to a huge index at i = 0
      if (j >= tp.p.size() || tp.segment[j] != tp.segment[i] || std::abs(tp.bin[j] - tp.bin[i]) > 2) continue;
      if (std::hypot(tp.p[j].x - tp.p[i].x, tp.p[j].y - tp.p[i].y) > max_m) continue;
      d = std::min(d, SegmentDistance(q, tp.p[i], tp.p[j]));
    }
    out->push_back(d);
  }
}

// Whether `s`'s readings toward `p_S` (a point in its polar frame) all end
// more than margin_m short of it: the bin on that bearing and both
// neighbours, each valid.
bool Blocked(const PolarScan& s, const Point2& p_S, double margin_m) {
  const double d = std::hypot(p_S.x, p_S.y);
  for (const double r : ReadingsToward(s, p_S)) {
    if (!(r > 0) || r >= d - margin_m) return false;
  }
  return true;
}

// Same checks for both functions.
Status CheckScans(const std::vector<const PolarScan*>& scans, const std::vector<Pose2>& X_MB,
                  const MapConsistencyOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  if (X_MB.size() != scans.size()) {
    return InvalidArgument("map consistency: " + std::to_string(scans.size()) + " scans but " +
                           std::to_string(X_MB.size()) + " poses");
  }
  for (size_t k = 0; k < scans.size(); ++k) {
    if (scans[k] == nullptr) return InvalidArgument("map consistency: scan " + std::to_string(k) + " is null");
  }
  return Status::Ok();
}

}  // namespace

Status MapConsistencyOptions::Validate() const {
  if (!(pair_max_distance_m > 0) || !(pair_max_turn_rad > 0) || !(pair_blocked_m >= 0) ||
      !(max_point_distance_m > 0) || min_points < 1 || !(loop_min_path_m >= 0)) {
    return InvalidArgument(
        "map consistency: need pair_max_distance > 0 m, pair_max_turn > 0 rad, pair_blocked >= 0 m, "
        "max_point_distance > 0 m, min_points >= 1, loop_min_path >= 0 m");
  }
  return Status::Ok();
}

Result<std::vector<OverlappingPair>> OverlappingScanPairs(const std::vector<const PolarScan*>& scans,
                                                          const std::vector<Pose2>& X_MB,
                                                          const MapConsistencyOptions& o) {
  OM_RETURN_IF_ERROR(CheckScans(scans, X_MB, o));
  const int n = static_cast<int>(X_MB.size());
  std::vector<double> path(n, 0);  // m along the finite poses
  int last = -1;
  for (int k = 0; k < n; ++k) {
    if (!X_MB[k].IsFinite()) continue;
    path[k] = last < 0 ? 0 : path[last] + TranslationDistance(X_MB[last], X_MB[k]);
    last = k;
  }
  // Sweep over x: only poses within pair_max_distance in x can pair.
  std::vector<int> by_x;
  for (int k = 0; k < n; ++k) {
    if (X_MB[k].IsFinite()) by_x.push_back(k);
  }
  std::sort(by_x.begin(), by_x.end(), [&](int a, int b) { return X_MB[a].x < X_MB[b].x; });
  std::vector<OverlappingPair> pairs;
  for (size_t u = 0; u < by_x.size(); ++u) {
    for (size_t v = u + 1; v < by_x.size() && X_MB[by_x[v]].x - X_MB[by_x[u]].x <= o.pair_max_distance_m; ++v) {
      const int a = std::min(by_x[u], by_x[v]), b = std::max(by_x[u], by_x[v]);
      if (TranslationDistance(X_MB[a], X_MB[b]) > o.pair_max_distance_m ||
          RotationDistance(X_MB[a], X_MB[b]) > o.pair_max_turn_rad) {
        continue;
      }
      const Pose2 X_AC = (X_MB[a] * scans[a]->X_BS).Between(X_MB[b] * scans[b]->X_BS);
      if (Blocked(*scans[a], {X_AC.x, X_AC.y}, o.pair_blocked_m)) continue;
      const Pose2 X_CA = X_AC.Inverse();
      if (Blocked(*scans[b], {X_CA.x, X_CA.y}, o.pair_blocked_m)) continue;
      pairs.push_back({a, b, path[b] - path[a] >= o.loop_min_path_m});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const OverlappingPair& p, const OverlappingPair& q) {
    return p.a != q.a ? p.a < q.a : p.b < q.b;
  });
  return pairs;
}

Result<MapConsistency> EvaluateMapConsistency(const std::vector<const PolarScan*>& scans,
                                              const std::vector<Pose2>& X_MB, const std::vector<OverlappingPair>& pairs,
                                              const MapConsistencyOptions& o) {
  OM_RETURN_IF_ERROR(CheckScans(scans, X_MB, o));
  const int n = static_cast<int>(scans.size());
  std::vector<char> used(n, 0);
  for (const OverlappingPair& p : pairs) {
    if (p.a < 0 || p.b < 0 || p.a >= n || p.b >= n || p.a == p.b) {
      return InvalidArgument("map consistency: pair (" + std::to_string(p.a) + ", " + std::to_string(p.b) +
                             ") is not two of the " + std::to_string(n) + " scans");
    }
    used[p.a] = used[p.b] = 1;
  }
  std::vector<Surface> surfaces(n);
  ParallelFor(n, 0, [&](int k) {
    if (used[k]) surfaces[k] = MakeSurface(*scans[k]);
  });
  std::vector<PairConsistency> scored(pairs.size());
  std::vector<char> ok(pairs.size(), 0);
  ParallelFor(static_cast<int>(pairs.size()), 0, [&](int k) {
    const OverlappingPair& p = pairs[k];
    if (!X_MB[p.a].IsFinite() || !X_MB[p.b].IsFinite()) return;
    const Pose2 X_MA = X_MB[p.a] * scans[p.a]->X_BS, X_MC = X_MB[p.b] * scans[p.b]->X_BS;
    const Pose2 X_AC = X_MA.Between(X_MC);
    std::vector<double> d;
    ScoreInto(surfaces[p.b], surfaces[p.a], X_AC, o.max_point_distance_m, &d);
    ScoreInto(surfaces[p.a], surfaces[p.b], X_AC.Inverse(), o.max_point_distance_m, &d);
    if (static_cast<int>(d.size()) < o.min_points) return;
    const auto mid = d.begin() + d.size() / 2;
    std::nth_element(d.begin(), mid, d.end());
    scored[k] = {p.a, p.b, static_cast<int>(d.size()), *mid, p.loop};
    ok[k] = 1;
  });
  MapConsistency out;
  double sum = 0, loop_sum = 0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    if (!ok[k]) {
      ++out.pairs_left_out;
      continue;
    }
    out.pairs.push_back(scored[k]);
    sum += scored[k].median_m;
    if (scored[k].loop) {
      ++out.loop_pairs;
      loop_sum += scored[k].median_m;
    }
  }
  if (!out.pairs.empty()) out.mean_median_m = sum / out.pairs.size();
  if (out.loop_pairs > 0) out.loop_mean_median_m = loop_sum / out.loop_pairs;
  return out;
}

PlacedScans ReferenceScansAt(const EkfSlam& slam, const std::vector<TimedPose>& poses) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PlacedScans m;
  for (const ReferenceScan& r : slam.references()) {
    m.scans.push_back(&r.scan);
    m.stamp_s.push_back(r.stamp.seconds());
    const bool placed = r.node >= 0 && r.node < static_cast<int>(poses.size());
    m.X_MB.push_back(placed ? poses[r.node].pose : Pose2{nan, nan, nan});
  }
  return m;
}

Result<ReferenceConsistency> CompareWithReference(const EkfSlam& slam, const std::vector<TimedPose>& estimate,
                                                  const std::vector<TimedPose>& reference,
                                                  const MapConsistencyOptions& o, double max_dt_s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ReferenceConsistency c;
  c.estimate = ReferenceScansAt(slam, estimate);
  c.reference = c.estimate;
  const std::vector<int> paired = PairInTime(estimate, reference, max_dt_s);
  for (size_t k = 0; k < c.reference.X_MB.size(); ++k) {
    const int node = slam.references()[k].node;
    const bool placed = node >= 0 && node < static_cast<int>(estimate.size()) && paired[node] >= 0;
    c.reference.X_MB[k] = placed ? reference[paired[node]].pose : Pose2{nan, nan, nan};
  }
  OM_ASSIGN_OR_RETURN(const std::vector<OverlappingPair> pairs,
                      OverlappingScanPairs(c.reference.scans, c.reference.X_MB, o));
  c.pairs = static_cast<int>(pairs.size());
  OM_ASSIGN_OR_RETURN(c.at_estimate, EvaluateMapConsistency(c.estimate.scans, c.estimate.X_MB, pairs, o));
  OM_ASSIGN_OR_RETURN(c.at_reference, EvaluateMapConsistency(c.reference.scans, c.reference.X_MB, pairs, o));
  return c;
}

}  // namespace omnimerge::nav
