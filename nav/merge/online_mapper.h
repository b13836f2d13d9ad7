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
#include <string>
#include <vector>

#include "nav/map/saved_map.h"
#include "nav/omni/panorama.h"
#include "nav/place/place_filter.h"
#include "nav/scan/psm.h"
#include "robot/robot_description.h"
#include "robot/sensor_sink.h"

namespace omnimerge::nav {

struct OnlineMapperOptions {
  double reference_spacing_m = 0.7;   // m of travel between reference scans (seed 000)
  double accept_posterior = 0.5;      // a place hypothesis is acted on above this posterior
  double max_image_age_s = 1.0;       // s
  bool measure_exhaustive = true;     // time exhaustive PSM at each merge (seed 000 Fig. 12)
  PsmOptions psm;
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
  std::vector<double> posterior_all;  // [new place, node 0, ...] when the decision was made
  double query_ms = 0;       // ms, place-recognition query + filter for this reference
  double exhaustive_ms = 0;  // ms, merges: PSM against every reference of that map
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
