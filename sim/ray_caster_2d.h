// Exact 2D ray casting against the world's slice at the laser plane.
//
// The slice is a set of line segments (worlds::SliceAtHeight). SegmentGrid
// buckets them in a uniform grid (the spatial index) and answers
//   - CastRay: one ray, walked cell by cell (Amanatides & Woo 1987 DDA),
//   - CastFan: a laser sweep of n beams from one origin. It gathers the
//     segments of the cells within max_range once, then rasterises each
//     segment into the beams its angular extent covers (+-1 beam of margin,
//     every candidate confirmed by an exact ray/segment intersection), so the
//     cost is O(segments near the laser + beams x depth complexity) instead of
//     O(beams x cells walked).
// Both return the exact first intersection (double precision, no sampling):
// distance along the ray and the index of the segment hit.
//
// Frame: whatever frame the segments are in (W for the simulator), metres.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "robot/pose2.h"
#include "worlds/world_mesh.h"

namespace omnimerge::sim {

struct RayHit {
  double distance = std::numeric_limits<double>::infinity();  // m; +inf = nothing within max
  int32_t segment = -1;  // index of the segment hit, -1 = none
  bool hit() const { return segment >= 0; }
};

// Unit beam directions of a fan in its own frame (beam k at angle_min + k * inc).
struct FanTable {
  double angle_min = 0;        // rad
  double angle_increment = 0;  // rad (> 0)
  std::vector<double> cos_k, sin_k;
  FanTable() = default;
  FanTable(double angle_min, double angle_increment, int beams);
  int size() const { return static_cast<int>(cos_k.size()); }
};

struct GridOptions {
  double cell_size_m = 0.5;  // m, edge of one grid cell
  // Skip segments seen from behind. Valid when every segment is oriented with
  // the solid on its left (worlds::Segment2's convention) and rays start in
  // free space: a ray then always meets a front face first.
  bool cull_back_faces = false;
};

class SegmentGrid {
 public:
  SegmentGrid() = default;
  explicit SegmentGrid(std::vector<worlds::Segment2> segments, const GridOptions& options = {});

  // First hit of the ray origin + t * (cos heading, sin heading), 0 < t <= max_range.
  RayHit CastRay(const Point2& origin, double heading_rad, double max_range_m) const;

  // Reusable per-caller buffers (CastFan is const and thread-compatible).
  struct Scratch {
    std::vector<uint32_t> stamp;  // per segment: last fan that visited it
    uint32_t epoch = 0;
    std::vector<uint32_t> candidates;
  };
  // Casts the fan whose frame F has its origin at X_WF.(x, y) and heading
  // X_WF.theta; out[k] is beam k's first hit within max_range.
  void CastFan(const Pose2& X_WF, const FanTable& fan, double max_range_m, Scratch* scratch,
               std::vector<RayHit>* out) const;

  // The reference: every beam against every segment (the benchmark baseline
  // and the tests' oracle).
  RayHit CastRayBruteForce(const Point2& origin, double heading_rad, double max_range_m) const;

  const std::vector<worlds::Segment2>& segments() const { return segments_; }
  size_t size() const { return segments_.size(); }
  // |cos| of the angle between a ray of heading `heading_rad` and segment i's
  // normal (1 = head-on, 0 = grazing).
  double IncidenceCos(int32_t segment, double heading_rad) const;

 private:
  struct Seg {  // a, and e = b - a
    double ax, ay, ex, ey;
  };
  int CellX(double x) const;
  int CellY(double y) const;

  std::vector<worlds::Segment2> segments_;
  std::vector<Seg> seg_;
  double cell_ = 0.5, min_x_ = 0, min_y_ = 0;
  bool cull_ = false;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR, nx*ny + 1 entries
  std::vector<uint32_t> cell_items_;
};

}  // namespace omnimerge::sim
