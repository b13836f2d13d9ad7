// The outcome of a scenario run judged against simulator ground truth, and
// how it is written: result.json (docs/scenarios.md, version 1), pictures,
// and a self-contained report.html.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::app {

// One decision of the online merging system, judged.
struct JudgedEvent {
  std::string kind;            // "loop_closure", "merge" or "rejected"
  double time_s = 0;           // s, simulated
  int reference = -1;          // current reference scan
  std::string map;             // "current" or the loaded map's name
  int matched_reference = -1;  // reference index in that map
  double posterior = 0;        // posterior of the winning place hypothesis
  std::string reason;          // why PSM rejected it (rejected only)
  bool correct = false;        // ground truth within revisit_radius of the matched reference
  double gt_distance_m = 0;    // m, ground-truth distance to the matched reference
  Point2 where_W;              // m, robot ground truth when it happened
  double match_error_m = 0;    // accepted: PSM relative pose vs the ground-truth one, m
  double match_error_deg = 0;  // deg
  double transform_error_m = 0;    // merges: error of the merge transform, m
  double transform_error_deg = 0;  // merges: deg
  double drift_m = 0;              // merges: error of the current reference's estimate then, m
  double drift_deg = 0;            // merges: deg
  double contradiction = -1;       // merges and merges refused for it: [0, 1] (nav MapperEvent), -1 = not checked
  std::vector<double> posterior_all;  // merges: [new place, node 0, node 1, ...]
};

struct RunReport {
  std::string scenario;
  std::string run;
  uint64_t seed = 0;
  double wall_seconds = 0;        // s, whole run including preparation
  double simulated_seconds = 0;   // s, of the run under test
  double revisit_radius_m = 0.5;  // m, seed 001's definition of a true revisit
  std::vector<JudgedEvent> events;
  std::vector<Point2> false_negatives_W;  // true revisits that were not detected
  std::vector<std::string> loaded_maps;   // names, in load order
  std::vector<std::string> reachable_maps_missed;  // visited (within radius) but never merged
  int references = 0;
  double map_rms_error_m = 0;     // m, reference positions after rigid alignment to ground truth
  double acceptance_index = 0;    // Birk & Carpin omega of the final map vs the ground-truth map
  double place_query_ms = 0;      // ms, mean time of one place-recognition query
  double exhaustive_match_ms = 0; // ms, mean time of PSM against every reference instead (Fig. 12)
  cv::Mat map_picture;            // BGR, drawn by the runner
  std::vector<cv::Mat> posterior_pictures;  // one per merge
  std::vector<std::string> problems;        // non-fatal troubles, counted and reported

  int Count(const std::string& kind, bool correct) const;
};

// Draws the posterior over [new place, nodes...] as a bar chart (Fig. 5(c)).
cv::Mat DrawPosterior(const std::vector<double>& posterior, const std::string& title);

// Writes result.json, map.png, posterior_<k>.png and report.html into `dir`.
Status WriteRunReport(const RunReport& report, const std::string& dir);

}  // namespace omnimerge::app
