#include "worlds/route_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>

#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

struct Grid {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0, cell = 0.1;
  std::vector<float> clearance;  // m
  int Index(int i, int j) const { return j * nx + i; }
  Point2 Centre(int c) const { return {x0 + (c % nx + 0.5) * cell, y0 + (c / nx + 0.5) * cell}; }
  int CellOf(const Point2& p) const {
    const int i = static_cast<int>(std::floor((p.x - x0) / cell));
    const int j = static_cast<int>(std::floor((p.y - y0) / cell));
    return (i < 0 || j < 0 || i >= nx || j >= ny) ? -1 : Index(i, j);
  }
};

Grid BuildGrid(const World& world, const RoutePlannerOptions& o) {
  Grid g;
  const Bounds2 b = WorldBounds(world);
  g.cell = o.cell_m;
  g.x0 = b.min.x - 1;
  g.y0 = b.min.y - 1;
  g.nx = static_cast<int>(std::ceil((b.max.x - b.min.x + 2) / g.cell));
  g.ny = static_cast<int>(std::ceil((b.max.y - b.min.y + 2) / g.cell));
  g.clearance.assign(static_cast<size_t>(g.nx) * g.ny, static_cast<float>(o.max_clearance_m));
  const double r = o.max_clearance_m;
  for (double z : o.heights_m) {
    for (const Segment2& s : SliceAtHeight(world, z)) {
      const int i0 = std::max(0, static_cast<int>((std::min(s.a.x, s.b.x) - r - g.x0) / g.cell));
      const int i1 = std::min(g.nx - 1, static_cast<int>((std::max(s.a.x, s.b.x) + r - g.x0) / g.cell));
      const int j0 = std::max(0, static_cast<int>((std::min(s.a.y, s.b.y) - r - g.y0) / g.cell));
      const int j1 = std::min(g.ny - 1, static_cast<int>((std::max(s.a.y, s.b.y) + r - g.y0) / g.cell));
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) {
          float& c = g.clearance[g.Index(i, j)];
          c = std::min(c, static_cast<float>(DistanceToSegment(s, g.Centre(g.Index(i, j)))));
        }
      }
    }
  }
  return g;
}

