#include "nav/map/occupancy_grid.h"

#include <algorithm>
#include <cmath>

namespace omnimerge::nav {

Status GridOptions::Validate() const {
  if (!(resolution_m > 0.001 && resolution_m < 10)) return InvalidArgument("grid resolution_m must be in (0.001, 10)");
  if (!(margin_m >= 0) || !(max_range_m > 0)) return InvalidArgument("grid margin_m >= 0 and max_range_m > 0 required");
  if (!(log_odds_hit > 0) || !(log_odds_miss < 0) || !(log_odds_clamp > 0)) {
    return InvalidArgument("grid log-odds: hit > 0, miss < 0, clamp > 0 required");
  }
  return Status::Ok();
}

OccupancyGrid::OccupancyGrid(double min_x, double min_y, double max_x, double max_y,
                             const GridOptions& o)
    : options_(o), min_x_(min_x - o.margin_m), min_y_(min_y - o.margin_m) {
  width_ = std::max(1, static_cast<int>(std::ceil((max_x - min_x + 2 * o.margin_m) / o.resolution_m)));
  height_ = std::max(1, static_cast<int>(std::ceil((max_y - min_y + 2 * o.margin_m) / o.resolution_m)));
  log_odds_.assign(static_cast<size_t>(width_) * height_, 0.f);
}

OccupancyGrid OccupancyGrid::FromScans(const std::vector<Pose2>& X_MB,
                                       const std::vector<LaserScan>& scans, const GridOptions& o) {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  for (size_t i = 0; i < X_MB.size(); ++i) {
    const double reach = o.max_range_m + 0.5;
    if (i == 0) {
      min_x = max_x = X_MB[i].x;
      min_y = max_y = X_MB[i].y;
    }
    min_x = std::min(min_x, X_MB[i].x - reach);
    max_x = std::max(max_x, X_MB[i].x + reach);
    min_y = std::min(min_y, X_MB[i].y - reach);
    max_y = std::max(max_y, X_MB[i].y + reach);
  }
  OccupancyGrid grid(min_x, min_y, max_x, max_y, o);
  for (size_t i = 0; i < X_MB.size() && i < scans.size(); ++i) grid.Insert(X_MB[i], scans[i]);
  return grid;
}

bool OccupancyGrid::ToCell(double x, double y, int* col, int* row) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return false;
  *col = static_cast<int>(std::floor((x - min_x_) / options_.resolution_m));
  *row = static_cast<int>(std::floor((y - min_y_) / options_.resolution_m));
  return *col >= 0 && *row >= 0 && *col < width_ && *row < height_;
}

void OccupancyGrid::Add(int col, int row, float delta) {
  float& v = log_odds_[Index(col, row)];
  v = std::clamp(v + delta, -options_.log_odds_clamp, options_.log_odds_clamp);
}

void OccupancyGrid::Insert(const Pose2& X_MB, const LaserScan& scan) {
  if (!X_MB.IsFinite()) return;
  const Pose2 X_ML = X_MB * scan.X_BL;
  int c0, r0;
  if (!ToCell(X_ML.x, X_ML.y, &c0, &r0)) return;
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const float r = scan.ranges[i];
    if (std::isnan(r)) continue;
    const bool hit = std::isfinite(r) && r <= options_.max_range_m;
    const double len = hit ? r : std::min<double>(options_.max_range_m, scan.range_max);
    const double a = scan.BeamAngle(i);
    const Point2 end = X_ML * Point2{len * std::cos(a), len * std::sin(a)};
    int c1, r1;
    // Bresenham from the laser to the end cell; free cells before the end.
    const double fc = (end.x - min_x_) / options_.resolution_m, fr = (end.y - min_y_) / options_.resolution_m;
    c1 = static_cast<int>(std::floor(fc));
    r1 = static_cast<int>(std::floor(fr));
    int dc = std::abs(c1 - c0), dr = -std::abs(r1 - r0);
    const int sc = c0 < c1 ? 1 : -1, sr = r0 < r1 ? 1 : -1;
    int err = dc + dr, c = c0, rr = r0;
    while (!(c == c1 && rr == r1)) {
      if (c >= 0 && rr >= 0 && c < width_ && rr < height_) Add(c, rr, options_.log_odds_miss);
      const int e2 = 2 * err;
      if (e2 >= dr) { err += dr; c += sc; }
      if (e2 <= dc) { err += dc; rr += sr; }
    }
    if (hit && c1 >= 0 && r1 >= 0 && c1 < width_ && r1 < height_) Add(c1, r1, options_.log_odds_hit);
  }
}

