#include "robot/robot_description.h"

#include <cmath>
#include <numbers>
#include <set>

namespace omnimerge {
namespace {

Status Positive(const char* what, double value) {
  if (!(std::isfinite(value) && value > 0)) {
    return InvalidArgument(std::string(what) + " must be a positive number, got " +
                           std::to_string(value));
  }
  return Status::Ok();
}

}  // namespace

Status SensorSpec::Validate() const {
  if (id.empty()) return InvalidArgument("sensor id is empty");
  if (kind != "laser" && kind != "camera") {
    return InvalidArgument("sensor '" + id + "': kind must be 'laser' or 'camera', got '" +
                           kind + "'");
  }
  if (!X_BS.IsFinite() || !std::isfinite(height_m)) {
    return InvalidArgument("sensor '" + id + "': pose or height is not finite");
  }
  return Status::Ok();
}

Status BaseSpec::Validate() const {
  OM_RETURN_IF_ERROR(Positive("base.length", length_m));
  OM_RETURN_IF_ERROR(Positive("base.width", width_m));
  OM_RETURN_IF_ERROR(Positive("base.wheel_base", wheel_base_m));
  OM_RETURN_IF_ERROR(Positive("base.wheel_radius", wheel_radius_m));
  OM_RETURN_IF_ERROR(Positive("base.max_linear", max_linear_mps));
  OM_RETURN_IF_ERROR(Positive("base.max_angular", max_angular_radps));
  OM_RETURN_IF_ERROR(Positive("base.max_linear_accel", max_linear_accel_mps2));
  OM_RETURN_IF_ERROR(Positive("base.max_angular_accel", max_angular_accel_radps2));
  if (wheel_base_m > width_m) {
    return InvalidArgument("base.wheel_base (" + std::to_string(wheel_base_m) +
                           " m) is wider than base.width (" + std::to_string(width_m) + " m)");
  }
  return Status::Ok();
}

std::vector<SensorSpec> RobotDescription::DefaultSensors() {
  // URG-04LX front and rear (facing backwards), camera on the centre.
  return {
      {"laser_front", "laser", {0.17, 0.0, 0.0}, 0.30},
      {"laser_rear", "laser", {-0.17, 0.0, std::numbers::pi}, 0.30},
      {"omnicam", "camera", {0.0, 0.0, 0.0}, 0.75},
  };
}

const SensorSpec* RobotDescription::FindSensor(const std::string& id) const {
  for (const SensorSpec& s : sensors) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

Status RobotDescription::Validate() const {
  if (name.empty()) return InvalidArgument("robot name is empty");
  OM_RETURN_IF_ERROR(base.Validate());
  std::set<std::string> ids;
  for (const SensorSpec& s : sensors) {
    OM_RETURN_IF_ERROR(s.Validate());
    if (!ids.insert(s.id).second) {
      return InvalidArgument("sensor id '" + s.id + "' is used twice");
    }
  }
  return Status::Ok();
}

}  // namespace omnimerge
