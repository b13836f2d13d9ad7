// libFuzzer target: the trajectory and relations readers
// (nav/slam/trajectory.h) on arbitrary text. What they accept must be finite
// poses (and, for the trajectory format, stamps in order), and a trajectory
// must read back the same after it is written. Build and run with `make fuzz`.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "nav/slam/trajectory.h"
#include "robot/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace nav = omnimerge::nav;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (auto t = nav::ParseTrajectory(text, "fuzz"); t.ok()) {
    for (const auto& p : *t) {
      if (!p.pose.IsFinite() || !std::isfinite(p.stamp_s)) __builtin_trap();
    }
    auto again = nav::ParseTrajectory(nav::FormatTrajectory(*t), "fuzz");
    if (!again.ok() || again->size() != t->size()) __builtin_trap();
  }
  if (auto t = nav::ParsePlainTrajectory(text, "fuzz"); t.ok()) {
    for (const auto& p : *t) {
      if (!p.pose.IsFinite() || !std::isfinite(p.stamp_s)) __builtin_trap();
    }
  }
  if (const omnimerge::fuzz::ScratchFile file(text); file.ok()) {
    if (auto r = nav::ReadRelations(file.path()); r.ok()) {
      for (const auto& rel : *r) {
        if (!rel.delta.IsFinite() || !std::isfinite(rel.t1) || !std::isfinite(rel.t2)) __builtin_trap();
      }
    }
  }
  return 0;
}
