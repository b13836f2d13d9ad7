// omnimerge generate --world W --runs K --overlap F --seed N --out DIR:
// synthetic multi-map merge tests with ground truth (docs/datasets.md).
//
// A tour through every reachable region of the world (worlds/route_planner.h)
// is cut into K consecutive runs, each sharing the fraction F of its length
// with the next: with tour length T each run is L = T / (1 + (K - 1)(1 - F))
// long and run k covers [k (1 - F) L, k (1 - F) L + L]. Each run is driven in
// the simulator with the omnidirectional camera through the online mapping
// system and saved as a map (with ground truth) and a sensor log; the map
// frame of run k is its true start pose, so the true transforms between maps
// follow.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <random>

#include "app/command.h"
#include "app/output.h"
#include "app/scenario_runner.h"
#include "nav/map/saved_map.h"
#include "worlds/route_planner.h"
#include "worlds/world_loader.h"

namespace omnimerge::app {
namespace {

inline constexpr int kDatasetFormatVersion = 1;

struct GenerateArgs {
  std::string world = "floor";
  int runs = 2;
  double overlap = 0.3;
  int64_t seed = 1;
  std::string out = "out/dataset";
  double speed_mps = 0.4;
  double max_tour_m = 80;
};

nlohmann::json PoseJson(const Pose2& p) { return {p.x, p.y, p.theta}; }

// Fraction of b's references (true positions) within radius of one of a's.
double MeasuredOverlap(const nav::SavedMap& a, const nav::SavedMap& b, double radius_m) {
  if (!a.ground_truth_X_WR || !b.ground_truth_X_WR || b.ground_truth_X_WR->empty()) return 0;
  int near = 0;
  for (const Pose2& q : *b.ground_truth_X_WR) {
    for (const Pose2& p : *a.ground_truth_X_WR) {
      if (TranslationDistance(p, q) <= radius_m) {
        ++near;
        break;
      }
    }
  }
  return static_cast<double>(near) / static_cast<double>(b.ground_truth_X_WR->size());
}

Status Generate(const GenerateArgs& a) {
  if (a.runs < 1 || a.runs > 20) return InvalidArgument("--runs must be in [1, 20], got " + std::to_string(a.runs));
  if (!(a.overlap >= 0 && a.overlap < 1)) {
    return InvalidArgument("--overlap must be in [0, 1), got " + std::to_string(a.overlap));
  }
  OM_ASSIGN_OR_RETURN(worlds::World world, worlds::LoadWorld(a.world));
  if (world.start_poses.empty()) return InvalidArgument("world '" + a.world + "' has no start poses to tour from");
  // The tour from the start pose that reaches the most regions; among equals
  // the seed picks.
  std::vector<std::pair<size_t, worlds::Tour>> tours;
  size_t best_regions = 0;
  for (size_t i = 0; i < world.start_poses.size(); ++i) {
    const Pose2& p = world.start_poses[i].X_WB;
    Result<worlds::Tour> t = worlds::PlanTour(world, {p.x, p.y});
    if (!t.ok()) continue;
    best_regions = std::max(best_regions, t->regions.size());
    tours.emplace_back(i, std::move(*t));
  }
  std::erase_if(tours, [&](const auto& t) { return t.second.regions.size() < best_regions; });
  if (tours.empty()) return FailedPrecondition("world '" + a.world + "': no start pose has a free tour");
  std::mt19937_64 rng(static_cast<uint64_t>(a.seed));
  const auto& [start_index, tour] = tours[rng() % tours.size()];
  const double total = std::min(tour.length_m, a.max_tour_m);
  const double len = total / (1 + (a.runs - 1) * (1 - a.overlap));
  spdlog::info("tour from '{}': {:.1f} m through {} regions ({} unreachable); {} runs of {:.1f} m",
               world.start_poses[start_index].name, tour.length_m, tour.regions.size(),
               tour.unreachable.size(), a.runs, len);

  Scenario s;
  s.name = "generated";
  s.world = a.world;
  s.seed = static_cast<uint64_t>(a.seed);
  std::vector<std::pair<double, double>> arcs;
  for (int k = 0; k < a.runs; ++k) {
    const double s0 = k * (1 - a.overlap) * len, s1 = s0 + len;
    arcs.emplace_back(s0, s1);
    ScenarioRun r;
    r.name = "run-" + std::to_string(k + 1);
    const Pose2 start = worlds::PointAlong(tour.waypoints, s0);
    r.start.pose = {start.x, start.y, start.theta};
    r.route = worlds::SubPolyline(tour.waypoints, s0, s1);
    r.speed_mps = a.speed_mps;
    r.duration_s = 2 * len / a.speed_mps + 60;
    s.prepare.push_back(std::move(r));
  }
  // PrepareMaps checks the scenario as a whole, whose run under test must be
  // drivable; it is never driven here.
  s.run = s.prepare.back();
  s.run.name = "unused";
  RunScenarioOptions o;
  o.out_dir = a.out;
  o.record_logs = true;
  OM_ASSIGN_OR_RETURN(std::vector<PreparedMap> prepared, PrepareMaps(s, o));

  std::vector<nav::SavedMap> maps;
  for (const PreparedMap& p : prepared) {
    OM_ASSIGN_OR_RETURN(nav::SavedMap m, nav::LoadMap(p.map_path));
    maps.push_back(std::move(m));
  }
  nlohmann::json runs = nlohmann::json::array(), pairs = nlohmann::json::array();
  for (size_t k = 0; k < prepared.size(); ++k) {
    const PreparedMap& p = prepared[k];
    runs.push_back({{"name", p.name},
                    {"map", "maps/" + p.name + ".ommap"},
                    {"log", "maps/" + p.name + ".omlog"},
                    {"X_WM", PoseJson(p.X_WM)},
                    {"route_m", {arcs[k].first, arcs[k].second}},
                    {"references", p.references},
                    {"map_rms_error_m", p.map_rms_error_m}});
    for (size_t j = 0; j < k; ++j) {
      pairs.push_back({{"a", prepared[j].name},
                       {"b", p.name},
                       {"X_MaMb", PoseJson(prepared[j].X_WM.Inverse() * p.X_WM)},
                       {"measured_overlap", MeasuredOverlap(maps[j], maps[k], 0.5)}});
    }
  }
  const nlohmann::json dataset = {{"version", kDatasetFormatVersion},
                                  {"format", "omnimerge-dataset"},
                                  {"world", a.world},
                                  {"seed", a.seed},
                                  {"runs_requested", a.runs},
                                  {"overlap", a.overlap},
                                  {"tour_length_m", tour.length_m},
                                  {"tour_used_m", total},
                                  {"tour_regions", tour.regions},
                                  {"unreachable_regions", tour.unreachable},
                                  {"runs", runs},
                                  {"pairs", pairs}};
  OM_RETURN_IF_ERROR(WriteJsonFile(a.out + "/dataset.json", dataset));
  std::cout << "generated " << prepared.size() << " runs in '" << a.world << "' (seed " << a.seed << ", overlap "
            << a.overlap << ") in " << a.out << "; merge them with: omnimerge merge --maps";
  for (const PreparedMap& p : prepared) std::cout << " " << p.map_path;
  std::cout << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto a = std::make_shared<GenerateArgs>();
  CLI::App* cmd = ctx.root.add_subcommand(
      "generate", "Synthetic multi-map merge test: K partial runs with saved maps, logs and ground truth");
  cmd->add_option("--world", a->world, "built-in world, generated:<seed>, or world file")->capture_default_str();
  cmd->add_option("--runs", a->runs, "number of partial runs K")->capture_default_str();
  cmd->add_option("--overlap", a->overlap, "fraction of each run shared with the next, [0, 1)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of every random source")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--speed", a->speed_mps, "m/s cruise speed")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--max-tour", a->max_tour_m, "m, the tour is cut to this length")->check(CLI::PositiveNumber)
      ->capture_default_str();
  ctx.OnRun(cmd, [a] { return Generate(*a); });
}

OMNIMERGE_COMMAND(generate, Add);

}  // namespace
}  // namespace omnimerge::app
