#include "app/scenario.h"

#include <cmath>
#include <set>

#include "config/yaml_loader.h"

namespace omnimerge::app {

Status ScenarioStart::Validate() const {
  const int given = !pose.empty() + !start.empty() + !region.empty();
  if (given != 1) {
    return InvalidArgument("start needs exactly one of pose, start or region (got " +
                           std::to_string(given) + ")");
  }
  if (!pose.empty() && pose.size() != 3) return InvalidArgument("start pose needs [x, y, theta]");
  return Status::Ok();
}

Status ScenarioRun::Validate() const {
  if (name.empty()) return InvalidArgument("run needs a name");
  if (name.find('/') != std::string::npos) return InvalidArgument("run name '" + name + "' contains '/'");
  if (!(speed_mps > 0 && speed_mps <= 1.5)) return InvalidArgument("run '" + name + "': speed must be in (0, 1.5] m/s");
  if (!(duration_s > 0 && duration_s <= kMaxRunDurationSeconds)) {
    return InvalidArgument("run '" + name + "': duration must be in (0, 1e6] s");
  }
  if (tour && !route.empty()) return InvalidArgument("run '" + name + "': give either route or tour: true, not both");
  if (!tour && route.empty()) {
    return InvalidArgument("run '" + name + "': route needs at least one waypoint (or tour: true)");
  }
  // A key left out is never read, so its own check runs here too.
  if (Status s = start.Validate(); !s.ok()) return InvalidArgument("run '" + name + "': " + s.message());
  return Status::Ok();
}

Status Scenario::Validate() const {
  if (version != kScenarioFormatVersion) {
    return InvalidArgument("scenario format version " + std::to_string(version) +
                           " is not supported (this build reads version " +
                           std::to_string(kScenarioFormatVersion) + ")");
  }
  // The runs' own checks, also for a `run` key left out (never read).
  for (const ScenarioRun& r : prepare) OM_RETURN_IF_ERROR(r.Validate());
  if (Status s = run.Validate(); !s.ok()) {
    return InvalidArgument("the run under test (key 'run'): " + s.message());
  }
  std::set<std::string> names;
  auto check_preload = [&](const ScenarioRun& r) -> Status {
    for (const std::string& p : r.preload) {
      const bool path = p.size() > 6 && p.substr(p.size() - 6) == ".ommap";
      if (!path && !names.count(p)) {
        return InvalidArgument("run '" + r.name + "' preloads '" + p +
                               "', which is neither an earlier run nor a .ommap file");
      }
    }
    return Status::Ok();
  };
  for (const ScenarioRun& r : prepare) {
    OM_RETURN_IF_ERROR(check_preload(r));
    if (!names.insert(r.name).second) return InvalidArgument("run name '" + r.name + "' is used twice");
  }
  OM_RETURN_IF_ERROR(check_preload(run));
  if (names.count(run.name)) return InvalidArgument("run name '" + run.name + "' is used twice");
  return Status::Ok();
}

Result<Scenario> LoadScenario(const std::string& path) {
  return config::LoadYamlFile<Scenario>(path);
}

}  // namespace omnimerge::app
