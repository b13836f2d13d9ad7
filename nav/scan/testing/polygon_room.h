// Test and benchmark helper, not library code (header-only, never compiled into
// omnimerge::nav): an analytic 2-D world of line segments and a seeded laser
// ray caster, so scan matching and SLAM can be checked against exact ground
// truth without the simulator.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "nav/scan/polar_scan.h"
#include "robot/measurements.h"

namespace omnimerge::nav::testing {

struct Wall {
  Point2 a, b;  // m, in world W
};

struct PolygonRoom {
  std::vector<Wall> walls;

  void AddBox(double cx, double cy, double hx, double hy, double yaw = 0) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    Point2 p[4];
    const double dx[4] = {-hx, hx, hx, -hx}, dy[4] = {-hy, -hy, hy, hy};
    for (int k = 0; k < 4; ++k) p[k] = {cx + c * dx[k] - s * dy[k], cy + s * dx[k] + c * dy[k]};
    for (int k = 0; k < 4; ++k) walls.push_back({p[k], p[(k + 1) % 4]});
  }
  void AddPolyline(const std::vector<Point2>& pts, bool closed) {
    for (size_t k = 0; k + 1 < pts.size(); ++k) walls.push_back({pts[k], pts[k + 1]});
    if (closed && pts.size() > 2) walls.push_back({pts.back(), pts.front()});
  }

  // Range from p along direction angle a (rad, W) to the nearest wall; +inf if none.
  double Cast(const Point2& p, double a) const {
    const double ux = std::cos(a), uy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const Wall& w : walls) {
      const double ex = w.b.x - w.a.x, ey = w.b.y - w.a.y;
      const double den = ux * ey - uy * ex;
      if (std::abs(den) < 1e-12) continue;
      const double qx = w.a.x - p.x, qy = w.a.y - p.y;
      const double t = (qx * ey - qy * ex) / den;   // along the ray
      const double s = (qx * uy - qy * ux) / den;   // along the wall
      if (t > 1e-9 && s >= 0 && s <= 1 && t < best) best = t;
    }
    return best;
  }
};

