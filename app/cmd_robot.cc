// omnimerge robot show [--config FILE] [--json]: the robot description in use.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "config/yaml_loader.h"
#include "robot/robot_description.h"

namespace omnimerge::app {
namespace {

struct ShowArgs {
  std::string config;
  bool json = false;
};

nlohmann::json ToJson(const RobotDescription& d) {
  nlohmann::json sensors = nlohmann::json::array();
  for (const SensorSpec& s : d.sensors) {
    sensors.push_back({{"id", s.id}, {"kind", s.kind},
                       {"pose", {s.X_BS.x, s.X_BS.y, s.X_BS.theta}}, {"height_m", s.height_m}});
  }
  const BaseSpec& b = d.base;
  return {{"name", d.name},
          {"base", {{"length_m", b.length_m}, {"width_m", b.width_m},
                    {"wheel_base_m", b.wheel_base_m}, {"wheel_radius_m", b.wheel_radius_m},
                    {"max_linear_mps", b.max_linear_mps}, {"max_angular_radps", b.max_angular_radps}}},
          {"sensors", sensors}};
}

Status RunShow(const ShowArgs& args) {
  RobotDescription d;
  if (!args.config.empty()) {
    OM_ASSIGN_OR_RETURN(d, config::LoadYamlFile<RobotDescription>(args.config));
  }
  const nlohmann::json j = ToJson(d);
  if (args.json) {
    std::cout << j.dump(2) << "\n";
    return Status::Ok();
  }
  std::cout << d.name << ": base " << d.base.length_m << " x " << d.base.width_m
            << " m, wheel base " << d.base.wheel_base_m << " m\n";
  for (const SensorSpec& s : d.sensors) {
    std::cout << "  " << s.id << " (" << s.kind << ") at " << s.X_BS.ToString() << ", "
              << s.height_m << " m high\n";
  }
  return Status::Ok();
}

void AddRobot(CommandContext& ctx) {
  CLI::App* robot = ctx.root.add_subcommand("robot", "Robot descriptions");
  robot->require_subcommand(1);
  auto args = std::make_shared<ShowArgs>();
  CLI::App* show = robot->add_subcommand("show", "Print the robot description (defaults: P3-DX, 2 x URG-04LX, omnicam)");
  show->add_option("--config", args->config, "robot description YAML")->check(CLI::ExistingFile);
  show->add_flag("--json", args->json, "print as JSON");
  ctx.OnRun(show, [args] { return RunShow(*args); });
}

OMNIMERGE_COMMAND(robot, AddRobot);

}  // namespace
}  // namespace omnimerge::app
