// libFuzzer target: the CARMEN log reader (robot/carmen_log.h) on arbitrary
// text. Whatever the lines hold, every record it returns must be what the
// rest of the program may assume of a scan or an odometry message: stamps in
// order, no NaN range, a positive finite beam increment, finite
// poses. Build and run with `make fuzz` (clang).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include "robot/carmen_log.h"
#include "robot/fuzz/fuzz_file.h"

namespace {

void Check(const omnimerge::CarmenLog& log) {
  omnimerge::Time last = omnimerge::Time::FromNanoseconds(INT64_MIN);
  for (const auto& record : log.records) {
    if (record.stamp() < last) __builtin_trap();
    last = record.stamp();
    if (const auto* scan = std::get_if<omnimerge::LaserScan>(&record.data)) {
      if (!(scan->angle_increment > 0) || !std::isfinite(scan->angle_increment) ||
          !std::isfinite(scan->angle_min) || !scan->X_BL.IsFinite() || scan->ranges.empty()) {
        __builtin_trap();
      }
      for (float r : scan->ranges) {
        if (std::isnan(r) || r < 0) __builtin_trap();
      }
    } else if (const auto* odom = std::get_if<omnimerge::Odometry>(&record.data)) {
      if (!odom->X_OB.IsFinite() || !std::isfinite(odom->left_m) || !std::isfinite(odom->right_m)) {
        __builtin_trap();
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const omnimerge::fuzz::ScratchFile file({reinterpret_cast<const char*>(data), size});
  if (!file.ok()) return 0;
  const std::string& path = file.path();
  auto log = omnimerge::ReadCarmenLog(path);
  if (log.ok()) Check(*log);
  auto without_odom = omnimerge::ReadCarmenLog(path, {.read_rear = false, .odom_lines = false});
  if (without_odom.ok()) Check(*without_odom);
  return 0;
}
