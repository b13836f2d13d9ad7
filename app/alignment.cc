#include "app/alignment.h"

#include <cmath>

namespace omnimerge::app {

// Least-squares rigid transform X_WM with X_WM * est[i] ~ gt[i] (2D Umeyama).
Pose2 AlignRigid(const std::vector<Point2>& est, const std::vector<Point2>& gt) {
  if (est.empty()) return {};
  Point2 me{0, 0}, mg{0, 0};
  for (size_t i = 0; i < est.size(); ++i) {
    me.x += est[i].x; me.y += est[i].y; mg.x += gt[i].x; mg.y += gt[i].y;
  }
  const double n = static_cast<double>(est.size());
  me.x /= n; me.y /= n; mg.x /= n; mg.y /= n;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double ax = est[i].x - me.x, ay = est[i].y - me.y, bx = gt[i].x - mg.x, by = gt[i].y - mg.y;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  const double th = est.size() > 1 ? std::atan2(sxy, sxx) : 0.0;
  const double c = std::cos(th), s = std::sin(th);
  return {mg.x - (c * me.x - s * me.y), mg.y - (s * me.x + c * me.y), th};
}

// RMS distance (m) between X_WM * est[i] and gt[i] for the aligning X_WM.
double AlignedRms(const std::vector<Point2>& est, const std::vector<Point2>& gt, Pose2* X_WM_out) {
  const Pose2 X_WM = AlignRigid(est, gt);
  if (X_WM_out) *X_WM_out = X_WM;
  double sq = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const Point2 p = X_WM * est[i];
    sq += (p.x - gt[i].x) * (p.x - gt[i].x) + (p.y - gt[i].y) * (p.y - gt[i].y);
  }
  return est.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(est.size()));
}

}  // namespace omnimerge::app
