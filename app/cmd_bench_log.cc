// omnimerge bench log --json: run-log write and replay throughput, against a
// baseline of writing the same bytes with one fwrite (the disk's own speed).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "robot/log_replay.h"

namespace omnimerge::app {
namespace {

struct Args {
  int scans = 20000;
  bool json = false;
};

struct CountSink : SensorSink {
  int64_t n = 0;
  void AddScan(std::string_view, const LaserScan&) override { ++n; }
  void AddImage(std::string_view, const OmniImage&) override { ++n; }
  void AddOdometry(const Odometry&) override { ++n; }
};

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

Status Run(const Args& args) {
  if (args.scans <= 0) return InvalidArgument("--scans must be positive");
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("omnimerge-bench-log-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "bench.omlog").string();
  LaserScan scan;
  scan.angle_min = -2.0944f;
  scan.angle_increment = 0.00613592f;
  scan.range_max = 4.0f;
  scan.ranges.assign(682, 1.5f);

  auto t0 = std::chrono::steady_clock::now();
  {
    OM_ASSIGN_OR_RETURN(std::unique_ptr<LogRecorder> rec, LogRecorder::Create(path));
    for (int i = 0; i < args.scans; ++i) {
      scan.stamp = Time::FromNanoseconds(int64_t{i} * 100'000'000);
      rec->AddScan("laser_front", scan);
    }
    OM_RETURN_IF_ERROR(rec->Close());
  }
  const double write_s = Seconds(t0);
  const auto bytes = static_cast<double>(fs::file_size(path));

  t0 = std::chrono::steady_clock::now();
  CountSink sink;
  {
    OM_ASSIGN_OR_RETURN(std::unique_ptr<ReplaySource> replay, ReplaySource::Open(path));
    OM_RETURN_IF_ERROR(replay->SpinUntil(replay->end_time(), sink));
  }
  const double replay_s = Seconds(t0);

  // Baseline: the same number of bytes in one fwrite + fflush.
  std::vector<char> blob(static_cast<size_t>(bytes), 'x');
  t0 = std::chrono::steady_clock::now();
  FILE* f = std::fopen((dir / "baseline.bin").c_str(), "wb");
  if (!f) return IoError("cannot write baseline file in " + dir.string());
  std::fwrite(blob.data(), 1, blob.size(), f);
  std::fflush(f);
  std::fclose(f);
  const double baseline_s = Seconds(t0);
  fs::remove_all(dir);

  const nlohmann::json j = {
      {"benchmark", "log"},
      {"scans", args.scans},
      {"bytes", bytes},
      {"write_mb_per_s", bytes / write_s / 1e6},
      {"replay_mb_per_s", bytes / replay_s / 1e6},
      {"replay_scans_per_s", sink.n / replay_s},
      {"baseline_fwrite_mb_per_s", bytes / baseline_s / 1e6},
      {"write_vs_baseline", baseline_s / write_s},
  };
  std::cout << (args.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = ctx.Group("bench", kBenchDescription)
                      ->add_subcommand("log", "Run-log write and replay throughput");
  cmd->add_option("--scans", args->scans, "682-beam scans to write")->capture_default_str();
  cmd->add_flag("--json", args->json, "pretty-print the JSON");
  ctx.OnRun(cmd, [args] { return Run(*args); });
}

OMNIMERGE_COMMAND(bench_log, Add);

}  // namespace
}  // namespace omnimerge::app
