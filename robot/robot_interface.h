// The swappable robot: simulator, hardware drivers and log replay all implement
// Robot, and the navigation side sees only Robot, Base and SensorSink.
#pragma once

#include <string>

#include "robot/measurements.h"
#include "robot/robot_description.h"
#include "robot/sensor_sink.h"
#include "robot/status.h"
#include "robot/time.h"

namespace omnimerge {

// The drive of a differential-drive base.
class Base {
 public:
  virtual ~Base() = default;
  // Commands are clamped to the base's limits by the implementation. An error
  // means the command did not reach the base (e.g. serial link down).
  virtual Status Send(const VelocityCommand& command) = 0;
  // Stops the base now (a zero command that bypasses acceleration limits
  // where the base supports it).
  virtual Status Stop() = 0;
};

class Robot {
 public:
  virtual ~Robot() = default;
  virtual const RobotDescription& description() const = 0;
  virtual Base& base() = 0;
  // Current time on this robot's clock (see robot/time.h).
  virtual Time Now() const = 0;
  // Advances the robot to `until` and delivers, in time order, every
  // measurement stamped at or before it. A simulator steps its physics, a
  // hardware robot waits for wall time, a replay reads its log.
  virtual Status SpinUntil(Time until, SensorSink& sink) = 0;
  // True when no more measurements will ever come (end of a log).
  virtual bool Finished() const = 0;
};

}  // namespace omnimerge
