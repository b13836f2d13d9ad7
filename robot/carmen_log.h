// Reader for CARMEN text logs (Radish data sets, Kümmerle et al. 2009
// benchmarks): FLASER, RAWLASER1, ROBOTLASER1 and ODOM lines, and the rear
// laser's RLASER, RAWLASER2 and ROBOTLASER2 lines, become LaserScan and
// Odometry records, time-ordered, so a CARMEN log replays through the same
// SensorSink as a simulator or a robot.
//
// Line formats (ipc_timestamp is used as the stamp):
//   FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_ts host logger_ts   (RLASER: the same)
//   ODOM x y theta tv rv accel ipc_ts host logger_ts
//   RAWLASER1 type start fov res max_range acc rem_mode n r1..rn m rem1..remm ipc_ts host logger_ts
//   ROBOTLASER1 type start fov res max_range acc rem_mode n r1..rn m rem1..remm
//               lx ly ltheta x y theta tv rv fwd_safety side_safety turn_axis ipc_ts host logger_ts
// FLASER lines carry no geometry: it is guessed from the beam count
// (GuessFlaserGeometry), helped by a PARAM laser_front_laser_resolution
// line. The laser pose in FLASER and ROBOTLASER1 lines gives the mounting
// pose X_BL. The odometry pose in FLASER and ROBOTLASER1 lines is emitted as
// an Odometry record just before the scan.
// One laser, several messages: a CARMEN logger writes each front-laser scan as
// RAWLASER1 and ROBOTLASER1 (converted logs add FLASER). When a log holds more
// than one of these kinds, only one is read (ROBOTLASER1, else FLASER, else
// RAWLASER1) so that no scan is used twice; the others are counted. The rear
// laser likewise (ROBOTLASER2, else RLASER, else RAWLASER2).
// The rear laser's scans get `rear_laser_id` (the SLAM combines the two into
// one 360-degree scan, motion-compensated by the odometry: nav/slam/ekf_slam.h).
// Its mounting X_BL comes from the lines' two poses (laser and robot) where
// they differ: a raw log from CARMEN's robot module, which writes the rear
// laser pose as the robot pose turned by pi and moved `robot_rearlaser_offset`
// along that heading (robot_laser.c, construct_laser_message). A corrected log
// repeats one pose in both fields, and RAWLASER2 has none: there CARMEN's own
// convention is applied, facing backward, PARAM robot_rearlaser_offset metres
// behind the base (0 without the PARAM). Read as mounted at the base facing
// forward, the rear scan would spoil every scan it is combined with.
// Where the log says `PARAM robot_use_rear_laser off` (as gmapping's CARMEN
// reader takes it: no rear sensor), the rear lines are counted, not read.
// CARMEN's lasers 3 and 4 (RAWLASER3, RAWLASER4) are counted, not read.
// PARAM robot_frontlaser_offset is not applied: the laser pose in the
// lines is what places the scans. In the corrected FR079 log (PARAM -0.04 m,
// the two poses of every line equal), applying it made the map worse against
// the corrected poses: relations 0.0279 -> 0.0288 m and ATE 0.074 -> 0.087 m
// on the first noise draw of docs/slam.md (+0.04 m: 0.0286 and 0.081 m).
// CARMEN logs hold integrated poses, not wheel distances: left/right wheel
// distances are reconstructed from consecutive poses with `wheel_base_m`
// (exact for a differential drive moving on an arc between the two poses).
// A line that cannot be parsed is skipped and reported with its number. A
// range reading "nan" or "inf" is no such line: that beam is read as no
// return, and the readings are counted (the rest of the scan is good data).
#pragma once

#include <string>
#include <vector>

#include "robot/log_format.h"
#include "robot/status.h"

namespace omnimerge {

struct CarmenReadOptions {
  std::string laser_id = "laser_front";  // sensor id given to the front laser's scans
  std::string rear_laser_id = "laser_rear";  // ... and to the rear laser's (RLASER, RAWLASER2, ROBOTLASER2)
  bool read_rear = true;                  // false: the rear laser's lines are counted, not read
  double wheel_base_m = 0.33;            // m, for left/right reconstruction
  double flaser_range_max_m = 80.0;      // m; FLASER readings at or above are no-return
  double range_min_m = 0.02;             // m; readings below are no-return (error codes)
  bool odom_lines = true;                // read ODOM lines; false: only the laser lines' own poses
                                         // (a corrected log's ODOM lines are not its corrected poses)
  Status Validate() const;
};

// Beam geometry of a FLASER line with `beams` ranges. The SICK counts as
// CARMEN guesses them (carmen_laser_guess_angle_increment): 180 or 181 beams
// are 1 degree apart, 360 or 361 half a degree, 400 or 401 a quarter (the SICK
// 100-degree mode); scans start at -90 degrees, the 100-degree mode at -50
// degrees (CARMEN's readlog says -90 there too, which would put the scan off
// the robot's axis). Counts CARMEN does not know, as gmapping's CARMEN reader
// takes them, centred on the laser's axis: 540 or 541 half a degree (270-degree
// SICK LMS1xx / TiM), 681-683 or 769 the URG-04LX's 360/1024 degree, and 1080
// or 1081 a quarter degree (UTM-30LX). Any other count: `resolution_deg` apart,
// centred, where the log's PARAM laser_front_laser_resolution gives one (and
// it spans at most 360 degrees), else spread evenly over 180 degrees as CARMEN
// does (one beam: on the laser's axis, a nominal 180-degree increment). The PARAM is not used for the known counts: converted logs keep the
// laser's own resolution there while their lines hold fewer beams (the
// corrected FR079 and CSAIL logs say 0.5 degrees and hold 180 beams).
struct FlaserGeometry {
  double angle_min_rad = 0;        // rad, bearing of beam 0 in the laser frame
  double angle_increment_rad = 0;  // rad between beams
};
FlaserGeometry GuessFlaserGeometry(int beams, double resolution_deg = 0);

struct CarmenLog {
  std::vector<LogRecord> records;     // scans and odometry, stable-sorted by stamp (records with one
                                      // stamp stay in file order: logs whose stamps are printed too
                                      // coarsely, 1.13486e+09, have hundreds of lines on one stamp)
  std::vector<std::string> problems;  // "path:line: why" for every skipped line
  int64_t lines = 0;                  // lines read
  int64_t odometry = 0;
  int64_t scans = 0;                  // of both lasers
  int64_t rear_scans = 0;             // of them, the rear laser's
  std::string laser_message;          // the kind of laser line read: FLASER, ROBOTLASER1 or RAWLASER1
  std::string rear_laser_message;     // the rear laser's: RLASER, ROBOTLASER2 or RAWLASER2 ("" = none)
  int64_t duplicate_scans_ignored = 0;  // laser lines of the other kinds (same scans, not read)
  int64_t other_laser_scans_ignored = 0;  // RAWLASER3-4 lines, and the rear's without read_rear or after
                                          // PARAM robot_use_rear_laser off (not read)
  bool rear_laser_param_off = false;    // the log's PARAM robot_use_rear_laser is off
  int64_t nonfinite_ranges = 0;         // "nan" / "inf" range readings, read as no return
  std::string first_nonfinite_range;    // "path:line" of the first of them
  int64_t repeated_scan_stamps = 0;     // scans stamped like the same laser's scan before them
};

Result<CarmenLog> ReadCarmenLog(const std::string& path, const CarmenReadOptions& options = {});

}  // namespace omnimerge
