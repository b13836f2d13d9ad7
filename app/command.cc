#include "app/command.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace omnimerge::app {
namespace {

std::vector<std::pair<std::string, CommandAdder>>& Registry() {
  static std::vector<std::pair<std::string, CommandAdder>> registry;
  return registry;
}

}  // namespace

CLI::App* CommandContext::Group(const std::string& name, const std::string& description) {
  for (CLI::App* sub : root.get_subcommands([](CLI::App*) { return true; })) {
    if (sub->get_name() == name) return sub;
  }
  CLI::App* group = root.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}

bool RegisterCommand(const char* name, CommandAdder adder) {
  Registry().emplace_back(name, adder);
  return true;
}

void AddRegisteredCommands(CommandContext& ctx) {
  auto entries = Registry();
  std::sort(entries.begin(), entries.end());
  for (const auto& [name, adder] : entries) adder(ctx);
}

}  // namespace omnimerge::app