OccupancyGrid::Cell OccupancyGrid::At(int col, int row) const {
  const float v = log_odds_[Index(col, row)];
  if (v > 0.5f) return Cell::kOccupied;
  if (v < -0.5f) return Cell::kFree;
  return Cell::kUnknown;
}

OccupancyGrid::Cell OccupancyGrid::AtPoint(double x, double y) const {
  int c, r;
  return ToCell(x, y, &c, &r) ? At(c, r) : Cell::kUnknown;
}

std::vector<uint8_t> OccupancyGrid::ToImage() const {
  std::vector<uint8_t> img(static_cast<size_t>(width_) * height_);
  for (int r = 0; r < height_; ++r) {
    for (int c = 0; c < width_; ++c) {
      const Cell cell = At(c, r);
      img[static_cast<size_t>(height_ - 1 - r) * width_ + c] =
          cell == Cell::kOccupied ? 0 : cell == Cell::kFree ? 255 : 200;
    }
  }
  return img;
}

MapAgreement CompareGrids(const OccupancyGrid& a, const OccupancyGrid& b) {
  MapAgreement m;
  for (int r = 0; r < a.height(); ++r) {
    for (int c = 0; c < a.width(); ++c) {
      const OccupancyGrid::Cell ca = a.At(c, r);
      if (ca == OccupancyGrid::Cell::kUnknown) continue;
      const double x = a.min_x() + (c + 0.5) * a.resolution();
      const double y = a.min_y() + (r + 0.5) * a.resolution();
      const OccupancyGrid::Cell cb = b.AtPoint(x, y);
      if (cb == OccupancyGrid::Cell::kUnknown) continue;
      (ca == cb ? m.agree : m.disagree) += 1;
    }
  }
  const int64_t total = m.agree + m.disagree;
  m.acceptance_index = total > 0 ? static_cast<double>(m.agree) / static_cast<double>(total) : 0.0;
  return m;
}

MapConsistency CheckMapConsistency(const OccupancyGrid& grid, const std::vector<Pose2>& X_MB,
                                   const std::vector<LaserScan>& scans) {
  MapConsistency m;
  const double res = grid.resolution();
  for (size_t k = 0; k < scans.size() && k < X_MB.size(); ++k) {
    const LaserScan& scan = scans[k];
    if (!X_MB[k].IsFinite()) continue;
    const Pose2 X_ML = X_MB[k] * scan.X_BL;
    for (size_t i = 0; i < scan.ranges.size(); ++i) {
      const float r = scan.ranges[i];
      if (!std::isfinite(r) || r > grid.max_range()) continue;
      const double a = scan.BeamAngle(i);
      const Point2 end = X_ML * Point2{r * std::cos(a), r * std::sin(a)};
      const int c = static_cast<int>(std::floor((end.x - grid.min_x()) / res));
      const int row = static_cast<int>(std::floor((end.y - grid.min_y()) / res));
      if (c < 0 || row < 0 || c >= grid.width() || row >= grid.height()) continue;
      if (grid.At(c, row) == OccupancyGrid::Cell::kUnknown) continue;
      bool occupied = false;
      for (int dr = -1; dr <= 1 && !occupied; ++dr) {
        for (int dc = -1; dc <= 1 && !occupied; ++dc) {
          const int cc = c + dc, rr = row + dr;
          occupied = cc >= 0 && rr >= 0 && cc < grid.width() && rr < grid.height() &&
                     grid.At(cc, rr) == OccupancyGrid::Cell::kOccupied;
        }
      }
      (occupied ? m.occupied_hits : m.free_hits) += 1;
    }
  }
  const int64_t total = m.occupied_hits + m.free_hits;
  m.contradiction = total > 0 ? static_cast<double>(m.free_hits) / static_cast<double>(total) : 0.0;
  return m;
}

}  // namespace omnimerge::nav
