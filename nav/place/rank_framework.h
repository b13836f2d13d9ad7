// The rank-based framework of Lui & Jarvis 2012 (seed 001, section 4.1).
//
// Scores (Eq. (1), smaller is better) are ranked in ascending order; the top
// S that are below TR are candidates. A candidate then has to pass the
// caller's gates, in the seed's order: its node lies inside the circle around
// the robot's estimated position whose radius is the position uncertainty,
// and its image shares more than TS feature correspondences (SURF in the seed)
// with the query. Gates are hooks because nav/place knows neither poses nor
// features; an unset hook passes everything.
// Reading: "selects the top S matches that are smaller than TR" is applied
// first and the gates filter those S (the feature gate is the expensive one),
// so at most S candidates come back, best first.
#pragma once

#include <functional>
#include <vector>

#include "nav/place/signature_database.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct RankOptions {
  int top_s = 5;                // S: candidates kept (>= 1)
  double threshold_tr = -200;   // TR: scores must be below it (Eq. (1) units)
  int min_features_ts = 19;     // TS: a candidate needs more than TS correspondences

  Status Validate() const;
  template <class V>
  void Fields(V& v) {
    v("top_s", top_s, "S: candidates kept");
    v("threshold_tr", threshold_tr, "TR: Haar score threshold (smaller is better)");
    v("min_features_ts", min_features_ts, "TS: feature correspondences needed (more than)");
  }
};

struct RankGates {
  // True when database entry `m` is inside the robot's uncertainty circle.
  std::function<bool(const PlaceMatch& m)> in_uncertainty_circle;
  // Feature correspondences between the query and entry `m`'s image.
  std::function<int(const PlaceMatch& m)> feature_matches;
};

// Candidates among `matches` (any order), best first.
std::vector<PlaceMatch> RankCandidates(std::vector<PlaceMatch> matches, const RankOptions& options,
                                       const RankGates& gates = {});

}  // namespace omnimerge::nav
