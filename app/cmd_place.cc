// omnimerge place ...: Haar-wavelet place recognition (nav/place/, docs/place.md).
//   place convergence  the section 4.2.3 experiment of Lui & Jarvis 2012
//   place eval         both frameworks over an image sequence with ground truth
//   place train        Eq. (1) weights by logistic regression on labelled pairs
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <set>
#include <sstream>

#include "app/command.h"
#include "nav/place/convergence.h"
#include "nav/place/place_eval.h"
#include "nav/place/weight_training.h"

namespace omnimerge::app {
namespace {

using nlohmann::json;

Result<std::pair<int, int>> ParseRange(const std::string& s) {
  int a = 0, b = 0;
  char colon = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &colon, &b, &extra) != 3 || colon != ':') {
    return InvalidArgument("--nodes must be MIN:MAX (e.g. 3:100), got '" + s + "'");
  }
  return std::pair<int, int>{a, b};
}

struct ConvergenceArgs {
  nav::ConvergenceOptions o;
  std::string nodes = "3:100";
  bool json = false;
};

Status RunConvergence(ConvergenceArgs a) {
  OM_ASSIGN_OR_RETURN(auto range, ParseRange(a.nodes));
  a.o.nodes_min = range.first;
  a.o.nodes_max = range.second;
  OM_ASSIGN_OR_RETURN(std::vector<nav::ConvergencePoint> points, nav::RunConvergenceExperiment(a.o));
  json j = json::array();
  for (const auto& p : points) {
    j.push_back({{"nodes", p.nodes},
                 {"iterations", p.iterations ? json(*p.iterations) : json(nullptr)}});
  }
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& p : points) {
      std::cout << p.nodes << " nodes: "
                << (p.iterations ? std::to_string(*p.iterations) + " iterations" : "no convergence")
                << "\n";
    }
  }
  return Status::Ok();
}

struct EvalArgs {
  nav::PlaceEvalOptions o;
  std::string weights, signature = "box";
  bool json = false;
};

json FrameworkJson(const nav::FrameworkResult& f) {
  json pr = json::array();
  for (const auto& p : f.pr) {
    pr.push_back({{"threshold", p.threshold}, {"precision", p.precision}, {"recall", p.recall}});
  }
  return {{"recall_at_100_precision", f.recall_at_100_precision},
          {"true_positives", f.true_positives},
          {"type_i", f.type_i},
          {"type_ii", f.type_ii},
          {"true_negatives", f.true_negatives},
          {"precision_recall", pr}};
}

Status RunEval(EvalArgs a) {
  if (!a.weights.empty()) {
    OM_ASSIGN_OR_RETURN(a.o.weights, nav::LoadWeights(a.weights));
  }
  if (a.signature == "top60") a.o.signature = nav::SignatureKind::kTop60;
  else if (a.signature != "box") return InvalidArgument("--signature must be box or top60");
  OM_ASSIGN_OR_RETURN(nav::PlaceEvalResult r, nav::RunPlaceEval(a.o));
  const json j = {
      {"images", r.images},
      {"queries_with_loop", r.queries_with_loop},
      {"signature", a.signature},
      {"num_shifts", a.o.num_shifts},
      {"exclude_recent", a.o.exclude_recent},
      {"threshold_tr", a.o.rank.threshold_tr},
      {"filter", {{"F", a.o.filter.f}, {"G", a.o.filter.g}, {"H", a.o.filter.h}}},
      {"recall_at_100_precision",
       {{"rank", r.rank.recall_at_100_precision}, {"probabilistic", r.probabilistic.recall_at_100_precision}}},
      {"rank", FrameworkJson(r.rank)},
      {"probabilistic", FrameworkJson(r.probabilistic)},
      {"top1_hits", r.top1_hits},
      {"top1_chance_mean", r.top1_chance_mean},
      {"top1_chance_sd", r.top1_chance_sd},
      {"mean_score_true_pairs", r.mean_score_true},
      {"mean_score_other_pairs", r.mean_score_false},
      {"seconds_signatures", r.seconds_signatures},
      {"seconds_queries", r.seconds_queries},
  };
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

struct TrainArgs {
  std::string images, pairs, ground_truth, frames, out;
  int negatives_per_positive = 3;
  uint64_t seed = 1;
  int num_shifts = 1;
  bool json = false;
};

// Pairs file (docs/place.md): "QUERY TARGET LABEL" per line, file names
// relative to --images, LABEL 1 (same place) or 0; '#' starts a comment.
Result<std::vector<std::tuple<std::string, std::string, bool>>> LoadLabelledPairs(
    const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot open pairs file " + path);
  std::vector<std::tuple<std::string, std::string, bool>> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream is(line);
    std::string q, t, extra;
    int label = -1;
    if (!(is >> q)) continue;
    if (!(is >> t >> label) || (label != 0 && label != 1) || (is >> extra)) {
      return InvalidArgument(path + ":" + std::to_string(n) + ": expected 'QUERY TARGET 0|1'");
    }
    out.emplace_back(q, t, label == 1);
  }
  if (out.empty()) return InvalidArgument(path + ": no pairs");
  return out;
}

