// The real robot behind omnimerge::Robot: a P2OS base, URG-04LX lasers and
// catadioptric cameras assembled from one YAML file (`--hw FILE.yaml`), so
// the navigation stack runs on it unchanged.
//
// Every device runs on its own thread (hw/urg_driver.h, hw/p2os_driver.h,
// hw/camera.h) and queues its measurements; SpinUntil(t) waits until the
// host clock passes t + latency and delivers, in time order, everything
// stamped at or before t. Now() is the host clock minus `latency` (the time
// up to which all measurements have arrived: a URG scan is stamped at its
// start and arrives about a scan period later). A measurement arriving even
// later is delivered at the next call, ahead of the others, and counted.
//
// File format (version 1; relative paths are relative to the file):
//   version: 1
//   name: pioneer-p3dx
//   latency: 0.15                 # s
//   give_up: 0                    # s a device may stay dead before SpinUntil fails (0 = never)
//   base:
//     spec: {wheel_base: 0.33, max_linear: 1.2, ...}   # robot/robot_description.h BaseSpec
//     p2os: {port: /dev/ttyUSB0, bauds: [9600, 115200], watchdog: 0.5, ...}
//   lasers:
//     - {id: laser_front, pose: [0.17, 0, 0], height: 0.30, urg: {port: /dev/ttyACM0}}
//   cameras:
//     - {id: omnicam, pose: [0, 0, 0], height: 0.75,
//        camera: {source: /dev/video0, calibration: omnicam.yaml, fps: 10}}
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <variant>
#include <vector>

#include "hw/camera.h"
#include "hw/p2os_driver.h"
#include "hw/urg_driver.h"
#include "robot/robot_description.h"
#include "robot/robot_interface.h"

namespace omnimerge::hw {

struct HwBaseConfig {
  BaseSpec spec;
  P2osOptions p2os;
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("spec", spec, "base geometry and limits");
    v("p2os", p2os, "P2OS serial link");
  }
};

struct HwLaserConfig {
  std::string id = "laser_front";
  Pose2 X_BL;           // mounting pose in the base frame
  double height_m = 0.30;
  UrgOptions urg;
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("id", id, "sensor name");
    v("pose", X_BL, "[x m, y m, theta rad] in base frame");
    v("height", height_m, "m");
    v("urg", urg, "SCIP 2.0 serial link");
  }
};

struct HwCameraConfig {
  std::string id = "omnicam";
  Pose2 X_BC;
  double height_m = 0.75;  // m, mirror apex above the floor
  CameraOptions camera;
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("id", id, "sensor name");
    v("pose", X_BC, "[x m, y m, theta rad] in base frame");
    v("height", height_m, "m");
    v("camera", camera, "camera source");
  }
};

struct HardwareConfig {
  int version = 1;
  std::string name = "pioneer-p3dx";
  double latency_s = 0.15;   // s
  double give_up_s = 0;      // s, 0 = never
  HwBaseConfig base;
  std::vector<HwLaserConfig> lasers;
  std::vector<HwCameraConfig> cameras;

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("version", version, "format version (1)");
    v("name", name, "robot name");
    v("latency", latency_s, "s");
    v("give_up", give_up_s, "s");
    v("base", base, "Pioneer base");
    v("lasers", lasers, "URG-04LX lasers");
    v("cameras", cameras, "catadioptric cameras");
  }
  // The description nav sees (sensor poses and heights, base geometry).
  RobotDescription Description() const;
};

// Reads a hardware file; relative device, calibration and source paths are
// resolved against the file's folder (device paths under /dev are absolute).
Result<HardwareConfig> LoadHardwareConfig(const std::string& path);

class HardwareRobot : public Robot {
 public:
  // Starts every device thread; devices that are not there yet are retried
  // in the background (see health()).
  static Result<std::unique_ptr<HardwareRobot>> Start(const HardwareConfig& config,
                                                      std::function<Time()> clock = WallTime);
  ~HardwareRobot() override;

  const RobotDescription& description() const override { return description_; }
  Base& base() override { return *base_; }
  Time Now() const override;
  Status SpinUntil(Time until, SensorSink& sink) override;
  bool Finished() const override { return false; }

  // Called from SpinUntil (the caller's thread) when a device changes state.
  void set_event_listener(std::function<void(const std::string&)> listener) { listener_ = std::move(listener); }
  struct Health {
    std::string id;
    DeviceHealth health;
  };
  std::vector<Health> health() const;
  int64_t late() const { return late_; }
  void Shutdown();

 private:
  HardwareRobot() = default;
  using Item = std::variant<LaserScan, OmniImage, Odometry>;
  struct Pending {
    Time stamp;
    int64_t seq;
    std::string id;
    Item item;
  };
  void Push(Time stamp, std::string id, Item item);
  Status CheckHealth();

  HardwareConfig config_;
  RobotDescription description_;
  std::function<Time()> clock_;
  std::unique_ptr<P2osBase> base_;
  std::vector<std::unique_ptr<UrgDevice>> lasers_;
  std::vector<std::unique_ptr<CameraDevice>> cameras_;
  std::mutex mu_;
  std::vector<Pending> pending_;
  int64_t seq_ = 0;
  Time delivered_;
  int64_t late_ = 0;
  std::vector<bool> was_connected_;
  std::vector<Time> dead_since_;
  std::function<void(const std::string&)> listener_;
};

// What `--hw FILE.yaml` calls: loads the file and starts the robot.
// `events` (may be empty) receives device state changes as one-line messages.
Result<std::unique_ptr<Robot>> OpenHardwareRobot(const std::string& path,
                                                 std::function<void(const std::string&)> events = {});

}  // namespace omnimerge::hw
