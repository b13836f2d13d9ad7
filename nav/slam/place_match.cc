#include "nav/slam/place_match.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omnimerge::nav {

Status PlaceSearchOptions::Validate() const {
  OM_RETURN_IF_ERROR(signature.Validate());
  if (!(min_path_m >= 0) || !(max_distance_m > 0) || candidates < 0 || !(radius_per_m >= 0) ||
      !(rotation_per_m >= 0) || !(max_rotation_rad > 0) || !(ambiguity_m >= 0) ||
      !(ambiguity_residual_ratio >= 1) || !(agree_m > 0) || !(agree_rad > 0)) {
    return InvalidArgument("place search: distances, bounds and agreements must be > 0 (ratio >= 1)");
  }
  return Status::Ok();
}

std::vector<std::tuple<double, int, double>> BestPlaceCandidates(
    std::vector<std::tuple<double, int, double>> all, const PlaceSearchOptions& o) {
  std::erase_if(all, [&](const auto& c) { return !(std::get<0>(c) <= o.max_distance_m); });
  const size_t take = std::min<size_t>(all.size(), o.candidates);
  std::partial_sort(all.begin(), all.begin() + take, all.end());
  all.resize(take);
  return all;
}

std::optional<ScanPlaceMatch> MatchPlace(const ScanStepMatcher& matcher, const PolarScan& ref, const PolarScan& cur,
                                     double heading_rad, double ring_m, double min_overlap,
                                     const PlaceSearchOptions& o) {
  const auto match = [&](const Pose2& start) {
    std::optional<ScanStep> m = matcher.MatchFrom(ref, cur, start);
    if (m && m->overlap < min_overlap) m.reset();
    return m;
  };
  // Same place, heading from the signature: X_BjBi = X_BS * (0, 0, theta) * X_BS^-1.
  const Pose2& X_BS = cur.X_BS;
  const Pose2 guess = X_BS * Pose2{0, 0, heading_rad} * X_BS.Inverse();
  std::optional<ScanStep> m = match(guess);
  for (int g = 0; g < 8 && !m && ring_m > 0; ++g) {
    const double a = g * std::numbers::pi / 4;
    m = match({guess.x + ring_m * std::cos(a), guess.y + ring_m * std::sin(a), guess.theta});
  }
  if (!m) return std::nullopt;
  ScanPlaceMatch out{std::move(*m), {}};
  out.rivals = PlaceRivals(match, out.match, o);
  return out;
}

std::vector<ScanStep> PlaceRivals(const std::function<std::optional<ScanStep>(const Pose2&)>& match_from,
                                  const ScanStep& match, const PlaceSearchOptions& o) {
  std::vector<ScanStep> rivals;
  const Pose2& X = match.X_PC;
  for (int g = 0; g < 4 && o.ambiguity_m > 0; ++g) {
    const double a = g * std::numbers::pi / 2;
    std::optional<ScanStep> other =
        match_from({X.x + o.ambiguity_m * std::cos(a), X.y + o.ambiguity_m * std::sin(a), X.theta});
    if (other && TranslationDistance(other->X_PC, X) > 0.5 * o.ambiguity_m &&
        other->residual_m <= o.ambiguity_residual_ratio * match.residual_m) {
      rivals.push_back(std::move(*other));
    }
  }
  return rivals;
}

double PlaceCorrectionRadius(double path_m, double base_radius_m, const PlaceSearchOptions& o) {
  return base_radius_m + o.radius_per_m * path_m;
}

bool WithinPlaceCorrection(const Pose2& implied, const Pose2& estimate, double path_m, double base_radius_m,
                           const PlaceSearchOptions& o) {
  return TranslationDistance(implied, estimate) <= PlaceCorrectionRadius(path_m, base_radius_m, o) &&
         RotationDistance(implied, estimate) <= std::min(o.max_rotation_rad, 0.2 + o.rotation_per_m * path_m);
}

bool PlacesAgree(const Pose2& a, const Pose2& b, double extra_m, const PlaceSearchOptions& o) {
  return TranslationDistance(a, b) <= o.agree_m + extra_m && RotationDistance(a, b) <= o.agree_rad;
}

}  // namespace omnimerge::nav
