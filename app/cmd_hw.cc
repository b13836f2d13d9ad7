// Hardware commands:
//   omnimerge hw emulate urg  [--log CARMEN.log] [--link PATH] [--period S] [--scip2]
//   omnimerge hw emulate p2os [--link PATH] [--baud N] [--sip-period S]
//   omnimerge hw probe FILE.yaml [--seconds S] [--json]
// The emulators print the device path (a pseudo-terminal, or --link pointing
// at it) and serve until interrupted (Ctrl-C). `probe` starts the hardware
// robot of a `--hw` file, runs it for a while and reports what arrived.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <thread>

#include "app/command.h"
#include "hw/hardware_robot.h"
#include "hw/p2os_emulator.h"
#include "hw/urg_emulator.h"
#include "robot/carmen_log.h"

namespace omnimerge::app {
namespace {

std::atomic<bool> g_interrupted{false};
void OnSignal(int) { g_interrupted = true; }

void ServeUntilInterrupted() {
  g_interrupted = false;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  while (!g_interrupted) std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

struct UrgArgs {
  std::string log = std::string(OMNIMERGE_SHARED_DIR) + "/data/laser/urg04lx-demo.carmen.log";
  std::string link;
  double period_s = 0.1;
  bool scip2 = false;
};

Status RunEmulateUrg(const UrgArgs& args) {
  OM_ASSIGN_OR_RETURN(const CarmenLog log, ReadCarmenLog(args.log));
  hw::UrgEmulatorOptions o;
  o.link = args.link;
  o.scan_period_s = args.period_s;
  o.start_in_scip2 = args.scip2;
  // Each scan's first beam goes to the step of its angle; missing steps are no-return.
  auto scans = std::make_shared<std::vector<std::vector<float>>>();
  const double step = 2.0 * std::numbers::pi / o.params.ares;
  for (const LogRecord& r : log.records) {
    const auto* s = std::get_if<LaserScan>(&r.data);
    if (!s) continue;
    const long first = std::lround(s->angle_min / step) + o.params.afrt;
    std::vector<float> v(static_cast<size_t>(o.params.amax - o.params.amin + 1), LaserScan::kNoReturn);
    for (size_t i = 0; i < s->ranges.size(); ++i) {
      const long k = first + static_cast<long>(i) - o.params.amin;
      if (k >= 0 && k < static_cast<long>(v.size())) v[static_cast<size_t>(k)] = s->ranges[i];
    }
    scans->push_back(std::move(v));
  }
  if (scans->empty()) return InvalidArgument("'" + args.log + "' holds no laser scans");
  OM_ASSIGN_OR_RETURN(auto emu, hw::UrgEmulator::Start(o, [scans](int64_t i, double) {
                        return (*scans)[static_cast<size_t>(i) % scans->size()];
                      }));
  std::cout << emu->device_path() << std::endl;
  std::cerr << "URG-04LX emulator (SCIP 2.0, " << scans->size() << " scans from " << args.log
            << ", looping); Ctrl-C to stop\n";
  ServeUntilInterrupted();
  emu->Shutdown();
  std::cerr << "served " << emu->sent().size() << " scans, " << emu->commands() << " commands\n";
  return Status::Ok();
}

struct P2osArgs {
  std::string link;
  int baud = 9600;
  double sip_period_s = 0.1;
};

Status RunEmulateP2os(const P2osArgs& args) {
  hw::P2osEmulatorOptions o;
  o.link = args.link;
  o.baud = args.baud;
  o.sip_period_s = args.sip_period_s;
  OM_ASSIGN_OR_RETURN(auto emu, hw::P2osEmulator::Start(o));
  std::cout << emu->device_path() << std::endl;
  std::cerr << "P3-DX emulator (P2OS at " << args.baud << " baud); Ctrl-C to stop\n";
  ServeUntilInterrupted();
  emu->Shutdown();
  const auto sent = emu->sent();
  std::cerr << "sent " << sent.size() << " SIPs";
  if (!sent.empty()) std::cerr << ", final pose " << sent.back().X_WB.ToString();
  std::cerr << "\n";
  return Status::Ok();
}

struct ProbeArgs {
  std::string file;
  double seconds = 3;
  bool json = false;
};

struct CountingSink : SensorSink {
  std::map<std::string, int64_t> counts;
  Odometry last_odometry;
  void AddScan(std::string_view id, const LaserScan&) override { ++counts[std::string(id)]; }
  void AddImage(std::string_view id, const OmniImage&) override { ++counts[std::string(id)]; }
  void AddOdometry(const Odometry& o) override {
    ++counts["odometry"];
    last_odometry = o;
  }
};

Status RunProbe(const ProbeArgs& args) {
  OM_ASSIGN_OR_RETURN(const hw::HardwareConfig config, hw::LoadHardwareConfig(args.file));
  OM_ASSIGN_OR_RETURN(auto robot, hw::HardwareRobot::Start(config));
  robot->set_event_listener([](const std::string& m) { std::cerr << m << "\n"; });
  CountingSink sink;
  const Time end = robot->Now() + Duration::FromSeconds(args.seconds);
  while (robot->Now() < end) OM_RETURN_IF_ERROR(robot->SpinUntil(robot->Now() + Duration::FromSeconds(0.1), sink));
  const auto health = robot->health();
  robot->Shutdown();
  nlohmann::json j = {{"seconds", args.seconds}, {"counts", sink.counts}, {"late", robot->late()}};
  for (const auto& h : health) {
    j["devices"][h.id] = {{"connected", h.health.connected}, {"dead_reports", h.health.dead_reports},
                          {"last_error", h.health.last_error}};
  }
  if (args.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& [id, n] : sink.counts) std::cout << id << ": " << n << " in " << args.seconds << " s\n";
    for (const auto& h : health) {
      std::cout << h.id << ": " << (h.health.connected ? "connected" : "NOT connected") << ", "
                << h.health.dead_reports << " dead reports"
                << (h.health.last_error.empty() ? "" : ", last error: " + h.health.last_error) << "\n";
    }
  }
  return Status::Ok();
}

void AddHw(CommandContext& ctx) {
  CLI::App* hw = ctx.root.add_subcommand("hw", "Hardware: device emulators and a probe of a --hw file");
  hw->require_subcommand(1);
  CLI::App* emulate = hw->add_subcommand("emulate", "Serve an emulated device on a pseudo-terminal until Ctrl-C");
  emulate->require_subcommand(1);

  auto urg = std::make_shared<UrgArgs>();
  CLI::App* u = emulate->add_subcommand("urg", "Hokuyo URG-04LX (SCIP 2.0) with scans from a CARMEN log");
  u->add_option("--log", urg->log, "CARMEN log with the scans to serve (looped)")->check(CLI::ExistingFile);
  u->add_option("--link", urg->link, "keep a symbolic link at this path pointing at the pty");
  u->add_option("--period", urg->period_s, "s per scan (0.1 = 600 rpm)")->check(CLI::PositiveNumber);
  u->add_flag("--scip2", urg->scip2, "start in SCIP 2.0 (default: SCIP 1.1, like old firmware)");
  ctx.OnRun(u, [urg] { return RunEmulateUrg(*urg); });

  auto p2os = std::make_shared<P2osArgs>();
  CLI::App* p = emulate->add_subcommand("p2os", "Pioneer P3-DX (P2OS/ARCOS) moving a kinematic base");
  p->add_option("--link", p2os->link, "keep a symbolic link at this path pointing at the pty");
  p->add_option("--baud", p2os->baud, "bit/s the robot answers at");
  p->add_option("--sip-period", p2os->sip_period_s, "s between SIPs")->check(CLI::PositiveNumber);
  ctx.OnRun(p, [p2os] { return RunEmulateP2os(*p2os); });

  auto probe = std::make_shared<ProbeArgs>();
  CLI::App* pr = hw->add_subcommand("probe", "Start the robot of a --hw file, run it, report what arrived");
  pr->add_option("file", probe->file, "hardware YAML")->required()->check(CLI::ExistingFile);
  pr->add_option("--seconds", probe->seconds, "s to run")->check(CLI::PositiveNumber);
  pr->add_flag("--json", probe->json, "print as JSON");
  ctx.OnRun(pr, [probe] { return RunProbe(*probe); });
}

OMNIMERGE_COMMAND(hw, AddHw);

}  // namespace
}  // namespace omnimerge::app
