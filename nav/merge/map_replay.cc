#include "nav/merge/map_replay.h"

#include <algorithm>
#include <cmath>

#include "robot/differential_drive.h"

namespace omnimerge::nav {

OnlineMapperOptions ReplayMapperOptions(OnlineMapperOptions base) {
  base.reference_spacing_m = 0.1;
  return base;
}

Status ReplayMap(const SavedMap& map, const RobotDescription& robot, OnlineMapper* mapper) {
  OM_RETURN_IF_ERROR(map.Validate().WithContext("map '" + map.name + "'"));
  if (map.shifted_signatures.empty()) {
    return FailedPrecondition("map '" + map.name +
                              "' has no shifted place signatures (section SHFT): it cannot be replayed");
  }
  OM_ASSIGN_OR_RETURN(const std::vector<std::optional<ShiftedSignatures>> sig, DecodeShiftedSignatures(map));
  const int n = static_cast<int>(map.references.size());
  Pose2 previous;
  for (int i = 0; i < n; ++i) {
    const SavedReference& r = map.references[i];
    if (r.scans.empty()) return DataLoss("map '" + map.name + "': reference " + std::to_string(i) + " has no scan");
    Time first = r.scans.front().stamp, last = first;
    for (const LaserScan& s : r.scans) {
      first = std::min(first, s.stamp);
      last = std::max(last, s.stamp);
    }
    if (i > 0) {
      // Turn to face the next reference, drive straight to it, turn to its
      // heading: three exact motions (one arc cannot join two arbitrary poses).
      const Pose2 X_PR = previous.Between(r.X_MR);
      const double d = std::hypot(X_PR.x, X_PR.y);
      const double face = d > 1e-6 ? std::atan2(X_PR.y, X_PR.x) : 0.0;
      const Pose2 turned = previous * Pose2{0, 0, face};
      const Pose2 moved = turned * Pose2{d, 0, 0};
      const Pose2 steps[3] = {turned, moved, r.X_MR};
      Pose2 from = previous;
      for (int k = 0; k < 3; ++k) {
        const WheelDistances w = WheelDistancesBetween(from, steps[k], robot.base.wheel_base_m);
        Odometry o;
        o.stamp = first - Duration::FromMicroseconds(3 - k);
        o.left_m = w.left_m;
        o.right_m = w.right_m;
        o.X_OB = steps[k];
        mapper->AddOdometry(o);
        from = steps[k];
      }
    }
    previous = r.X_MR;
    for (size_t k = 0; k < r.scans.size(); ++k) {
      mapper->AddScan(k < r.sensor_ids.size() ? r.sensor_ids[k] : "laser_front", r.scans[k]);
    }
    if (sig[i]) mapper->AddReferenceSignatures(std::max(r.stamp, last), *sig[i]);
  }
  return Status::Ok();
}

}  // namespace omnimerge::nav
