#include "nav/place/rank_framework.h"

#include <algorithm>
#include <cmath>

namespace omnimerge::nav {

Status RankOptions::Validate() const {
  if (top_s < 1) return InvalidArgument("rank top_s must be >= 1, got " + std::to_string(top_s));
  if (!std::isfinite(threshold_tr)) return InvalidArgument("rank threshold_tr must be finite");
  if (min_features_ts < 0) return InvalidArgument("rank min_features_ts must be >= 0");
  return Status::Ok();
}

std::vector<PlaceMatch> RankCandidates(std::vector<PlaceMatch> matches, const RankOptions& o,
                                       const RankGates& gates) {
  std::stable_sort(matches.begin(), matches.end(),
                   [](const PlaceMatch& a, const PlaceMatch& b) { return a.score < b.score; });
  std::vector<PlaceMatch> out;
  for (size_t i = 0; i < matches.size() && static_cast<int>(i) < o.top_s; ++i) {
    const PlaceMatch& m = matches[i];
    if (!(m.score < o.threshold_tr)) break;
    if (gates.in_uncertainty_circle && !gates.in_uncertainty_circle(m)) continue;
    if (gates.feature_matches && gates.feature_matches(m) <= o.min_features_ts) continue;
    out.push_back(m);
  }
  return out;
}

}  // namespace omnimerge::nav
