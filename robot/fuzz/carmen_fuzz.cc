// libFuzzer target: the CARMEN log reader (robot/carmen_log.h) on arbitrary
// text. Whatever the lines hold, every record it returns must be what the
// rest of the program may assume of a scan or an odometry message: finite
// stamps in order, no NaN range, a positive finite beam increment, finite
// poses. Build and run with `make fuzz` (clang).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include "robot/carmen_log.h"
#include "robot/fuzz/fuzz_file.h"

namespace {

bool Finite(const omnimerge::Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

void Check(const omnimerge::CarmenLog& log) {
  double last = -INFINITY;
  for (const auto& record : log.records) {
    const double t = record.stamp().seconds();
    if (!std::isfinite(t) || t < last) __builtin_trap();
    last = t;
    if (const auto* scan = std::get_if<omnimerge::LaserScan>(&record.data)) {
      if (!(scan->angle_increment > 0) || !std::isfinite(scan->angle_increment) ||
          !std::isfinite(scan->angle_min) || !Finite(scan->X_BL) || scan->ranges.empty()) {
        __builtin_trap();
      }
      for (float r : scan->ranges) {
        if (std::isnan(r) || r < 0) __builtin_trap();
      }
    } else if (const auto* odom = std::get_if<omnimerge::Odometry>(&record.data)) {
      if (!Finite(odom->X_OB) || !std::isfinite(odom->left_m) || !std::isfinite(odom->right_m)) {
        __builtin_trap();
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = omnimerge::fuzz::ScratchPath(".log");
  if (!omnimerge::fuzz::WriteScratch(path, {reinterpret_cast<const char*>(data), size})) return 0;
  auto log = omnimerge::ReadCarmenLog(path);
  if (log.ok()) Check(*log);
  auto without_odom = omnimerge::ReadCarmenLog(path, {.read_rear = false, .odom_lines = false});
  if (without_odom.ok()) Check(*without_odom);
  return 0;
}
