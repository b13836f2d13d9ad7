// omnimerge merge --maps A B ... [--out DIR] [--json]: merges saved maps
// offline through the online merging system itself (nav/merge/map_replay.h).
//
// The maps are taken in the order given, like the runs of robots that come
// back later: map 1 is replayed with map 0 loaded, map 2 with everything
// merged so far (and the maps not yet merged) loaded, and so on. Each replay
// is the seed 000 pipeline unchanged: place recognition over every loaded
// map, PSM validation from the match's heading, three agreeing references,
// Eqs. (14)-(17). Maps that carry ground truth (section TRUE, written by the
// simulator) are judged as scenario runs are (docs/scenarios.md): a merge is
// correct when the two references were truly within 0.5 m; a missed merge is
// a loaded map the replayed run truly came within 0.5 m of but never merged.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>

#include "app/alignment.h"
#include "app/command.h"
#include "app/output.h"
#include "nav/map/saved_map.h"
#include "nav/merge/map_replay.h"
#include "nav/merge/online_mapper.h"

namespace omnimerge::app {
namespace {

inline constexpr int kMergeResultVersion = 1;
inline constexpr double kRevisitRadiusM = 0.5;  // m, seed 001's true revisit

struct MergeArgs {
  std::vector<std::string> maps;
  std::string out = "out/merge";
  bool json = false;
};

// A map of the merge so far, with where each of its references came from.
struct Group {
  nav::SavedMap map;
  std::vector<std::string> members;    // input map names
  std::vector<std::optional<Pose2>> truth;  // per reference, X_WR
};

std::vector<std::optional<Pose2>> TruthOf(const nav::SavedMap& m) {
  std::vector<std::optional<Pose2>> t(m.references.size());
  for (size_t i = 0; m.ground_truth_X_WR && i < t.size(); ++i) t[i] = (*m.ground_truth_X_WR)[i];
  return t;
}

// Frame of a map in W by aligning its known references to their truth.
std::optional<Pose2> FrameInWorld(const std::vector<Pose2>& est, const std::vector<std::optional<Pose2>>& truth) {
  std::vector<Point2> e, g;
  for (size_t i = 0; i < est.size() && i < truth.size(); ++i) {
    if (!truth[i]) continue;
    e.push_back({est[i].x, est[i].y});
    g.push_back({truth[i]->x, truth[i]->y});
  }
  if (e.size() < 2) return std::nullopt;
  return AlignRigid(e, g);
}

// The overlapping dataset.json beside the maps, when they came from `generate`.
std::optional<double> DatasetOverlap(const std::string& map_path) {
  const auto dir = std::filesystem::path(map_path).parent_path();
  for (const auto& c : {dir / "dataset.json", dir.parent_path() / "dataset.json"}) {
    std::ifstream in(c);
    if (!in) continue;
    try {
      const nlohmann::json d = nlohmann::json::parse(in);
      if (d.value("format", "") == "omnimerge-dataset") return d.value("overlap", 0.0);
    } catch (const std::exception&) {
    }
  }
  return std::nullopt;
}

Status Merge(const MergeArgs& args) {
  const auto t0 = std::chrono::steady_clock::now();
  if (args.maps.size() < 2) return InvalidArgument("merge needs at least two maps (--maps A B ...)");
  std::vector<nav::SavedMap> inputs;
  for (const std::string& p : args.maps) {
    OM_ASSIGN_OR_RETURN(nav::SavedMap m, nav::LoadMap(p));
    if (m.name.empty()) m.name = std::filesystem::path(p).stem().string();
    inputs.push_back(std::move(m));
  }
  const RobotDescription robot;
  std::vector<Group> groups;
  groups.push_back({inputs[0], {inputs[0].name}, TruthOf(inputs[0])});
  nlohmann::json events = nlohmann::json::array();
  int merges = 0, false_merges = 0, missed = 0, unjudged = 0, rejected = 0, loops = 0;
  for (size_t j = 1; j < inputs.size(); ++j) {
    const nav::SavedMap& replayed = inputs[j];
    OM_ASSIGN_OR_RETURN(auto mapper, nav::OnlineMapper::Create(robot, nav::ReplayMapperOptions()));
    for (const Group& g : groups) {
      OM_RETURN_IF_ERROR(mapper->AddLoadedMap(g.map).WithContext("loading '" + g.map.name + "'"));
    }
    spdlog::info("replaying '{}' ({} references) against {} map(s)", replayed.name, replayed.references.size(),
                 groups.size());
    OM_RETURN_IF_ERROR(nav::ReplayMap(replayed, robot, mapper.get()));
    // Truth of every landmark of the replay's state: its own references by
    // stamp, loaded ones from their group.
    const std::vector<std::optional<Pose2>> replayed_truth = TruthOf(replayed);
    auto own_truth = [&](Time stamp) -> std::optional<Pose2> {
      for (size_t i = 0; i < replayed.references.size(); ++i) {
        for (const LaserScan& s : replayed.references[i].scans) {
          if (std::abs((s.stamp - stamp).seconds()) < 1e-6) return replayed_truth[i];
        }
        if (std::abs((replayed.references[i].stamp - stamp).seconds()) < 1e-6) return replayed_truth[i];
      }
      return std::nullopt;
    };
    const std::vector<nav::ReferenceOrigin>& origins = mapper->origins();
    std::vector<std::optional<Pose2>> truth;
    for (const nav::ReferenceOrigin& o : origins) {
      truth.push_back(o.map < 0 ? own_truth(o.stamp) : groups[o.map].truth[o.index]);
    }
    OM_ASSIGN_OR_RETURN(nav::SavedMap merged, mapper->Snapshot(replayed.name));
    // The replay's frame is the replayed map's first reference (nav/merge/map_replay.h).
    std::vector<Pose2> replayed_est;
    for (const nav::SavedReference& r : replayed.references) replayed_est.push_back(r.X_MR);
    std::optional<Pose2> X_W_replay = FrameInWorld(replayed_est, replayed_truth);
    if (X_W_replay && !replayed_est.empty()) *X_W_replay = *X_W_replay * replayed_est.front();
    std::vector<bool> merged_group(groups.size(), false);
    for (const nav::MapperEvent& e : mapper->events()) {
      if (e.kind == nav::MapperEvent::Kind::kRejected) ++rejected;
      if (e.kind == nav::MapperEvent::Kind::kLoopClosure) ++loops;
      if (e.kind != nav::MapperEvent::Kind::kMerge) continue;
      ++merges;
      const Group& g = groups[e.map];
      nlohmann::json ev = {{"replayed", replayed.name}, {"loaded", g.members}, {"reference", e.reference},
                           {"matched_reference", e.matched}, {"posterior", e.posterior},
                           {"X_M2M1", {e.X_M2M1.x, e.X_M2M1.y, e.X_M2M1.theta}},
                           {"contradiction", e.contradiction},
                           {"evidence_beams", e.evidence_beams}};
      const std::optional<Pose2> here = e.reference < static_cast<int>(truth.size()) ? truth[e.reference] : std::nullopt;
      const std::optional<Pose2> there = e.matched < static_cast<int>(g.truth.size()) ? g.truth[e.matched] : std::nullopt;
      if (here && there) {
        const double d = TranslationDistance(*here, *there);
        const bool correct = d <= kRevisitRadiusM;
        ev["gt_distance_m"] = d;
        ev["correct"] = correct;
        false_merges += !correct;
        if (correct) merged_group[e.map] = true;
        std::vector<Pose2> g_est;
        for (const nav::SavedReference& r : g.map.references) g_est.push_back(r.X_MR);
        const std::optional<Pose2> X_W_loaded = FrameInWorld(g_est, g.truth);
        if (X_W_loaded && X_W_replay) {
          const Pose2 truth_M2M1 = X_W_loaded->Inverse() * *X_W_replay;
          ev["transform_error_m"] = TranslationDistance(truth_M2M1, e.X_M2M1);
          ev["transform_error_deg"] = RotationDistance(truth_M2M1, e.X_M2M1) * 180 / std::numbers::pi;
        }
      } else {
        ++unjudged;
        ev["correct"] = nullptr;
      }
      events.push_back(std::move(ev));
    }
    // Missed: loaded maps the replayed run truly came within the radius of.
    for (size_t gi = 0; gi < groups.size(); ++gi) {
      if (merged_group[gi]) continue;
      bool visited = false;
      for (const auto& a : replayed_truth) {
        for (const auto& b : groups[gi].truth) visited = visited || (a && b && TranslationDistance(*a, *b) <= kRevisitRadiusM);
        if (visited) break;
      }
      if (visited) {
        ++missed;
        spdlog::info("missed: '{}' truly overlaps '{}' but was not merged", replayed.name, groups[gi].map.name);
      }
    }
    // The replay's map (with every map it merged) replaces those groups.
    Group next{std::move(merged), {replayed.name}, std::move(truth)};
    std::vector<Group> kept;
    for (size_t gi = 0; gi < groups.size(); ++gi) {
      bool any = false;
      for (const nav::ReferenceOrigin& o : origins) any = any || o.map == static_cast<int>(gi);
      if (any) {
        next.members.insert(next.members.end(), groups[gi].members.begin(), groups[gi].members.end());
      } else {
        kept.push_back(std::move(groups[gi]));
      }
    }
    next.map.name = next.members.front();
    for (size_t m = 1; m < next.members.size(); ++m) next.map.name += "+" + next.members[m];
    kept.push_back(std::move(next));
    groups = std::move(kept);
  }
  OM_RETURN_IF_ERROR(EnsureDirectory(args.out));
  nlohmann::json out_groups = nlohmann::json::array();
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    Group& g = groups[gi];
    const std::string file = "merged-" + std::to_string(gi + 1) + ".ommap";
    bool all_truth = !g.truth.empty();
    for (const auto& t : g.truth) all_truth = all_truth && t.has_value();
    if (all_truth) {
      std::vector<Pose2> gt;
      for (const auto& t : g.truth) gt.push_back(*t);
      g.map.ground_truth_X_WR = std::move(gt);
    } else {
      g.map.ground_truth_X_WR.reset();
    }
    OM_RETURN_IF_ERROR(nav::SaveMap(g.map, args.out + "/" + file));
    std::vector<Pose2> est;
    for (const nav::SavedReference& r : g.map.references) est.push_back(r.X_MR);
    nlohmann::json gj = {{"members", g.members}, {"references", g.map.references.size()}, {"map", file}};
    if (all_truth) {
      std::vector<Point2> e, t;
      for (size_t i = 0; i < est.size(); ++i) {
        e.push_back({est[i].x, est[i].y});
        t.push_back({g.truth[i]->x, g.truth[i]->y});
      }
      gj["map_rms_error_m"] = AlignedRms(e, t);
    }
    out_groups.push_back(std::move(gj));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json result = {{"version", kMergeResultVersion},
                           {"kind", "merge"},
                           {"maps", args.maps},
                           {"merges", merges},
                           {"false_merges", false_merges},
                           {"missed_merges", missed},
                           {"unjudged_merges", unjudged},
                           {"rejected_matches", rejected},
                           {"loop_closures", loops},
                           {"wall_seconds", wall},
                           {"details", {{"events", events}, {"groups", out_groups}}}};
  if (const std::optional<double> f = DatasetOverlap(args.maps.front())) result["overlap"] = *f;
  OM_RETURN_IF_ERROR(WriteJsonFile(args.out + "/result.json", result));
  if (args.json) {
    std::cout << result.dump(2) << "\n";
  } else {
    std::cout << inputs.size() << " maps -> " << groups.size() << " map(s): " << merges << " merges ("
              << false_merges << " false, " << missed << " missed, " << unjudged << " unjudged), " << rejected
              << " matches rejected; " << args.out << "/result.json\n";
  }
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto a = std::make_shared<MergeArgs>();
  CLI::App* cmd = ctx.root.add_subcommand("merge", "Merge saved maps offline through the online merging system");
  cmd->add_option("--maps", a->maps, "saved maps (.ommap), in the order their robots came")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "output folder (merged maps, result.json)")->capture_default_str();
  cmd->add_flag("--json", a->json, "print result.json");
  ctx.OnRun(cmd, [a] { return Merge(*a); });
}

OMNIMERGE_COMMAND(merge, Add);

}  // namespace
}  // namespace omnimerge::app
