#include "nav/place/place_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "nav/place/signature_database.h"

namespace omnimerge::nav {
namespace {

namespace fs = std::filesystem;

struct Candidate {
  double confidence = 0;  // larger = more confident
  bool correct = false;
  bool valid = false;
};

FrameworkResult Summarise(const std::vector<Candidate>& cands, int with_loop) {
  FrameworkResult r;
  std::vector<Candidate> c;
  for (const Candidate& x : cands) {
    if (x.valid) c.push_back(x);
  }
  std::stable_sort(c.begin(), c.end(),
                   [](const Candidate& a, const Candidate& b) { return a.confidence > b.confidence; });
  int tp = 0, fp = 0;
  std::vector<PrPoint> all;
  for (size_t i = 0; i < c.size(); ++i) {
    (c[i].correct ? tp : fp) += 1;
    if (i + 1 < c.size() && c[i + 1].confidence == c[i].confidence) continue;
    PrPoint p;
    p.threshold = c[i].confidence;
    p.precision = static_cast<double>(tp) / (tp + fp);
    p.recall = with_loop > 0 ? static_cast<double>(tp) / with_loop : 0.0;
    if (fp == 0) r.recall_at_100_precision = p.recall;
    all.push_back(p);
  }
  const size_t step = std::max<size_t>(1, all.size() / 40);
  for (size_t i = 0; i < all.size(); i += step) r.pr.push_back(all[i]);
  if (!all.empty() && (all.size() - 1) % step != 0) r.pr.push_back(all.back());
  return r;
}

void Count(FrameworkResult& r, bool detected, bool correct, bool has_loop) {
  if (detected) {
    (correct ? r.true_positives : r.type_i) += 1;
  } else {
    (has_loop ? r.type_ii : r.true_negatives) += 1;
  }
}

Result<std::vector<int>> ReadInts(const std::string& path, int per_line,
                                  std::vector<std::pair<int, int>>* pairs) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot open " + path);
  std::vector<int> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream is(line);
    std::vector<long> v;
    long x;
    while (is >> x) v.push_back(x);
    std::string rest;
    is.clear();
    if (is >> rest) return InvalidArgument(path + ":" + std::to_string(n) + ": not a number: '" + rest + "'");
    if (v.empty()) continue;
    if (static_cast<int>(v.size()) != per_line) {
      return InvalidArgument(path + ":" + std::to_string(n) + ": expected " +
                             std::to_string(per_line) + " integers, got " + std::to_string(v.size()));
    }
    if (pairs) pairs->push_back({static_cast<int>(v[0]), static_cast<int>(v[1])});
    else out.push_back(static_cast<int>(v[0]));
  }
  return out;
}

}  // namespace

Status PlaceEvalOptions::Validate() const {
  if (images_dir.empty()) return InvalidArgument("place eval needs an images folder");
  if (ground_truth_path.empty()) return InvalidArgument("place eval needs a ground-truth file");
  if (frames_path.empty()) return InvalidArgument("place eval needs a frames file");
  if (num_shifts < 1 || num_shifts > kNumShifts) return InvalidArgument("num_shifts must be in [1, 36]");
  if (exclude_recent < 1) return InvalidArgument("exclude_recent must be >= 1 (the query itself)");
  if (max_images < 0) return InvalidArgument("max_images must be >= 0");
  OM_RETURN_IF_ERROR(weights.Validate());
  OM_RETURN_IF_ERROR(rank.Validate());
  return filter.Validate();
}

Result<std::vector<std::string>> ListImages(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return NotFound("image folder " + dir + " does not exist");
  static const std::set<std::string> kExt = {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".bmp"};
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && kExt.count(ext)) out.push_back(e.path().string());
  }
  if (ec) return IoError("cannot list " + dir + ": " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty()) return NotFound("no images in " + dir);
  return out;
}

Result<std::vector<std::pair<int, int>>> LoadPairsFile(const std::string& path) {
  std::vector<std::pair<int, int>> pairs;
  OM_RETURN_IF_ERROR(ReadInts(path, 2, &pairs).status());
  return pairs;
}

Result<std::vector<int>> LoadFramesFile(const std::string& path) {
  return ReadInts(path, 1, nullptr);
}