Status RunTrain(const TrainArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  OM_ASSIGN_OR_RETURN(std::vector<std::string> files, nav::ListImages(a.images));
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < files.size(); ++i) {
    by_name[std::filesystem::path(files[i]).filename().string()] = static_cast<int>(i);
  }
  std::vector<std::tuple<int, int, bool>> idx_pairs;
  if (!a.pairs.empty()) {
    OM_ASSIGN_OR_RETURN(auto named, LoadLabelledPairs(a.pairs));
    for (const auto& [q, t, m] : named) {
      auto iq = by_name.find(q), it = by_name.find(t);
      if (iq == by_name.end() || it == by_name.end()) {
        return NotFound(a.pairs + ": image '" + (iq == by_name.end() ? q : t) + "' is not in " + a.images);
      }
      idx_pairs.emplace_back(iq->second, it->second, m);
    }
  } else if (!a.ground_truth.empty() && !a.frames.empty()) {
    // Positives: every ground-truth pair; negatives: random pairs that are not.
    OM_ASSIGN_OR_RETURN(std::vector<int> frames, nav::LoadFramesFile(a.frames));
    OM_ASSIGN_OR_RETURN(auto gt, nav::LoadPairsFile(a.ground_truth));
    if (frames.size() != files.size()) return InvalidArgument("frames file does not match the images");
    std::map<int, int> seq;
    for (size_t i = 0; i < frames.size(); ++i) seq[frames[i]] = static_cast<int>(i);
    std::set<std::pair<int, int>> truth;
    for (const auto& [q, r] : gt) {
      if (seq.count(q) && seq.count(r)) truth.insert({seq[q], seq[r]});
    }
    for (const auto& [q, r] : truth) idx_pairs.emplace_back(q, r, true);
    std::mt19937_64 rng(a.seed);
    std::uniform_int_distribution<int> pick(0, static_cast<int>(files.size()) - 1);
    const size_t want = truth.size() * (1 + a.negatives_per_positive);
    for (int guard = 0; idx_pairs.size() < want && guard < 100 * static_cast<int>(want); ++guard) {
      const int q = pick(rng), r = pick(rng);
      if (q != r && std::abs(q - r) > 20 && !truth.count({q, r}) && !truth.count({r, q})) {
        idx_pairs.emplace_back(q, r, false);
      }
    }
  } else {
    return InvalidArgument("place train needs --pairs, or --ground-truth with --frames");
  }
  std::map<int, nav::ShiftedSignatures> sig;
  for (const auto& [q, t, m] : idx_pairs) {
    for (int i : {q, t}) {
      if (sig.count(i)) continue;
      const cv::Mat img = cv::imread(files[i], cv::IMREAD_COLOR);
      if (img.empty()) return DataLoss("cannot decode image " + files[i]);
      auto s = nav::ComputeShiftedSignatures(img, a.num_shifts);
      if (!s.ok()) return s.status().WithContext(files[i]);
      sig[i] = std::move(*s);
    }
  }
  // Each pair at the query shift that Table 1 scores best.
  const nav::HaarWeights table1 = nav::HaarWeights::Table1();
  std::vector<nav::TrainingPair> pairs;
  for (const auto& [q, t, m] : idx_pairs) {
    const auto& qs = sig[q].shifted;
    const nav::HaarSignature& target = sig[t].shifted[0];
    size_t best = 0;
    for (size_t s = 1; s < qs.size(); ++s) {
      if (nav::ScoreNaive(qs[s], target, table1) < nav::ScoreNaive(qs[best], target, table1)) best = s;
    }
    pairs.push_back({qs[best], target, m});
  }
  OM_ASSIGN_OR_RETURN(nav::TrainingResult r, nav::TrainWeights(pairs));
  if (!a.out.empty()) OM_RETURN_IF_ERROR(nav::SaveWeights(a.out, r.weights));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json w = json::array();
  for (int c = 0; c < nav::kChannels; ++c) w.push_back(r.weights.w[c]);
  const json j = {{"pairs", r.pairs},          {"matches", r.matches},
                  {"iterations", r.iterations}, {"log_likelihood", r.log_likelihood},
                  {"training_accuracy", r.training_accuracy}, {"intercept", r.intercept},
                  {"weights_yiq_bins0to5", w},  {"seconds", seconds},
                  {"out", a.out}};
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void AddPlace(CommandContext& ctx) {
  CLI::App* place = ctx.root.add_subcommand("place", "Haar-wavelet place recognition (docs/place.md)");
  place->require_subcommand(1);

  auto c = std::make_shared<ConvergenceArgs>();
  CLI::App* conv = place->add_subcommand(
      "convergence", "Section 4.2.3 of Lui & Jarvis 2012: iterations until the filter converges");
  conv->add_option("--F", c->o.filter.f, "F: discriminative score difference")->capture_default_str();
  conv->add_option("--G", c->o.filter.g, "G of Eq. (15)")->capture_default_str();
  conv->add_option("--H", c->o.filter.h, "H: virtual node score mean - H sigma")->capture_default_str();
  conv->add_option("--score", c->o.good_score, "score of the revisited node")->capture_default_str();
  conv->add_option("--others", c->o.other_score, "score of every other node")->capture_default_str();
  conv->add_option("--nodes", c->nodes, "map sizes MIN:MAX")->capture_default_str();
  conv->add_option("--max-iterations", c->o.max_iterations, "give up after")->capture_default_str();
  conv->add_flag("--json", c->json, "print a JSON list of {nodes, iterations}");
  ctx.OnRun(conv, [c] { return RunConvergence(*c); });

  auto e = std::make_shared<EvalArgs>();
  CLI::App* ev = place->add_subcommand("eval", "Both frameworks over an image sequence with loop ground truth");
  ev->add_option("--images", e->o.images_dir, "image folder (sequence in file-name order)")->required();
  ev->add_option("--ground-truth", e->o.ground_truth_path, "'query ref' pairs in frame numbering")->required();
  ev->add_option("--frames", e->o.frames_path, "original frame index of each image")->required();
  ev->add_option("--shifts", e->o.num_shifts, "query shifts: 36 for panoramas, 1 for perspective images")
      ->capture_default_str();
  ev->add_option("--exclude", e->o.exclude_recent, "e: newest images (with the query) not matched")
      ->capture_default_str();
  ev->add_option("--max-images", e->o.max_images, "use the first N images (0 = all)");
  ev->add_option("--weights", e->weights, "weights file (default Table 1)");
  ev->add_option("--signature", e->signature, "box (56x14 signs) or top60 (Jacobs 1995)")->capture_default_str();
  ev->add_option("--TR", e->o.rank.threshold_tr, "rank threshold")->capture_default_str();
  ev->add_option("--F", e->o.filter.f, "F")->capture_default_str();
  ev->add_option("--G", e->o.filter.g, "G")->capture_default_str();
  ev->add_option("--H", e->o.filter.h, "H")->capture_default_str();
  ev->add_flag("--json", e->json, "pretty-print the JSON");
  ctx.OnRun(ev, [e] { return RunEval(*e); });

  auto t = std::make_shared<TrainArgs>();
  CLI::App* tr = place->add_subcommand("train", "Fit Eq. (1) weights by logistic regression");
  tr->add_option("--images", t->images, "image folder")->required();
  tr->add_option("--pairs", t->pairs, "labelled pairs file: QUERY TARGET 0|1 per line");
  tr->add_option("--ground-truth", t->ground_truth, "or: 'query ref' positives (with --frames)");
  tr->add_option("--frames", t->frames, "original frame index of each image");
  tr->add_option("--negatives", t->negatives_per_positive, "random negatives per positive")->capture_default_str();
  tr->add_option("--seed", t->seed, "seed of the negative sampler")->capture_default_str();
  tr->add_option("--shifts", t->num_shifts, "query shifts (36 for panoramas)")->capture_default_str();
  tr->add_option("--out", t->out, "weights file to write");
  tr->add_flag("--json", t->json, "pretty-print the JSON");
  ctx.OnRun(tr, [t] { return RunTrain(*t); });
}

OMNIMERGE_COMMAND(place, AddPlace);

}  // namespace
}  // namespace omnimerge::app
