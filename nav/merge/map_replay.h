// Offline merging of saved maps through the online merging system itself:
// a saved map is replayed as if its robot drove it again, reference by
// reference, into an OnlineMapper that has the other maps loaded.
//
// For each reference in order: one odometry message carrying the wheel
// travel of the arc from the previous reference's pose to this one's
// (X_MR of the saved map, robot/differential_drive.h), then the reference's
// raw scans, then its 36 shifted place signatures (section SHFT of the map
// format) in place of the image. The mapper's EKF, place filter, PSM
// validation, confirmation and Eqs. (14)-(17) then run unchanged. Use
// ReplayMapperOptions() so that every replayed reference becomes a
// reference of the replay (the saved ones are already about 0.7 m apart).
#pragma once

#include "nav/map/saved_map.h"
#include "nav/merge/online_mapper.h"
#include "robot/robot_description.h"

namespace omnimerge::nav {

// `base` with reference spacing small enough that each replayed reference
// is kept (0.1 m; saved references lie about 0.7 m apart).
OnlineMapperOptions ReplayMapperOptions(OnlineMapperOptions base = {});

// Feeds `map` into `mapper`. Fails, naming the map, when it has no shifted
// signatures (saved without SHFT) or a reference has no scan.
Status ReplayMap(const SavedMap& map, const RobotDescription& robot, OnlineMapper* mapper);

}  // namespace omnimerge::nav
