// Accuracy of the two frameworks over an image sequence with loop-closure
// ground truth (e.g. ../shared/data/places/lip6_outdoor_mini/).
//
// Inputs: a folder of images, taken in file-name order as the sequence; a
// frames file (one original frame index per image, '#' comments) and a
// ground-truth file of "query ref" lines in those original indices.
// Consecutive original indices are neighbours in the topological graph.
// Image t is queried against images 0 .. t - e (e = exclude_recent, counting
// image t itself), then added.
// Outcomes per query q (loop = a ground-truth ref of q is a candidate):
//   detection in ground truth           -> true positive
//   detection not in ground truth       -> Type I (false positive)
//   no detection and a loop exists      -> Type II (false negative)
//   no detection and no loop            -> true negative
// Rank-based: a detection is the best candidate with score < TR (S = 1, no
// gates). Probabilistic: the filter's argmax when it is a node.
// Precision-recall points sweep the rank threshold over the best scores, and
// the posterior probability of the filter's argmax node.
#pragma once

#include <string>
#include <vector>

#include "nav/place/haar_score.h"
#include "nav/place/place_filter.h"
#include "nav/place/rank_framework.h"
#include "robot/status.h"

namespace omnimerge::nav {

enum class SignatureKind { kBox, kTop60 };

struct PlaceEvalOptions {
  std::string images_dir;
  std::string ground_truth_path;
  std::string frames_path;
  int num_shifts = 1;          // 36 for panoramas; 1 for perspective images
  int exclude_recent = 10;     // e, in images (>= 1: the query itself)
  int max_images = 0;          // 0 = all
  SignatureKind signature = SignatureKind::kBox;
  HaarWeights weights = HaarWeights::Table1();
  RankOptions rank;            // TR used for the Type I/II counts
  PlaceFilterOptions filter;   // F, G, H (exclude_recent is set from above)

  Status Validate() const;
};

struct PrPoint {
  double threshold = 0;
  double precision = 0;
  double recall = 0;
};

struct FrameworkResult {
  int true_positives = 0, type_i = 0, type_ii = 0, true_negatives = 0;
  double recall_at_100_precision = 0;
  std::vector<PrPoint> pr;  // one point per distinct detection confidence
};

struct PlaceEvalResult {
  int images = 0;
  int queries_with_loop = 0;
  FrameworkResult rank, probabilistic;
  // Best-candidate accuracy on queries that have a loop, against chance:
  int top1_hits = 0;
  double top1_chance_mean = 0, top1_chance_sd = 0;  // binomial under random ranking
  // Mean score of ground-truth pairs vs other candidate pairs.
  double mean_score_true = 0, mean_score_false = 0;
  double seconds_signatures = 0, seconds_queries = 0;
};

Result<PlaceEvalResult> RunPlaceEval(const PlaceEvalOptions& options);

// Lists image files (png, jpg, jpeg, ppm, pgm, bmp) of `dir`, sorted by name.
Result<std::vector<std::string>> ListImages(const std::string& dir);
// "query ref" pairs (original indices), '#' comments.
Result<std::vector<std::pair<int, int>>> LoadPairsFile(const std::string& path);
// One integer per line, '#' comments.
Result<std::vector<int>> LoadFramesFile(const std::string& path);

}  // namespace omnimerge::nav
