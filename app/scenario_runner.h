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
};

Result<RunReport> RunScenario(const Scenario& scenario, const RunScenarioOptions& options);

}  // namespace omnimerge::app
