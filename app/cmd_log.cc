// omnimerge log info FILE      summary of a recorded run (omnimerge or CARMEN log)
// omnimerge log import-carmen IN OUT   convert a CARMEN log to the omnimerge format
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/log_tools.h"
#include "app/output.h"
#include "app/run_summary.h"

namespace omnimerge::app {
namespace {

struct InfoArgs {
  std::string file;
  std::string picture;
  bool json = false;
};

Status RunInfo(const InfoArgs& args) {
  RunSummary summary;
  OM_ASSIGN_OR_RETURN(std::unique_ptr<Robot> robot, OpenRecordedRun(args.file));
  OM_RETURN_IF_ERROR(ReplayAll(*robot, summary));
  nlohmann::json j = summary.ToJson();
  j["file"] = args.file;
  if (!args.picture.empty()) OM_RETURN_IF_ERROR(WritePngFile(args.picture, summary.Draw()));
  if (args.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << args.file << ": " << j["duration_s"].get<double>() << " s, "
              << j["distance_m"].get<double>() << " m driven, " << j["odometry_messages"]
              << " odometry messages\n";
    for (const auto& [id, s] : j["sensors"].items()) {
      std::cout << "  " << id << ": " << s["messages"] << " messages, " << s["beams"]
                << " beams (" << s["no_return"] << " no-return)\n";
    }
  }
  return Status::Ok();
}

struct ImportArgs {
  std::string in;
  std::string out;
};

Status RunImport(const ImportArgs& args) {
  OM_ASSIGN_OR_RETURN(int64_t records, ImportCarmen(args.in, args.out));
  std::cout << "wrote " << records << " records to " << args.out << "\n";
  return Status::Ok();
}

void AddLog(CommandContext& ctx) {
  CLI::App* log = ctx.root.add_subcommand("log", "Inspect and convert recorded runs");
  log->require_subcommand(1);

  auto info = std::make_shared<InfoArgs>();
  CLI::App* i = log->add_subcommand("info", "Summarise a recorded run (omnimerge log or CARMEN .clf/.log)");
  i->add_option("file", info->file, "log file")->required()->check(CLI::ExistingFile);
  i->add_option("--picture", info->picture, "write a top-down PNG of trajectory and scans");
  i->add_flag("--json", info->json, "print the summary as JSON");
  ctx.OnRun(i, [info] { return RunInfo(*info); });

  auto imp = std::make_shared<ImportArgs>();
  CLI::App* c = log->add_subcommand("import-carmen", "Convert a CARMEN log to the omnimerge log format");
  c->add_option("in", imp->in, "CARMEN log")->required()->check(CLI::ExistingFile);
  c->add_option("out", imp->out, "omnimerge log to write")->required();
  ctx.OnRun(c, [imp] { return RunImport(*imp); });
}

OMNIMERGE_COMMAND(log, AddLog);

}  // namespace
}  // namespace omnimerge::app