Result<PlaceEvalResult> RunPlaceEval(const PlaceEvalOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  OM_ASSIGN_OR_RETURN(std::vector<std::string> files, ListImages(o.images_dir));
  OM_ASSIGN_OR_RETURN(std::vector<int> frames, LoadFramesFile(o.frames_path));
  OM_ASSIGN_OR_RETURN(auto gt_pairs, LoadPairsFile(o.ground_truth_path));
  if (frames.size() != files.size()) {
    return InvalidArgument(o.frames_path + " lists " + std::to_string(frames.size()) +
                           " frames but " + o.images_dir + " holds " + std::to_string(files.size()) +
                           " images");
  }
  const int n = o.max_images > 0 ? std::min<int>(o.max_images, files.size()) : files.size();
  std::map<int, int> seq_of;  // original index -> sequence index
  for (int i = 0; i < n; ++i) seq_of[frames[i]] = i;
  std::vector<std::set<int>> truth(n);
  for (const auto& [q, r] : gt_pairs) {
    auto a = seq_of.find(q), b = seq_of.find(r);
    if (a != seq_of.end() && b != seq_of.end()) truth[a->second].insert(b->second);
  }

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ShiftedSignatures> box(n);
  std::vector<Top60Signature> top(n);
  for (int i = 0; i < n; ++i) {
    const cv::Mat img = cv::imread(files[i], cv::IMREAD_COLOR);
    if (img.empty()) return DataLoss("cannot decode image " + files[i]);
    auto prepared = PreparePanorama(img);
    if (!prepared.ok()) return prepared.status().WithContext(files[i]);
    if (o.signature == SignatureKind::kBox) {
      box[i] = ComputeShiftedSignatures(*prepared, o.num_shifts);
    } else {
      top[i] = ComputeTop60Signature(*prepared, 0);
    }
  }
  const auto t1 = std::chrono::steady_clock::now();

  PlaceEvalResult res;
  res.images = n;
  SignatureDatabase db;
  PlaceGraph graph;
  PlaceFilterOptions fo = o.filter;
  fo.exclude_recent = o.exclude_recent;
  PlaceFilter filter(fo, &graph);
  std::vector<Candidate> rank_c(n), prob_c(n);
  double sum_true = 0, sum_false = 0;
  long n_true = 0, n_false = 0;
  double chance_var = 0;
  for (int t = 0; t < n; ++t) {
    graph.AddNode();
    if (t > 0 && frames[t] == frames[t - 1] + 1) OM_RETURN_IF_ERROR(graph.Connect(t - 1, t));
    const int m = std::max(0, t + 1 - o.exclude_recent);  // candidates 0..m-1
    std::vector<double> scores(t + 1, 0.0);
    std::vector<int> shifts(m, 0);
    if (o.signature == SignatureKind::kBox) {
      const auto matches = db.Query(box[t], o.weights, ScorerKind::kAuto, 0, m);
      for (int i = 0; i < m; ++i) scores[i] = matches[i].score;
    } else {
      for (int i = 0; i < m; ++i) scores[i] = ScoreTop60(top[t], top[i], o.weights);
    }
    int has_loop_refs = 0;
    for (int r : truth[t]) has_loop_refs += r < m ? 1 : 0;
    const bool has_loop = has_loop_refs > 0;
    res.queries_with_loop += has_loop ? 1 : 0;
    // Rank-based, S = 1.
    int best = -1;
    for (int i = 0; i < m; ++i) {
      if (best < 0 || scores[i] < scores[best]) best = i;
      (truth[t].count(i) ? sum_true : sum_false) += scores[i];
      ++(truth[t].count(i) ? n_true : n_false);
    }
    if (best >= 0) {
      const bool correct = truth[t].count(best) > 0;
      rank_c[t] = {-scores[best], correct, true};
      Count(res.rank, scores[best] < o.rank.threshold_tr, correct, has_loop);
      if (has_loop) {
        res.top1_hits += correct ? 1 : 0;
        const double p = static_cast<double>(has_loop_refs) / m;
        res.top1_chance_mean += p;
        chance_var += p * (1 - p);
      }
    } else {
      Count(res.rank, false, false, has_loop);
    }
    // Probabilistic.
    OM_ASSIGN_OR_RETURN(PlaceDecision d, filter.Update(scores));
    const auto& post = filter.posterior();
    int best_node = -1;
    for (int i = 0; i + 1 < static_cast<int>(post.size()); ++i) {
      if (best_node < 0 || post[1 + i] > post[1 + best_node]) best_node = i;
    }
    if (best_node >= 0) prob_c[t] = {post[1 + best_node], truth[t].count(best_node) > 0, true};
    Count(res.probabilistic, d.node >= 0, d.node >= 0 && truth[t].count(d.node) > 0, has_loop);
    if (o.signature == SignatureKind::kBox) db.Add(box[t].shifted[0], frames[t]);
  }
  const auto t2 = std::chrono::steady_clock::now();
  res.top1_chance_sd = std::sqrt(chance_var);
  res.mean_score_true = n_true ? sum_true / n_true : 0;
  res.mean_score_false = n_false ? sum_false / n_false : 0;
  const FrameworkResult rank_counts = res.rank, prob_counts = res.probabilistic;
  res.rank = Summarise(rank_c, res.queries_with_loop);
  res.probabilistic = Summarise(prob_c, res.queries_with_loop);
  auto copy_counts = [](FrameworkResult& dst, const FrameworkResult& src) {
    dst.true_positives = src.true_positives;
    dst.type_i = src.type_i;
    dst.type_ii = src.type_ii;
    dst.true_negatives = src.true_negatives;
  };
  copy_counts(res.rank, rank_counts);
  copy_counts(res.probabilistic, prob_counts);
  res.seconds_signatures = std::chrono::duration<double>(t1 - t0).count();
  res.seconds_queries = std::chrono::duration<double>(t2 - t1).count();
  return res;
}

}  // namespace omnimerge::nav
