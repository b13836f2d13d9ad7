// What a robot is: a differential-drive base plus a set of named sensors.
//
// Defaults describe the seeds' robot (Tungadi et al.): a Pioneer P3-DX with two
// Hokuyo URG-04LX lasers, front and rear, and a catadioptric camera at the centre.
#pragma once

#include <string>
#include <vector>

#include "robot/options.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge {

struct SensorSpec {
  std::string id;            // unique name, e.g. "laser_front"
  std::string kind;          // "laser" or "camera"
  Pose2 X_BS;                // mounting pose of sensor S in base frame B
  double height_m = 0;       // m, height of the sensor origin above the floor

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("id", id, "name");
    v("kind", kind, "laser | camera");
    v("pose", X_BS, "[x m, y m, theta rad] in base frame");
    v("height", height_m, "m");
  }
};

struct BaseSpec {
  double length_m = 0.51;          // m, footprint along x
  double width_m = 0.43;           // m, footprint along y
  double wheel_base_m = 0.33;      // m, distance between wheel contact points
  double wheel_radius_m = 0.0975;  // m
  double max_linear_mps = 1.2;     // m/s
  double max_angular_radps = 5.2;  // rad/s (P3-DX: 300 deg/s)
  double max_linear_accel_mps2 = 1.0;    // m/s^2
  double max_angular_accel_radps2 = 3.5; // rad/s^2

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("length", length_m, "m");
    v("width", width_m, "m");
    v("wheel_base", wheel_base_m, "m");
    v("wheel_radius", wheel_radius_m, "m");
    v("max_linear", max_linear_mps, "m/s");
    v("max_angular", max_angular_radps, "rad/s");
    v("max_linear_accel", max_linear_accel_mps2, "m/s^2");
    v("max_angular_accel", max_angular_accel_radps2, "rad/s^2");
  }
};

struct RobotDescription {
  std::string name = "pioneer-p3dx";
  BaseSpec base;
  std::vector<SensorSpec> sensors = DefaultSensors();

  static std::vector<SensorSpec> DefaultSensors();
  // nullptr when no sensor has that id.
  const SensorSpec* FindSensor(const std::string& id) const;

  Status Validate() const;  // also checks ids are unique
  template <typename V>
  void Fields(V& v) {
    v("name", name, "name");
    v("base", base, "base geometry and limits");
    v("sensors", sensors, "list of sensors");
  }
};

}  // namespace omnimerge
