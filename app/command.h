// Registration of `omnimerge` subcommands.
//
// Each app/cmd_*.cc file registers its commands with OMNIMERGE_COMMAND; the
// main program adds them all in name order. A command's callback returns a
// Status: errors print as one line on stderr and exit non-zero.
//
//   namespace {
//   void AddScan(omnimerge::app::CommandContext& ctx) {
//     CLI::App* cmd = ctx.root.add_subcommand("scan", "Print a simulated scan");
//     auto opts = std::make_shared<ScanArgs>();
//     cmd->add_option("--world", opts->world, "world name or file");
//     ctx.OnRun(cmd, [opts] { return RunScan(*opts); });
//   }
//   OMNIMERGE_COMMAND(scan, AddScan);
//   }  // namespace
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "robot/status.h"

namespace omnimerge::app {

struct CommandContext {
  CLI::App& root;
  // Runs `fn` when `cmd` was chosen on the command line; its Status becomes
  // the program's exit status.
  std::function<void(CLI::App* cmd, std::function<Status()> fn)> OnRun;
};

using CommandAdder = void (*)(CommandContext&);

// Returns true so it can initialise a static.
bool RegisterCommand(const char* name, CommandAdder adder);
// Adds every registered command to `ctx.root`, sorted by name.
void AddRegisteredCommands(CommandContext& ctx);

}  // namespace omnimerge::app

#define OMNIMERGE_COMMAND(name, adder) \
  [[maybe_unused]] static const bool omnimerge_command_##name = \
      ::omnimerge::app::RegisterCommand(#name, adder)
