#include "robot/measurements.h"

namespace omnimerge {

std::string ScanContentProblem(const LaserScan& s) {
  if (!s.X_BL.IsFinite() || !std::isfinite(s.angle_min) || !std::isfinite(s.angle_increment) ||
      std::isnan(s.range_min) || std::isnan(s.range_max)) {
    return "scan geometry (X_BL, angle_min, angle_increment, range limits) is not finite";
  }
  if (!std::isfinite(s.time_increment) || s.time_increment < 0) {
    return "scan time_increment " + std::to_string(s.time_increment) + " s is not finite and >= 0";
  }
  for (size_t i = 0; i < s.ranges.size(); ++i) {
    if (std::isnan(s.ranges[i]) || s.ranges[i] < 0) return "scan range " + std::to_string(i) + " is NaN or negative";
  }
  return "";
}

}  // namespace omnimerge
