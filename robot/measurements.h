// The measurement and command value types every layer shares.
//
// Plain structs with a unit on every field; frames named as in robot/frames.h.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "robot/pose2.h"
#include "robot/time.h"

namespace omnimerge {

// One sweep of a planar range finder. Beam i points at
// angle_min + i * angle_increment in the laser frame L.
struct LaserScan {
  Time stamp;                   // time of the first beam
  Pose2 X_BL;                   // mounting pose: laser L in base frame B
  float angle_min = 0;          // rad, counter-clockwise, 0 = laser forward
  float angle_increment = 0;    // rad per beam (> 0)
  float range_min = 0;          // m; readings below are errors and stored as +inf
  float range_max = 0;          // m; usable maximum
  float time_increment = 0;     // s from one beam to the next (beam i at stamp + i * time_increment);
                                // 0 = every beam at `stamp` (unknown, or a laser that does not sweep)
  std::vector<float> ranges;    // m; +inf = no return. Never NaN.

  static constexpr float kNoReturn = std::numeric_limits<float>::infinity();
  double BeamAngle(size_t i) const {  // rad in L
    return angle_min + static_cast<double>(i) * angle_increment;
  }
  double BeamTime(size_t i) const {  // s after `stamp`
    return static_cast<double>(i) * time_increment;
  }
  bool operator==(const LaserScan&) const = default;
};

// Why `scan` breaks what its fields promise, "" when it keeps it: NaN or
// infinite geometry (X_BL, angle_min, angle_increment; a range limit may be
// +inf, not NaN), a negative or non-finite time_increment, a NaN or negative
// range. What the run log and saved maps refuse to write and to read.
std::string ScanContentProblem(const LaserScan& scan);

// Calibration of a camera looking up into an equiangular mirror (Chahl &
// Srinivasan 1997): mirror profile r(theta) = r0 * cos(k theta)^(-1/k),
// k = (1 + alpha) / 2; a pixel ray at angle theta off the axis sees the world
// at elevation phi = alpha * theta from the nadir. Holds everything needed to
// unwarp a raw image to a panorama (render/ and hw/ use the same numbers).
struct MirrorCalibration {
  double alpha = 0;          // mirror gain (dimensionless, > 0)
  double r0_m = 0;           // m, camera pinhole to mirror apex along the axis
  double focal_px = 0;       // px, pinhole focal length
  double center_u_px = 0;    // px, column of the mirror axis in the raw image
  double center_v_px = 0;    // px, row of the mirror axis in the raw image
  double radius_min_px = 0;  // px, inner radius of the usable ring
  double radius_max_px = 0;  // px, outer radius of the usable ring
  double heading_offset_rad = 0;  // rad, image azimuth of the base's +x axis
  bool operator==(const MirrorCalibration&) const = default;
};

// A raw catadioptric image as the camera delivers it.
struct OmniImage {
  Time stamp;                   // exposure time
  Pose2 X_BC;                   // camera C (mirror axis) in base frame B
  double mirror_height_m = 0;   // m, height of the mirror apex above the floor
  MirrorCalibration calibration;
  int width = 0;                // px
  int height = 0;               // px
  int channels = 0;             // 1 (grey) or 3 (RGB, in that order)
  std::vector<uint8_t> pixels;  // row-major, width * height * channels bytes
  bool operator==(const OmniImage&) const = default;
};

// Wheel odometry of a differential-drive base.
struct Odometry {
  Time stamp;
  double left_m = 0;   // m, left wheel distance travelled since the previous message
  double right_m = 0;  // m, right wheel distance travelled since the previous message
  Pose2 X_OB;          // integrated pose of base B in the odometry frame O
  bool operator==(const Odometry&) const = default;
};

// A command to the base.
struct VelocityCommand {
  Time stamp;
  double linear_mps = 0;    // m/s, forward
  double angular_radps = 0; // rad/s, counter-clockwise
  bool operator==(const VelocityCommand&) const = default;
};

}  // namespace omnimerge
