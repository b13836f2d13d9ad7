// omnimerge sweep SCENARIO --seeds A:B [--shard I/N] --out DIR
//   runs the scenario for every seed of A..B that falls in shard I of N
//   (seed index % N == I), each into DIR/seed-<seed>/, so that N independent
//   processes (GNU parallel, a Slurm array job, a Kubernetes indexed job) cover
//   the range between them; see docs/scenarios.md.
// omnimerge summarize DIR [--json]
//   aggregates every DIR/*/result.json: merge and false-merge rates, timing,
//   and a picture of merges per seed (DIR/summary.png).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "app/command.h"
#include "app/output.h"
#include "app/progress.h"
#include "app/scenario_runner.h"

namespace omnimerge::app {
namespace {

struct SweepArgs {
  std::string scenario, seeds = "1:10", shard = "0/1", out = "out/sweep";
};

Result<std::pair<int64_t, int64_t>> ParseRange(const std::string& text, const char* what, char sep) {
  const size_t at = text.find(sep);
  try {
    if (at == std::string::npos) throw std::invalid_argument(text);
    size_t used = 0;
    const int64_t a = std::stoll(text.substr(0, at), &used);
    if (used != at) throw std::invalid_argument(text);
    const std::string rest = text.substr(at + 1);
    const int64_t b = std::stoll(rest, &used);
    if (used != rest.size()) throw std::invalid_argument(text);
    return std::make_pair(a, b);
  } catch (const std::exception&) {
    return InvalidArgument(std::string(what) + " '" + text + "' must look like A" + sep + "B");
  }
}

Status Sweep(const SweepArgs& args) {
  OM_ASSIGN_OR_RETURN(auto seeds, ParseRange(args.seeds, "--seeds", ':'));
  OM_ASSIGN_OR_RETURN(auto shard, ParseRange(args.shard, "--shard", '/'));
  if (seeds.first < 0 || seeds.second < seeds.first) return InvalidArgument("--seeds: need 0 <= A <= B");
  if (shard.second < 1 || shard.first < 0 || shard.first >= shard.second) {
    return InvalidArgument("--shard I/N: need 0 <= I < N");
  }
  OM_ASSIGN_OR_RETURN(Scenario s, LoadScenario(args.scenario));
  std::vector<int64_t> mine;
  for (int64_t seed = seeds.first; seed <= seeds.second; ++seed) {
    if ((seed - seeds.first) % shard.second == shard.first) mine.push_back(seed);
  }
  Progress progress("sweep", static_cast<int64_t>(mine.size()));
  int failed = 0;
  for (size_t i = 0; i < mine.size(); ++i) {
    RunScenarioOptions o;
    o.out_dir = args.out + "/seed-" + std::to_string(mine[i]);
    o.scenario_dir = std::filesystem::path(args.scenario).parent_path().string();
    o.use_seed_override = true;
    o.seed_override = static_cast<uint64_t>(mine[i]);
    Result<RunReport> r = RunScenario(s, o);
    if (!r.ok()) {
      ++failed;
      spdlog::error("seed {}: {}", mine[i], r.status().message());
    }
    progress.Update(static_cast<int64_t>(i + 1));
  }
  std::cout << "sweep " << s.name << ": " << mine.size() - failed << " of " << mine.size()
            << " seeds ran (shard " << args.shard << ") into " << args.out << "\n";
  return failed ? Internal(std::to_string(failed) + " seeds failed to run") : Status::Ok();
}

struct SummaryArgs {
  std::string dir;
  bool json = false;
};

Status Summarize(const SummaryArgs& args) {
  std::vector<nlohmann::json> results;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(args.dir, ec)) {
    const auto file = e.path() / "result.json";
    if (!std::filesystem::exists(file)) continue;
    std::ifstream in(file);
    try {
      results.push_back(nlohmann::json::parse(in));
    } catch (const std::exception& ex) {
      return DataLoss(file.string() + ": not a result file: " + ex.what());
    }
  }
  if (ec) return NotFound("cannot read folder '" + args.dir + "': " + ec.message());
  if (results.empty()) return NotFound("no */result.json under '" + args.dir + "'");
  std::sort(results.begin(), results.end(),
            [](const auto& a, const auto& b) { return a.value("seed", 0) < b.value("seed", 0); });
  int64_t merges = 0, false_merges = 0, missed = 0, loops = 0, false_loops = 0;
  std::vector<double> wall;
  for (const auto& r : results) {
    merges += r.value("merges", 0);
    false_merges += r.value("false_merges", 0);
    missed += r.value("missed_merges", 0);
    loops += r.value("loop_closures", 0);
    false_loops += r.value("false_loop_closures", 0);
    wall.push_back(r.value("wall_seconds", 0.0));
  }
  std::sort(wall.begin(), wall.end());
  const double correct = static_cast<double>(merges - false_merges);
  nlohmann::json j = {
      {"version", 1},
      {"runs", results.size()},
      {"merges", merges},
      {"false_merges", false_merges},
      {"missed_merges", missed},
      {"merge_success_rate", correct + missed > 0 ? correct / (correct + missed) : 0.0},
      {"false_merge_rate", merges > 0 ? static_cast<double>(false_merges) / merges : 0.0},
      {"loop_closures", loops},
      {"false_loop_closures", false_loops},
      {"wall_seconds_median", wall[wall.size() / 2]},
      {"wall_seconds_max", wall.back()}};
  // Merge success by overlap, for results that carry one (omnimerge generate
  // datasets merged by omnimerge merge).
  std::map<double, std::array<int64_t, 4>> by;  // overlap -> runs, merges, false, missed
  for (const auto& r : results) {
    if (!r.contains("overlap") || !r["overlap"].is_number()) continue;
    auto& b = by[r["overlap"].get<double>()];
    b[0] += 1;
    b[1] += r.value("merges", 0);
    b[2] += r.value("false_merges", 0);
    b[3] += r.value("missed_merges", 0);
  }
  nlohmann::json by_overlap = nlohmann::json::array();
  for (const auto& [f, b] : by) {
    const double ok = static_cast<double>(b[1] - b[2]);
    by_overlap.push_back({{"overlap", f}, {"runs", b[0]}, {"merges", b[1]}, {"false_merges", b[2]},
                          {"missed_merges", b[3]},
                          {"merge_success_rate", ok + b[3] > 0 ? ok / (ok + b[3]) : 0.0},
                          {"false_merge_rate", b[1] > 0 ? static_cast<double>(b[2]) / b[1] : 0.0}});
  }
  if (!by_overlap.empty()) j["by_overlap"] = by_overlap;
  // Picture: correct (green) and false (red) merges per seed, missed in grey.
  const int bar = 12, h = 200, w = std::max<int>(300, static_cast<int>(results.size()) * bar + 40);
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  int most = 1;
  for (const auto& r : results) most = std::max(most, r.value("merges", 0) + r.value("missed_merges", 0));
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    const int ok = r.value("merges", 0) - r.value("false_merges", 0);
    int y = h - 20;
    auto stack = [&](int n, const cv::Scalar& c) {
      const int px = n * (h - 40) / most;
      cv::rectangle(img, {20 + static_cast<int>(i) * bar, y - px}, {20 + static_cast<int>(i) * bar + bar - 2, y}, c, cv::FILLED);
      y -= px;
    };
    stack(ok, cv::Scalar(60, 170, 60));
    stack(r.value("false_merges", 0), cv::Scalar(40, 40, 220));
    stack(r.value("missed_merges", 0), cv::Scalar(170, 170, 170));
  }
  cv::putText(img, "merges per seed: correct / false / missed", {20, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // With overlaps: success rate (green) and false-merge rate (red) per overlap, on the right.
  if (!by_overlap.empty()) {
    const int bw = 40, pw = static_cast<int>(by_overlap.size()) * (2 * bw + 20) + 40;
    cv::Mat plot(h, pw, CV_8UC3, cv::Scalar(255, 255, 255));
    for (size_t i = 0; i < by_overlap.size(); ++i) {
      const int x = 20 + static_cast<int>(i) * (2 * bw + 20);
      const double ok = by_overlap[i]["merge_success_rate"], bad = by_overlap[i]["false_merge_rate"];
      cv::rectangle(plot, {x, h - 30 - static_cast<int>(ok * (h - 60))}, {x + bw - 2, h - 30}, cv::Scalar(60, 170, 60), cv::FILLED);
      cv::rectangle(plot, {x + bw, h - 30 - static_cast<int>(bad * (h - 60))}, {x + 2 * bw - 2, h - 30}, cv::Scalar(40, 40, 220), cv::FILLED);
      char label[32];
      std::snprintf(label, sizeof(label), "F=%.2f", by_overlap[i]["overlap"].get<double>());
      cv::putText(plot, label, {x, h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    cv::putText(plot, "success / false-merge rate by overlap", {20, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::hconcat(img, plot, img);
  }
  OM_RETURN_IF_ERROR(WritePngFile(args.dir + "/summary.png", img));
  OM_RETURN_IF_ERROR(WriteJsonFile(args.dir + "/summary.json", j));
  if (args.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << results.size() << " runs: " << merges << " merges (" << false_merges << " false, " << missed
              << " missed), success rate " << j["merge_success_rate"].get<double>() << ", median wall "
              << j["wall_seconds_median"].get<double>() << " s; " << args.dir << "/summary.png\n";
  }
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto sweep = std::make_shared<SweepArgs>();
  CLI::App* s = ctx.root.add_subcommand("sweep", "Run a scenario over many seeds (one shard of them)");
  s->add_option("scenario", sweep->scenario, "scenario YAML")->required()->check(CLI::ExistingFile);
  s->add_option("--seeds", sweep->seeds, "A:B, inclusive")->capture_default_str();
  s->add_option("--shard", sweep->shard, "I/N: this process runs seeds with index % N == I")->capture_default_str();
  s->add_option("--out", sweep->out, "output folder (seed-<N>/ per seed)")->capture_default_str();
  ctx.OnRun(s, [sweep] { return Sweep(*sweep); });

  auto sum = std::make_shared<SummaryArgs>();
  CLI::App* m = ctx.root.add_subcommand("summarize", "Aggregate the results of a sweep");
  m->add_option("dir", sum->dir, "sweep output folder")->required()->check(CLI::ExistingDirectory);
  m->add_flag("--json", sum->json, "print JSON");
  ctx.OnRun(m, [sum] { return Summarize(*sum); });
}

OMNIMERGE_COMMAND(sweep, Add);

}  // namespace
}  // namespace omnimerge::app
