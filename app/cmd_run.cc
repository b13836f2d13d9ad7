// omnimerge run SCENARIO --out DIR [--seed N]: a scenario end to end
// (docs/scenarios.md): earlier runs build their maps, the run under test
// merges with them online; result.json, pictures and report.html in DIR.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/scenario_runner.h"

namespace omnimerge::app {
namespace {

struct RunArgs {
  std::string scenario;
  std::string out = "out/run";
  int64_t seed = -1;
};

Status CheckExpectations(const Scenario& s, const RunReport& r) {
  const ScenarioExpect& e = s.expect;
  const int merges = r.Count("merge", true) + r.Count("merge", false);
  const int false_merges = r.Count("merge", false);
  const int loops = r.Count("loop_closure", true) + r.Count("loop_closure", false);
  std::string failed;
  if (e.merges >= 0 && merges != e.merges) failed += " merges " + std::to_string(merges) + " != " + std::to_string(e.merges) + ";";
  if (e.false_merges >= 0 && false_merges != e.false_merges) failed += " false merges " + std::to_string(false_merges) + " != " + std::to_string(e.false_merges) + ";";
  if (e.max_false_loop_closures >= 0 && r.Count("loop_closure", false) > e.max_false_loop_closures) failed += " too many false loop closures;";
  if (e.min_loop_closures >= 0 && loops < e.min_loop_closures) failed += " too few loop closures;";
  if (!failed.empty()) return FailedPrecondition("scenario '" + s.name + "' missed its expectations:" + failed);
  return Status::Ok();
}

Status Run(const RunArgs& args) {
  OM_ASSIGN_OR_RETURN(Scenario s, LoadScenario(args.scenario));
  RunScenarioOptions o;
  o.out_dir = args.out;
  o.scenario_dir = std::filesystem::path(args.scenario).parent_path().string();
  if (args.seed >= 0) {
    o.use_seed_override = true;
    o.seed_override = static_cast<uint64_t>(args.seed);
  }
  OM_ASSIGN_OR_RETURN(RunReport r, RunScenario(s, o));
  const int merges = r.Count("merge", true) + r.Count("merge", false);
  std::cout << "scenario " << s.name << " (seed " << r.seed << "): " << merges << " merges ("
            << r.Count("merge", false) << " false, " << r.reachable_maps_missed.size()
            << " missed), " << r.Count("loop_closure", true) + r.Count("loop_closure", false)
            << " loop closures (" << r.Count("loop_closure", false) << " false), "
            << r.Count("rejected", true) + r.Count("rejected", false) << " matches rejected by PSM, "
            << r.false_negatives_W.size() << " false negatives\n"
            << "  map: " << r.references << " reference scans, RMS error " << r.map_rms_error_m
            << " m, acceptance index " << r.acceptance_index << "\n"
            << "  place query " << r.place_query_ms << " ms vs exhaustive PSM "
            << r.exhaustive_match_ms << " ms; wall time " << r.wall_seconds << " s\n"
            << "  report: " << args.out << "/report.html (result.json, map.png beside it)\n";
  return CheckExpectations(s, r);
}

void AddRun(CommandContext& ctx) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = ctx.root.add_subcommand("run", "Run a scenario: build maps, merge online, judge, report");
  cmd->add_option("scenario", args->scenario, "scenario YAML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output folder")->capture_default_str();
  cmd->add_option("--seed", args->seed, "override the scenario seed")->check(CLI::NonNegativeNumber);
  ctx.OnRun(cmd, [args] { return Run(*args); });
}

OMNIMERGE_COMMAND(run, AddRun);

}  // namespace
}  // namespace omnimerge::app
