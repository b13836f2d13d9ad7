// omnimerge run SCENARIO --out DIR [--seed N]: a scenario end to end
// (docs/scenarios.md): earlier runs build their maps, the run under test
// merges with them online; result.json, pictures and report.html in DIR.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/output.h"
#include "app/progress.h"
#include "app/scenario_runner.h"
#include "hw/hardware_robot.h"
#include "nav/merge/online_mapper.h"

namespace omnimerge::app {
namespace {

struct RunArgs {
  std::string scenario;
  std::string out = "out/run";
  int64_t seed = -1;
  std::string hw;          // --hw FILE.yaml: real robot instead of the simulator
  double duration_s = -1;  // --duration with --hw; default: the run's duration
};

// The run under test on real hardware: the same online merging system, fed by
// the drivers instead of the simulator. There is no ground truth and no route
// driver (a person drives the robot, or it stands still), so the events are
// reported unjudged and the merged map is saved.
Status RunOnHardware(const Scenario& s, const RunArgs& args) {
  OM_ASSIGN_OR_RETURN(std::unique_ptr<Robot> robot,
                      hw::OpenHardwareRobot(args.hw, [](const std::string& m) { spdlog::warn("{}", m); }));
  OM_ASSIGN_OR_RETURN(auto mapper, nav::OnlineMapper::Create(robot->description(), {}));
  const std::string dir = std::filesystem::path(args.scenario).parent_path().string();
  for (const std::string& p : s.run.preload) {
    if (p.size() < 6 || p.substr(p.size() - 6) != ".ommap") {
      return InvalidArgument("with --hw, preload '" + p + "' must be a saved .ommap file (earlier runs are simulated)");
    }
    const std::string path = std::filesystem::path(p).is_absolute() ? p : dir + "/" + p;
    OM_ASSIGN_OR_RETURN(nav::SavedMap map, nav::LoadMap(path));
    OM_RETURN_IF_ERROR(mapper->AddLoadedMap(map).WithContext("preloading '" + path + "'"));
  }
  const double duration = args.duration_s > 0 ? args.duration_s : s.run.duration_s;
  const Time start = robot->Now();
  Progress progress("hardware run", static_cast<int64_t>(duration));
  while ((robot->Now() - start).seconds() < duration) {
    OM_RETURN_IF_ERROR(robot->SpinUntil(robot->Now() + Duration::FromMilliseconds(100), *mapper));
    progress.Update(static_cast<int64_t>((robot->Now() - start).seconds()));
  }
  OM_RETURN_IF_ERROR(robot->base().Stop());
  OM_RETURN_IF_ERROR(EnsureDirectory(args.out));
  OM_ASSIGN_OR_RETURN(nav::SavedMap map, mapper->Snapshot(s.run.name));
  OM_RETURN_IF_ERROR(nav::SaveMap(map, args.out + "/" + s.run.name + ".ommap"));
  nlohmann::json events = nlohmann::json::array();
  int merges = 0, loops = 0;
  for (const nav::MapperEvent& e : mapper->events()) {
    const char* kind = e.kind == nav::MapperEvent::Kind::kMerge ? "merge"
                       : e.kind == nav::MapperEvent::Kind::kLoopClosure ? "loop_closure" : "rejected";
    merges += e.kind == nav::MapperEvent::Kind::kMerge;
    loops += e.kind == nav::MapperEvent::Kind::kLoopClosure;
    events.push_back({{"kind", kind}, {"time_s", (e.stamp - start).seconds()}, {"reference", e.reference},
                      {"map", e.map}, {"matched_reference", e.matched}, {"posterior", e.posterior},
                      {"reason", e.reason}});
  }
  OM_RETURN_IF_ERROR(WriteJsonFile(args.out + "/result.json",
                                   {{"version", 1}, {"scenario", s.name}, {"hardware", args.hw},
                                    {"merges", merges}, {"loop_closures", loops},
                                    {"references", mapper->references()},
                                    {"details", {{"events", events}, {"problems", mapper->problems()}}}}));
  std::cout << "hardware run: " << mapper->references() << " reference scans, " << merges << " merges, "
            << loops << " loop closures (unjudged: no ground truth); map and result.json in " << args.out << "\n";
  return Status::Ok();
}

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
  if (!args.hw.empty()) return RunOnHardware(s, args);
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
  cmd->add_option("--hw", args->hw, "hardware file (docs/hw.md): drive the real robot instead of the simulator")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", args->duration_s, "s, with --hw (default: the run's duration)")
      ->check(CLI::PositiveNumber);
  ctx.OnRun(cmd, [args] { return Run(*args); });
}

OMNIMERGE_COMMAND(run, AddRun);

}  // namespace
}  // namespace omnimerge::app
