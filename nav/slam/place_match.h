// Laser place matching shared by the pose graph's place search
// (pose_graph.h) and the EKF's (ekf_slam.h): which older scans a scan's place
// signature proposes, the PSM match that checks one, and the bounds on the
// correction it may imply.
//
// A candidate is an older scan at least `min_path_m` of path back whose
// signature (nav/slam/scan_signature.h) is within `max_distance_m`; the
// `candidates` most similar are matched. MatchPlace: PSM of the current scan
// against the candidate from the same place turned by the signature's heading
// (X_BjBi = X_BS (0, 0, theta) X_BS^-1), then from 8 starts `ring_m` around it
// when that fails; a match overlapping less than `min_overlap` is none. Its
// rivals: what PSM started `ambiguity_m` off in any of 4 directions finds
// elsewhere (over half of that away) with a residual within
// `ambiguity_residual_ratio` of the match's: a corridor's alias. A match
// moving the scan more than base + `radius_per_m` * path, or turning it more
// than 0.2 rad + `rotation_per_m` * path (at most `max_rotation_rad`: a
// symmetric corridor seen both ways is an alias at pi), from where the map has
// it is refused (WithinPlaceCorrection). Two predictions agree within
// `agree_m` and `agree_rad`.
#pragma once

#include <functional>
#include <optional>
#include <tuple>
#include <vector>

#include "nav/slam/scan_odometry.h"
#include "nav/slam/scan_signature.h"

namespace omnimerge::nav {

struct PlaceSearchOptions {
  ScanSignatureOptions signature;        // place signatures
  double min_path_m = 10.0;              // m of path between a scan and its candidates
  double max_distance_m = 0.3;           // m, signature distance a candidate needs
  int candidates = 3;                    // PSM-validated candidates per scan
  double radius_per_m = 0.1;             // m of allowed correction per m of path
  double rotation_per_m = 0.01;          // rad of allowed heading correction per m of path, over 0.2 rad ...
  double max_rotation_rad = 1.0;         // ... capped
  double ambiguity_m = 1.0;              // m, starts this far off must not find another pose as good (0 = no check)
  double ambiguity_residual_ratio = 1.25;  // "as good": residual within this factor
  double agree_m = 0.3;                  // m, how well two predictions must agree ...
  double agree_rad = 0.1;                // rad

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("signature", signature, "place signatures");
    v("min_path", min_path_m, "m");
    v("max_distance", max_distance_m, "m");
    v("candidates", candidates, "matches");
    v("radius_per_m", radius_per_m, "m/m");
    v("rotation_per_m", rotation_per_m, "rad/m");
    v("max_rotation", max_rotation_rad, "rad");
    v("ambiguity", ambiguity_m, "m");
    v("ambiguity_residual_ratio", ambiguity_residual_ratio, "factor");
    v("agree", agree_m, "m");
    v("agree_rotation", agree_rad, "rad");
  }
};

// The `candidates` best of (signature distance, index, heading rad) with a
// distance within max_distance_m, most similar first.
std::vector<std::tuple<double, int, double>> BestPlaceCandidates(
    std::vector<std::tuple<double, int, double>> all, const PlaceSearchOptions& options);

struct ScanPlaceMatch {
  ScanStep match;               // cur's base in ref's base
  std::vector<ScanStep> rivals; // other poses PSM fits about as well (see above)
};

// The rivals of `match` (see above): `match_from` is PSM from a start,
// nullopt when it fails.
std::vector<ScanStep> PlaceRivals(const std::function<std::optional<ScanStep>(const Pose2&)>& match_from,
                                  const ScanStep& match, const PlaceSearchOptions& options);

// nullopt: PSM found no match overlapping min_overlap (fraction).
std::optional<ScanPlaceMatch> MatchPlace(const ScanStepMatcher& matcher, const PolarScan& ref, const PolarScan& cur,
                                     double heading_rad, double ring_m, double min_overlap,
                                     const PlaceSearchOptions& options);

// The translation a loop over `path_m` of travel may correct (see above): m.
double PlaceCorrectionRadius(double path_m, double base_radius_m, const PlaceSearchOptions& options);

// Whether `implied` (where a match puts the scan) is within the correction a
// loop over `path_m` of travel may need from `estimate` (see above).
bool WithinPlaceCorrection(const Pose2& implied, const Pose2& estimate, double path_m, double base_radius_m,
                           const PlaceSearchOptions& options);

// Whether two poses agree within agree_m + extra_m and agree_rad.
bool PlacesAgree(const Pose2& a, const Pose2& b, double extra_m, const PlaceSearchOptions& options);

}  // namespace omnimerge::nav
