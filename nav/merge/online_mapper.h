// The online map-merging system of Tungadi et al. (seed 000, Fig. 3), as one
// SensorSink: EKF SLAM over reference scans (nav/slam), Haar place
// recognition with the probabilistic framework over the current map and
// every loaded map (nav/place), validation by PSM started from the heading
// the match suggests (nav/scan), then a loop closure (EKF update) or a merge
// by state augmentation (nav/merge/state_augmentation.h) with the
// topological graphs joined.
//
// Every reference scan gets the panorama of the first raw image stamped at
// or after it (WantsImage() asks for one); if none comes within
// max_image_age_s the reference is mapped but not recognised (counted in
// problems()).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nav/map/saved_map.h"
#include "nav/omni/panorama.h"
#include "nav/place/haar_signature.h"
#include "nav/place/place_filter.h"
#include "nav/scan/psm.h"
#include "robot/robot_description.h"
#include "robot/sensor_sink.h"

namespace omnimerge::nav {

// The heading of the current robot relative to the matched reference's robot
// (X_RC.theta, rad) for a best place-recognition shift. nav/omni panoramas
// run azimuth counter-clockwise with DEcreasing column, so a query shifted
// left by s columns-of-10-degrees matches when the robot is turned +s * 10
// degrees: the opposite sign of RelativeHeadingRad (written for panoramas
// whose azimuth grows with the column). tests/place_heading_test.cc renders
// both and checks.
double PanoramaHeadingRad(int shift);

// A saved map's optional SHFT section, per reference (nullopt where the map
// has none); DataLoss naming the map when a label lies beyond its references
// or a reference has some but not all of the shifts.
Result<std::vector<std::optional<ShiftedSignatures>>> DecodeShiftedSignatures(const SavedMap& map);

struct OnlineMapperOptions {
  double reference_spacing_m = 0.7;   // m of travel between reference scans (seed 000)
  double accept_posterior = 0.5;      // a place hypothesis is acted on above this posterior
  double max_image_age_s = 1.0;       // s
  bool measure_exhaustive = true;     // time exhaustive PSM at each merge (seed 000 Fig. 12)
  // EKF re-observation; stricter on overlap than the matcher's default, as a
  // wrong re-observation is never undone.
  PsmOptions psm = {.min_overlap = 0.4, .orientation_hypotheses = 1};  // from the prediction: one heading
  // PSM validating a place-recognition match, stricter than re-observation:
  // a true revisit lies within 0.5 m of the reference (seed 001), so the
  // match may not move far from the heading-only guess, and most of the two
  // scans must overlap. One heading (psm.h, "Orientation hypotheses"): with
  // three, 36 merge datasets gave the same merges, misses and false merges
  // at 1.5x the merge time (docs/BENCHMARKS.md).
  PsmOptions validation_psm = {.min_overlap = 0.5, .max_mean_residual_m = 0.05,
                               .max_correction_m = 1.0, .orientation_hypotheses = 1};
  // A validated match must put the current reference this close to the
  // matched one (seed 001: a true revisit is within 0.5 m; 0.05 m kept for
  // the match's own error). Farther matches may be right geometrically, but
  // they are not revisits of that node; the next reference tries again.
  double max_revisit_m = 0.45;        // m
  double loop_gate_chi2 = 30;         // EKF innovation gate for loop closures (3 dof)
  // A merge needs this many consecutive references matched to the same
  // loaded map with consistent transforms (the Bayes filter's belief alone
  // can be fooled by perceptual aliasing, e.g. the regular rows of bench legs
  // in G15; each further reference costs 0.7 m of travel).
  int merge_confirmations = 3;
  double confirm_translation_m = 0.3;  // m, agreement of the X_M2M1 estimates
  double confirm_rotation_rad = 0.1;   // rad
  // A confirmed merge is still refused when the maps contradict each other
  // (nav/map/occupancy_grid.h CheckMapConsistency): more than this share of
  // the current map's beam ends, put into the loaded map by the merge, land on
  // space the loaded map saw through. Measured in the built-in floor: true
  // merges 0.03-0.04, merges with G15 turned by 180 degrees (its benches are
  // symmetric) 0.27-0.30.
  double max_merge_contradiction = 0.15;  // [0, 1]
  PlaceFilterOptions filter = {.exclude_recent = 5};
  PanoramaOptions panorama;

  Status Validate() const;
};

struct MapperEvent {
  enum class Kind { kLoopClosure, kMerge, kRejected };
  Kind kind = Kind::kRejected;
  Time stamp;
  int reference = -1;        // the new reference (landmark index at that time)
  int map = -1;              // -1: current map; else index of the loaded map (load order)
  int matched = -1;          // matched reference in that map's own numbering (current: landmark)
  double posterior = 0;      // of the chosen node
  int shift = 0;             // place-recognition shift (10 degree steps)
  std::string reason;        // rejected: why PSM refused
  Pose2 X_match;             // PSM: current reference in the matched reference's frame
  Pose2 X_M2M1;              // merges: the current map's frame in the loaded map's frame
  Pose2 X_M1R;               // merges: the current reference's estimate then (current frame)
  std::vector<double> posterior_all;  // [new place, node 0, ...] when the decision was made
  double query_ms = 0;       // ms, place-recognition query + filter for this reference
  double exhaustive_ms = 0;  // ms, merges: PSM against every reference of that map
  double contradiction = -1; // merges (and those refused for it): share of the current map's beam ends on
                             // the loaded map's free space, [0, 1]; -1 = not checked
  int64_t evidence_beams = 0;  // beam ends of that check that landed on the loaded map's known cells
};

// Where a landmark of the state came from.
struct ReferenceOrigin {
  int map = -1;    // -1: made in this run; else index of the loaded map
  int index = -1;  // index in that map (this run: order of creation)
  Time stamp;      // when it was taken
};

class OnlineMapper : public SensorSink {
 public:
  static Result<std::unique_ptr<OnlineMapper>> Create(const RobotDescription& robot,
                                                      const OnlineMapperOptions& options);
  ~OnlineMapper() override;

  // Loads an earlier map (any number, before or during the run).
  Status AddLoadedMap(const SavedMap& map);

  void AddScan(std::string_view sensor_id, const LaserScan& scan) override;
  void AddImage(std::string_view sensor_id, const OmniImage& image) override;
  void AddOdometry(const Odometry& odometry) override;

  // The place signatures of the reference that waits for its image, instead
  // of the image (replaying a saved map, nav/merge/map_replay.h); ignored
  // when no reference waits or it is newer than `stamp`.
  void AddReferenceSignatures(Time stamp, const ShiftedSignatures& signatures);

  // True while a new reference scan waits for its image: the camera should
  // capture now ("an image on request", as the seeds take one per reference).
  bool WantsImage() const;

  const std::vector<MapperEvent>& events() const;
  const std::vector<ReferenceOrigin>& origins() const;  // one per landmark of the state
  Pose2 RobotPose() const;                              // X_MB, current map frame
  int references() const;
  double mean_query_ms() const;
  // The current (merged) map, ready to save.
  Result<SavedMap> Snapshot(const std::string& name) const;
  // Non-fatal troubles, counted ("12 x reference without an image").
  std::vector<std::string> problems() const;

 private:
  struct Impl;
  explicit OnlineMapper(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnimerge::nav
