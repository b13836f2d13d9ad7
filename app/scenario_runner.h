// Runs a scenario end to end: builds the maps of its earlier runs, then the
// run under test with those maps preloaded, in the simulator with the
// omnidirectional camera, through the same SensorSink a real robot feeds;
// judges every decision against ground truth and writes the report.
#pragma once

#include <functional>
#include <string>

#include "app/scenario.h"
#include "app/scenario_report.h"

namespace omnimerge::app {

struct RunScenarioOptions {
  std::string out_dir;          // result.json, report.html, pictures, maps/
  std::string scenario_dir;     // folder of the scenario file (relative paths)
  bool use_seed_override = false;
  uint64_t seed_override = 0;
  bool record_logs = false;     // also record each run's sensor log as maps/<name>.omlog
};

// One earlier run's saved map.
struct PreparedMap {
  std::string name;
  std::string map_path;         // out_dir/maps/<name>.ommap
  std::string log_path;         // out_dir/maps/<name>.omlog when recorded, else empty
  Pose2 X_WM;                   // the map frame M (the run's true start pose) in W
  int references = 0;
  double map_rms_error_m = 0;   // m, references against ground truth after rigid alignment
};

Result<RunReport> RunScenario(const Scenario& scenario, const RunScenarioOptions& options);

// Only the earlier runs (`prepare`) of a scenario: drives each and saves its
// map (and log); the run under test is not driven.
Result<std::vector<PreparedMap>> PrepareMaps(const Scenario& scenario, const RunScenarioOptions& options);

}  // namespace omnimerge::app
