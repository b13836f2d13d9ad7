// omnimerge: the command line. Commands live in app/cmd_*.cc.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <functional>
#include <string>

#include "app/command.h"
#include "app/version.h"

int main(int argc, char** argv) {
  using omnimerge::Status;
  CLI::App root{
      "omnimerge: a simulation-first testbed and navigation stack for laser + omnidirectional-"
      "camera mobile robots that merge maps across runs and robots.",
      "omnimerge"};
  root.set_version_flag("--version", std::string("omnimerge ") + omnimerge::app::kVersion);
  root.require_subcommand(1);
  std::string log_level = "info";
  root.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();

  Status result;
  std::function<Status()> chosen;
  omnimerge::app::CommandContext ctx{
      root, [&chosen](CLI::App* cmd, std::function<Status()> fn) {
        cmd->callback([&chosen, fn = std::move(fn)] { chosen = fn; });
      }};
  omnimerge::app::AddRegisteredCommands(ctx);

  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "omnimerge: error: %s (see 'omnimerge --help')\n", e.what());
    return 2;
  }

  auto logger = spdlog::stderr_color_mt("omnimerge");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::set_level(spdlog::level::from_str(log_level));

  try {
    if (chosen) result = chosen();
  } catch (const std::exception& e) {
    result = omnimerge::Internal(std::string("unexpected exception: ") + e.what());
  }
  if (!result.ok()) {
    std::fprintf(stderr, "omnimerge: error: %s\n", result.message().c_str());
    return 1;
  }
  return 0;
}
