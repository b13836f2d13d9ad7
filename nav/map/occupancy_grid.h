// Occupancy grid built from reference scans at their poses: log-odds with
// ray tracing (free along each beam, occupied at its end), the map picture of
// a saved map, and the map-quality measure of Birk & Carpin (2006).
#pragma once

#include <cstdint>
#include <vector>

#include "robot/measurements.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct GridOptions {
  double resolution_m = 0.05;    // m per cell
  double margin_m = 1.0;         // m of empty border around the data
  double max_range_m = 4.0;      // m; longer beams are cut (free up to here)
  float log_odds_hit = 0.9f;     // added at a beam end
  float log_odds_miss = -0.4f;   // added along a beam
  float log_odds_clamp = 6.0f;   // |log-odds| bound
  Status Validate() const;
};

class OccupancyGrid {
 public:
  enum class Cell : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

  // An empty grid covering [min_x, max_x] x [min_y, max_y] (m, map frame).
  OccupancyGrid(double min_x, double min_y, double max_x, double max_y, const GridOptions& o);

  // A grid sized to hold every scan taken at X_MB (base pose in map frame M).
  static OccupancyGrid FromScans(const std::vector<Pose2>& X_MB,
                                 const std::vector<LaserScan>& scans, const GridOptions& o);

  void Insert(const Pose2& X_MB, const LaserScan& scan);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return options_.resolution_m; }
  double min_x() const { return min_x_; }
  double min_y() const { return min_y_; }
  double max_range() const { return options_.max_range_m; }
  Cell At(int col, int row) const;  // row 0 = min_y
  Cell AtPoint(double x, double y) const;  // unknown outside
  float LogOdds(int col, int row) const { return log_odds_[Index(col, row)]; }
  // Greyscale picture, north up: black occupied, white free, grey unknown.
  std::vector<uint8_t> ToImage() const;  // width * height bytes, row-major

 private:
  int Index(int col, int row) const { return row * width_ + col; }
  bool ToCell(double x, double y, int* col, int* row) const;
  void Add(int col, int row, float delta);

  GridOptions options_;
  double min_x_, min_y_;
  int width_, height_;
  std::vector<float> log_odds_;
};

// Birk & Carpin acceptance index between two grids in the same frame:
// agr = cells where both are occupied or both free, dis = cells where one is
// occupied and the other free (unknown cells count for neither);
// omega = agr / (agr + dis) in [0, 1] (1 for identical maps). Cells are
// compared at the points of `a`'s grid.
struct MapAgreement {
  int64_t agree = 0;
  int64_t disagree = 0;
  double acceptance_index = 0;  // omega
};
MapAgreement CompareGrids(const OccupancyGrid& a, const OccupancyGrid& b);

// How scans from another map agree with `grid` once posed in its frame
// (X_MB: their base poses in the grid's frame M), read as the
// scan-correlation evidence of seed 002 at the level of cells: a beam end
// (range within the grid's max_range) on a cell the grid knows counts as an
// occupied hit when an occupied cell lies within one cell of it (the grid's
// own discretisation), else as a free hit, a contradiction (the grid saw
// through that spot). contradiction = free / (free + occupied), 0 when no
// beam end lands on known space.
struct MapConsistency {
  int64_t occupied_hits = 0;
  int64_t free_hits = 0;
  double contradiction = 0;
};
MapConsistency CheckMapConsistency(const OccupancyGrid& grid, const std::vector<Pose2>& X_MB,
                                   const std::vector<LaserScan>& scans);

}  // namespace omnimerge::nav
