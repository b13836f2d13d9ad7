#include "nav/slam/turn_scale.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace omnimerge::nav {

Status TurnScaleOptions::Validate() const {
  if (!(chunk_rad > 0) || !std::isfinite(chunk_rad)) return InvalidArgument("turn_scale: chunk must be > 0");
  if (max_chunk_steps < 1) return InvalidArgument("turn_scale: max_chunk_steps must be >= 1");
  if (window < 1 || min_samples < 1 || min_samples > window) {
    return InvalidArgument("turn_scale: need 1 <= min_samples <= window");
  }
  if (!(outlier_ratio > 0) || !std::isfinite(outlier_ratio)) {
    return InvalidArgument("turn_scale: outlier_ratio must be > 0");
  }
  if (!(min_scale > 0 && min_scale < 1 && max_scale > 1) || !std::isfinite(max_scale)) {
    return InvalidArgument("turn_scale: need 0 < min_scale < 1 < max_scale");
  }
  return Status::Ok();
}

void TurnScaleEstimator::Add(double odometry_turn_rad, double measured_turn_rad) {
  if (!std::isfinite(odometry_turn_rad) || !std::isfinite(measured_turn_rad)) {
    Break();
    return;
  }
  chunk_odometry_ += odometry_turn_rad;
  chunk_measured_ += measured_turn_rad;
  ++chunk_steps_;
  if (!(std::abs(chunk_odometry_) >= options_.chunk_rad)) {
    if (chunk_steps_ >= options_.max_chunk_steps) Break();
    return;
  }
  chunks_.push_back({chunk_odometry_, chunk_measured_});
  Break();
  if (static_cast<int>(chunks_.size()) > options_.window) chunks_.pop_front();
  calibrated_ = false;
  scale_ = 1;
  if (static_cast<int>(chunks_.size()) < options_.min_samples) return;
  // The weighted median: the first ratio, in order, at which half the weight is reached.
  std::vector<Chunk> sorted(chunks_.begin(), chunks_.end());
  std::sort(sorted.begin(), sorted.end(),
            [](const Chunk& a, const Chunk& b) { return a.measured / a.odometry < b.measured / b.odometry; });
  double total = 0;
  for (const Chunk& c : sorted) total += c.odometry * c.odometry;
  double below = 0, median = 0;
  for (const Chunk& c : sorted) {
    below += c.odometry * c.odometry;
    median = c.measured / c.odometry;
    if (below >= 0.5 * total) break;
  }
  // The turns summed over the chunks within outlier_ratio of it.
  double measured = 0, odometry = 0;
  for (const Chunk& c : sorted) {
    if (std::abs(c.measured / c.odometry - median) > options_.outlier_ratio) continue;
    const double sign = c.odometry > 0 ? 1 : -1;
    measured += sign * c.measured;
    odometry += sign * c.odometry;
  }
  const double k = measured / odometry;
  if (k >= options_.min_scale && k <= options_.max_scale) {
    scale_ = k;
    calibrated_ = true;
  }
}

}  // namespace omnimerge::nav
