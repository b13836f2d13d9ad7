// Fuzz target: the scenario loader (app/scenario.h, docs/scenarios.md) on
// arbitrary YAML. Bad input must come back as an error with a message; a
// scenario that loads must validate and hold only what a run can drive:
// finite start poses and waypoints, a positive finite speed and duration, and
// unique run names. Build and run with `make fuzz`; `make test` replays
// app/fuzz/corpus/scenario/.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "app/scenario.h"
#include "config/yaml_loader.h"

namespace {

bool Drivable(const omnimerge::app::ScenarioRun& r) {
  for (double v : r.start.pose) {
    if (!std::isfinite(v)) return false;
  }
  for (const auto& p : r.route) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  }
  return std::isfinite(r.speed_mps) && r.speed_mps > 0 && std::isfinite(r.duration_s) && r.duration_s > 0 &&
         r.duration_s <= omnimerge::app::kMaxRunDurationSeconds && (r.tour || !r.route.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace app = omnimerge::app;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto s = omnimerge::config::LoadYamlString<app::Scenario>(text, "scenario.yaml");
  if (!s.ok()) {
    if (s.status().message().empty()) __builtin_trap();
    return 0;
  }
  if (!s->Validate().ok()) __builtin_trap();
  std::set<std::string> names;
  for (const app::ScenarioRun& r : s->prepare) {
    if (!Drivable(r) || !names.insert(r.name).second) __builtin_trap();
  }
  if (!Drivable(s->run) || names.count(s->run.name)) __builtin_trap();
  return 0;
}