// Dijkstra from `source` over free cells; cost per step = length * (1 + w / clearance).
void ShortestPaths(const Grid& g, const std::vector<char>& free, double weight, int source,
                   std::vector<double>* dist, std::vector<int>* parent) {
  dist->assign(g.clearance.size(), std::numeric_limits<double>::infinity());
  parent->assign(g.clearance.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  (*dist)[source] = 0;
  q.push({0, source});
  static constexpr int kDi[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!q.empty()) {
    const auto [d, c] = q.top();
    q.pop();
    if (d > (*dist)[c]) continue;
    const int i = c % g.nx, j = c / g.nx;
    for (int k = 0; k < 8; ++k) {
      const int ni = i + kDi[k], nj = j + kDj[k];
      if (ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
      const int n = g.Index(ni, nj);
      if (!free[n]) continue;
      const double len = (k < 4 ? 1.0 : std::numbers::sqrt2) * g.cell;
      const double nd = d + len * (1 + weight / std::max(1e-3f, g.clearance[n]));
      if (nd < (*dist)[n]) {
        (*dist)[n] = nd;
        (*parent)[n] = c;
        q.push({nd, n});
      }
    }
  }
}

// Ramer-Douglas-Peucker on a polyline.
void Simplify(const std::vector<Point2>& p, size_t a, size_t b, double eps, std::vector<Point2>* out) {
  double worst = -1;
  size_t at = a;
  const Segment2 s{p[a], p[b]};
  for (size_t k = a + 1; k < b; ++k) {
    const double d = DistanceToSegment(s, p[k]);
    if (d > worst) { worst = d; at = k; }
  }
  if (worst > eps) {
    Simplify(p, a, at, eps, out);
    Simplify(p, at, b, eps, out);
  } else {
    out->push_back(p[b]);
  }
}

}  // namespace

Status RoutePlannerOptions::Validate() const {
  if (!(cell_m > 0.01 && cell_m <= 1)) return InvalidArgument("route planner cell must be in (0.01, 1] m");
  if (!(robot_radius_m > 0) || !(margin_m >= 0)) return InvalidArgument("route planner radius must be > 0, margin >= 0");
  if (!(max_clearance_m > robot_radius_m + margin_m)) {
    return InvalidArgument("route planner max_clearance must exceed robot_radius + margin");
  }
  if (!(clearance_weight_m >= 0) || !(waypoint_spacing_m > cell_m)) {
    return InvalidArgument("route planner clearance_weight must be >= 0 and waypoint_spacing > cell");
  }
  if (heights_m.empty()) return InvalidArgument("route planner needs at least one collision height");
  return Status::Ok();
}

double PolylineLength(const std::vector<Point2>& p) {
  double s = 0;
  for (size_t i = 1; i < p.size(); ++i) s += std::hypot(p[i].x - p[i - 1].x, p[i].y - p[i - 1].y);
  return s;
}

Pose2 PointAlong(const std::vector<Point2>& p, double s) {
  if (p.empty()) return {};
  if (p.size() == 1) return {p[0].x, p[0].y, 0};
  for (size_t i = 1; i < p.size(); ++i) {
    const double len = std::hypot(p[i].x - p[i - 1].x, p[i].y - p[i - 1].y);
    if (s <= len || i + 1 == p.size()) {
      const double t = len > 0 ? std::clamp(s / len, 0.0, 1.0) : 0.0;
      return {p[i - 1].x + t * (p[i].x - p[i - 1].x), p[i - 1].y + t * (p[i].y - p[i - 1].y),
              std::atan2(p[i].y - p[i - 1].y, p[i].x - p[i - 1].x)};
    }
    s -= len;
  }
  return {};
}

std::vector<Point2> SubPolyline(const std::vector<Point2>& p, double s0, double s1) {
  std::vector<Point2> out;
  if (p.empty() || s1 < s0) return out;
  const Pose2 a = PointAlong(p, s0);
  out.push_back({a.x, a.y});
  double s = 0;
  for (size_t i = 1; i < p.size(); ++i) {
    s += std::hypot(p[i].x - p[i - 1].x, p[i].y - p[i - 1].y);
    if (s > s0 && s < s1) out.push_back(p[i]);
  }
  const Pose2 b = PointAlong(p, s1);
  out.push_back({b.x, b.y});
  return out;
}

Result<Tour> PlanTour(const World& world, const Point2& start, const RoutePlannerOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  const Grid g = BuildGrid(world, o);
  const double need = o.robot_radius_m + o.margin_m;
  std::vector<char> free(g.clearance.size());
  for (size_t c = 0; c < free.size(); ++c) free[c] = g.clearance[c] >= need;
  int here = g.CellOf(start);
  if (here < 0 || !free[here]) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "route start (%.2f, %.2f) m is not free: it needs %.2f m of clearance",
                  start.x, start.y, need);
    return FailedPrecondition(buf);
  }
  std::vector<double> dist;
  std::vector<int> parent;
  ShortestPaths(g, free, o.clearance_weight_m, here, &dist, &parent);
  // Each region's representative: its reachable free cell of largest clearance.
  Tour tour;
  std::vector<std::pair<std::string, int>> targets;
  for (const Region& r : world.regions) {
    int best = -1;
    for (size_t c = 0; c < free.size(); ++c) {
      if (!std::isfinite(dist[c]) || !PointInPolygon(r.polygon, g.Centre(static_cast<int>(c)))) continue;
      if (best < 0 || g.clearance[c] > g.clearance[best]) best = static_cast<int>(c);
    }
    if (best < 0) {
      tour.unreachable.push_back(r.name);
    } else {
      targets.emplace_back(r.name, best);
    }
  }
  std::vector<Point2> cells{start};
  while (!targets.empty()) {
    size_t pick = 0;
    for (size_t t = 1; t < targets.size(); ++t) {
      if (dist[targets[t].second] < dist[targets[pick].second]) pick = t;
    }
    const int goal = targets[pick].second;
    std::vector<Point2> leg;
    for (int c = goal; c != here && c >= 0; c = parent[c]) leg.push_back(g.Centre(c));
    std::reverse(leg.begin(), leg.end());
    cells.insert(cells.end(), leg.begin(), leg.end());
    tour.regions.push_back(targets[pick].first);
    targets.erase(targets.begin() + static_cast<long>(pick));
    here = goal;
    ShortestPaths(g, free, o.clearance_weight_m, here, &dist, &parent);
  }
  // Thin: corners kept (RDP), long straight stretches subdivided.
  std::vector<Point2> corners{cells.front()};
  if (cells.size() > 1) Simplify(cells, 0, cells.size() - 1, o.cell_m, &corners);
  tour.waypoints.push_back(corners.front());
  for (size_t i = 1; i < corners.size(); ++i) {
    const Point2 a = corners[i - 1], b = corners[i];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const int parts = std::max(1, static_cast<int>(std::ceil(len / o.waypoint_spacing_m)));
    for (int k = 1; k <= parts; ++k) {
      const double t = static_cast<double>(k) / parts;
      tour.waypoints.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)});
    }
  }
  tour.length_m = PolylineLength(tour.waypoints);
  return tour;
}

}  // namespace omnimerge::worlds
