// omnimerge demo: the end-to-end run of what the code base can do today.
//
// Reads a real recording (the MIT CSAIL CARMEN log from shared/data), records
// it in the omnimerge log format, replays that log through the Robot/SensorSink
// interfaces into a run summary and, at the same time, into a second recorder,
// checks that the re-recorded log is byte-identical, and writes a picture of
// the odometry trajectory with the scans projected from it.
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/log_tools.h"
#include "app/output.h"
#include "app/run_summary.h"
#include "robot/file_io.h"
#include "robot/log_replay.h"

namespace omnimerge::app {
namespace {

struct DemoArgs {
  std::string log;
  std::string out = "omnimerge-demo";
  bool json = false;
};

Status RunDemo(const DemoArgs& args) {
  OM_RETURN_IF_ERROR(EnsureDirectory(args.out));
  const std::string recorded = args.out + "/run.omlog";
  const std::string replayed = args.out + "/replayed.omlog";
  spdlog::info("importing {}", args.log);
  OM_RETURN_IF_ERROR(ImportCarmen(args.log, recorded).status());

  OM_ASSIGN_OR_RETURN(std::unique_ptr<ReplaySource> replay, ReplaySource::Open(recorded));
  OM_ASSIGN_OR_RETURN(std::unique_ptr<LogRecorder> recorder, LogRecorder::Create(replayed));
  replay->set_command_listener([&](const VelocityCommand& c) { recorder->AddCommand(c); });
  RunSummary summary;
  TeeSink tee(&summary, recorder.get());
  OM_RETURN_IF_ERROR(ReplayAll(*replay, tee));
  OM_RETURN_IF_ERROR(recorder->Close());

  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> a, ReadFileBytes(recorded));
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> b, ReadFileBytes(replayed));
  const bool identical = a == b;
  OM_RETURN_IF_ERROR(WritePngFile(args.out + "/trajectory.png", summary.Draw()));
  nlohmann::json j = summary.ToJson();
  j["version"] = 1;
  j["source"] = args.log;
  j["records"] = replay->size();
  j["replay_identical"] = identical;
  OM_RETURN_IF_ERROR(WriteJsonFile(args.out + "/summary.json", j));
  if (!identical) return Internal("replayed log differs from the recorded one");

  if (args.json) {
    std::cout << j.dump(2) << "\n";
    return Status::Ok();
  }
  std::cout << "omnimerge demo: replayed a real robot run through the robot interface\n"
            << "  source:   " << args.log << "\n"
            << "  records:  " << replay->size() << " (" << j["odometry_messages"]
            << " odometry), " << j["duration_s"].get<double>() << " s, "
            << j["distance_m"].get<double>() << " m driven\n"
            << "  record -> replay -> record: byte-identical\n"
            << "  wrote:    " << args.out << "/trajectory.png (odometry + projected scans), "
            << args.out << "/summary.json, " << recorded << "\n";
  return Status::Ok();
}

void AddDemo(CommandContext& ctx) {
  auto args = std::make_shared<DemoArgs>();
  args->log = SharedDataDir() + "/laser/mit-csail.clf";
  CLI::App* cmd = ctx.root.add_subcommand(
      "demo", "Record and replay a real robot run through the robot interface, with a picture");
  cmd->add_option("--log", args->log, "CARMEN log to replay")->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output folder")->capture_default_str();
  cmd->add_flag("--json", args->json, "print the summary as JSON");
  ctx.OnRun(cmd, [args] { return RunDemo(*args); });
}

OMNIMERGE_COMMAND(demo, AddDemo);

}  // namespace
}  // namespace omnimerge::app