// A rectangular room with a few random boxes and an alcove, seeded.
inline PolygonRoom RandomRoom(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  PolygonRoom room;
  const double w = 4 + 3 * U(rng), h = 3.5 + 2 * U(rng);  // m; the 4 m URG sees 3+ walls
  const double ax = -w / 2 + 1 + (w - 3) * U(rng);  // alcove in the top wall
  room.AddPolyline({{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {ax + 1.0, h / 2},
                    {ax + 1.0, h / 2 + 0.8}, {ax, h / 2 + 0.8}, {ax, h / 2}, {-w / 2, h / 2}},
                   true);
  const int boxes = 3 + static_cast<int>(3 * U(rng));
  for (int k = 0; k < boxes; ++k) {
    double cx, cy;
    do {  // keep the middle (where scans are taken) free
      cx = (U(rng) - 0.5) * (w - 0.8);
      cy = (U(rng) - 0.5) * (h - 0.8);
    } while (std::hypot(cx, cy) < 1.2);
    room.AddBox(cx, cy, 0.1 + 0.3 * U(rng), 0.1 + 0.3 * U(rng), U(rng) * std::numbers::pi);
  }
  return room;
}

// A featureless straight corridor along x: walls at y = +-width/2 from
// x = -length/2 to length/2, closed at both ends.
inline PolygonRoom Corridor(double length, double width) {
  PolygonRoom room;
  room.AddPolyline({{-length / 2, -width / 2}, {length / 2, -width / 2}, {length / 2, width / 2},
                    {-length / 2, width / 2}},
                   true);
  return room;
}

// A 40 m corridor along x, 2 m wide, with a 0.4 m deep door recess every
// `period` m on one side: seen from x and from x + period it looks the same.
inline PolygonRoom DoorCorridor(double period) {
  PolygonRoom room;
  std::vector<Point2> wall{{-20, 1}};
  for (double x = -20 + period / 2; x < 20; x += period) {
    wall.insert(wall.end(), {{x - 0.4, 1}, {x - 0.4, 1.4}, {x + 0.4, 1.4}, {x + 0.4, 1}});
  }
  wall.push_back({20, 1});
  room.AddPolyline(wall, false);
  room.walls.push_back({{-20, -1}, {20, -1}});
  return room;
}

struct LaserModel {
  int beams = 682;                        // URG-04LX: 682 beams over 240 degrees
  double angle_min = -2.0943951;          // rad
  double angle_increment = 0.0061359;     // rad
  double range_min = 0.02;                // m
  double range_max = 4.0;                 // m
  double sigma = 0.01;                    // m, Gaussian range noise
  double time_increment = 0;              // s per beam (URG-04LX: 0.1 / 1024); 0 = one instant
  Pose2 X_BL;                             // mounting pose
};

inline LaserModel UrgFront() { return LaserModel{.X_BL = {0.17, 0, 0}}; }
inline LaserModel UrgRear() { return LaserModel{.X_BL = {-0.17, 0, std::numbers::pi}}; }

// A scan of `room` from base pose X_WB with seeded noise; with a `motion`
// (and m.time_increment > 0) a sweeping scan: beam i is cast from the base at
// X_WB motion.X_BBt(i time_increment) (motion.X_BB0 ignored), X_WB being the
// base at the stamp.
inline LaserScan CastScan(const PolygonRoom& room, const Pose2& X_WB, const LaserModel& m,
                          std::mt19937& rng, const ScanMotion& motion = {}) {
  std::normal_distribution<double> N(0, m.sigma);
  ScanMotion sweep = motion;
  sweep.X_BB0 = Pose2::Identity();
  LaserScan s;
  s.time_increment = static_cast<float>(m.time_increment);
  s.X_BL = m.X_BL;
  s.angle_min = static_cast<float>(m.angle_min);
  s.angle_increment = static_cast<float>(m.angle_increment);
  s.range_min = static_cast<float>(m.range_min);
  s.range_max = static_cast<float>(m.range_max);
  s.ranges.resize(m.beams);
  for (int i = 0; i < m.beams; ++i) {
    const Pose2 X_WL = X_WB * sweep.X_BBt(s.BeamTime(i)) * m.X_BL;
    const double r = room.Cast({X_WL.x, X_WL.y}, X_WL.theta + s.BeamAngle(i));
    const double noisy = r + (m.sigma > 0 ? N(rng) : 0.0);
    s.ranges[i] = (std::isfinite(r) && r <= m.range_max && noisy >= m.range_min)
                      ? static_cast<float>(noisy)
                      : LaserScan::kNoReturn;
  }
  return s;
}

// One 360-degree scan about the base (CombineScans) from the front and rear
// URG-04LX at X_WB, both with range limit `range_max_m`; front cast first.
inline PolarScan CastCombinedScan(const PolygonRoom& room, const Pose2& X_WB, std::mt19937& rng,
                                  double range_max_m = 4.0) {
  LaserModel front = UrgFront(), rear = UrgRear();
  front.range_max = rear.range_max = range_max_m;
  const LaserScan f = CastScan(room, X_WB, front, rng);
  const LaserScan r = CastScan(room, X_WB, rear, rng);
  return CombineScans({&f, &r}).value();
}

// One pair of the PSM benchmark (`omnimerge bench psm`, bench/psm_bench.cc):
// a random room, a reference pose, and the current pose up to 0.5 m and 20
// degrees from it; scans of the front URG alone (682 beams) or of both
// combined (1364 bins). Draws from `rng` in a fixed order, so a seed gives the
// same pairs everywhere.
struct ScanPair {
  PolarScan ref, cur;
  Pose2 X_RC;  // true pose of cur's base in ref's base
};
inline ScanPair RandomScanPair(std::mt19937& rng, bool combined) {
  std::uniform_real_distribution<double> U(-1, 1);
  const PolygonRoom room = RandomRoom(rng);
  const Pose2 X_WR{0.3 * U(rng), 0.3 * U(rng), std::numbers::pi * U(rng)};
  const double d = 0.5 * std::abs(U(rng)), dir = std::numbers::pi * U(rng);
  const Pose2 X_RC{d * std::cos(dir), d * std::sin(dir), 20 * std::numbers::pi / 180 * U(rng)};
  auto scan_at = [&](const Pose2& X_WB) {
    const LaserScan f = CastScan(room, X_WB, UrgFront(), rng);
    if (!combined) return PrepareScan(f).value();
    const LaserScan r = CastScan(room, X_WB, UrgRear(), rng);
    return CombineScans({&f, &r}).value();
  };
  PolarScan ref = scan_at(X_WR);
  PolarScan cur = scan_at(X_WR * X_RC);
  return {std::move(ref), std::move(cur), X_RC};
}

}  // namespace omnimerge::nav::testing
