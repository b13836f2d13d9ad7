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
//
// Benchmarks share one group: `ctx.Group("bench", kBenchDescription)` and add
// their own subcommand to it (see kBenchDescription below).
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
  // A top-level command that only groups subcommands registered from several
  // files (e.g. "bench": `omnimerge bench psm`, `omnimerge bench render`).
  // The first call creates it; later calls return the same one.
  CLI::App* Group(const std::string& name, const std::string& description);
};

using CommandAdder = void (*)(CommandContext&);

inline constexpr const char* kBenchDescription =
    "Speed and accuracy benchmarks; each prints JSON (see docs/BENCHMARKS.md)";

// Returns true so it can initialise a static.
bool RegisterCommand(const char* name, CommandAdder adder);
// Adds every registered command to `ctx.root`, sorted by name.
void AddRegisteredCommands(CommandContext& ctx);

}  // namespace omnimerge::app

#define OMNIMERGE_COMMAND(name, adder) \
  [[maybe_unused]] static const bool omnimerge_command_##name = \
      ::omnimerge::app::RegisterCommand(#name, adder)
