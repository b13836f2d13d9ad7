// The simulator's commands:
//   omnimerge scan --world NAME_OR_FILE --pose X,Y,THETA [--seed N] [--exact] [--json]
//   omnimerge drive --world W --start X,Y,THETA|NAME (--waypoints "x,y;x,y" | --script F.yaml)
//                   --out RUN.omlog [--seconds S] [--seed N]
//   omnimerge bench sim [--seconds S] [--json]
#include <chrono>
#include <ctime>
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/command.h"
#include "app/route_driver.h"
#include "config/yaml_loader.h"
#include "nav/slam/trajectory.h"
#include "robot/file_io.h"
#include "robot/log_replay.h"
#include "sim/rng.h"
#include "sim/sim_robot.h"
#include "worlds/world_loader.h"

namespace omnimerge::app {
namespace {

Result<std::vector<double>> ParseNumbers(const std::string& text, char sep, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) {
    try {
      size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      return InvalidArgument(what + ": '" + item + "' is not a finite number");
    }
  }
  return out;
}

// "X,Y,THETA" or the name of one of the world's start poses; errors name
// the option (`option`) and the world's start poses.
Result<Pose2> ParsePose(const std::string& text, const worlds::World& world, const std::string& option) {
  if (const worlds::NamedPose* p = world.FindStartPose(text)) return p->X_WB;
  Result<std::vector<double>> v = ParseNumbers(text, ',', option);
  if (!v.ok() || v->size() != 3) {
    std::string names;
    for (const worlds::NamedPose& p : world.start_poses) names += (names.empty() ? "" : ", ") + p.name;
    return InvalidArgument(option + ": expected X,Y,THETA (m, m, rad) or a start pose of world '" + world.name +
                           "' (" + (names.empty() ? "it has none" : names) + "), got '" + text + "'");
  }
  return Pose2{(*v)[0], (*v)[1], NormalizeAngle((*v)[2])};
}

nlohmann::json ScanJson(const std::string& id, double height, const LaserScan& s) {
  nlohmann::json ranges = nlohmann::json::array();
  for (float r : s.ranges) {
    if (std::isfinite(r)) ranges.push_back(r);
    else ranges.push_back(nullptr);
  }
  return {{"sensor_id", id},
          {"stamp_s", s.stamp.seconds()},
          {"mounting_pose", {s.X_BL.x, s.X_BL.y, s.X_BL.theta}},
          {"height_m", height},
          {"angle_min", s.angle_min},
          {"angle_increment", s.angle_increment},
          {"range_min", s.range_min},
          {"range_max", s.range_max},
          {"ranges", ranges}};
}

struct ScanArgs {
  std::string world, pose;
  uint64_t seed = 0;
  bool exact = false, json = false;
};

Status RunScan(const ScanArgs& a) {
  OM_ASSIGN_OR_RETURN(worlds::World world, worlds::LoadWorld(a.world));
  OM_ASSIGN_OR_RETURN(Pose2 pose, ParsePose(a.pose, world, "--pose"));
  sim::SimOptions o{.seed = a.seed};
  o.laser.noise = !a.exact;
  const RobotDescription description;
  OM_ASSIGN_OR_RETURN(auto model, sim::SimModel::FromWorld(world, description, o));
  sim::SimulatedRobot robot(model, pose);
  nlohmann::json scans = nlohmann::json::array();
  for (size_t i = 0; i < model->lasers().size(); ++i) {
    const sim::LaserModel& l = model->lasers()[i];
    const LaserScan s = robot.SimulateScan(static_cast<int>(i));
    scans.push_back(ScanJson(l.id, l.height_m, s));
    if (!a.json) {
      int returns = 0;
      for (float r : s.ranges) returns += std::isfinite(r);
      std::cout << l.id << ": " << s.ranges.size() << " beams, " << returns << " returns, beam "
                << 340 << " (forward) = " << s.ranges[340] << " m\n";
    }
  }
  if (a.json) {
    const nlohmann::json j = {{"world", world.name}, {"pose", {pose.x, pose.y, pose.theta}},
                              {"seed", a.seed}, {"noise", !a.exact}, {"scans", scans}};
    std::cout << j.dump(2) << "\n";
  }
  return Status::Ok();
}

// A velocity script: a list of {duration, linear, angular} steps.
struct ScriptStep {
  double duration_s = 1;     // s
  double linear_mps = 0;     // m/s
  double angular_radps = 0;  // rad/s
  Status Validate() const {
    return duration_s > 0 ? Status::Ok() : InvalidArgument("script step duration must be > 0 s");
  }
  template <typename V>
  void Fields(V& v) {
    v("duration", duration_s, "s");
    v("linear", linear_mps, "m/s");
    v("angular", angular_radps, "rad/s");
  }
};
struct Script {
  std::vector<ScriptStep> steps;
  Status Validate() const { return Status::Ok(); }
  template <typename V>
  void Fields(V& v) { v("steps", steps, "list of {duration, linear, angular}"); }
};

struct DriveArgs {
  std::string world = "floor", start = "corridor", waypoints, script, out;
  std::string truth;  // ground-truth trajectory file to write (X_WB at every physics step), empty = none
  std::string laser_phase;  // s per laser, "A,B" (empty: every laser scans at t = 0 mod its period)
  double laser_rate_hz = sim::UrgOptions{}.rate_hz;  // Hz, scans per second of every laser
  double odometry_rate_hz = sim::OdometryNoise{}.rate_hz;  // Hz, odometry messages per second
  std::string odometry_bias;  // "LEFT,RIGHT,SEPARATION", fractions (sim/odometry_model.h); empty = none
  double seconds = 60;
  uint64_t seed = 0;
  bool loop = false;
  int laps = 1;  // times the waypoints are driven
  bool laser_sweep = false;  // each beam where the base is at its time (the URG-04LX's 67 ms sweep)
};

// Front clearance from the last front scan (+inf before the first).
struct ClearanceSink : SensorSink {
  double clearance = LaserScan::kNoReturn;
  std::string front;
  void AddScan(std::string_view id, const LaserScan& s) override {
    if (id == front) clearance = FrontClearance(s, 0.5);
  }
  void AddImage(std::string_view, const OmniImage&) override {}
  void AddOdometry(const Odometry&) override {}
};

Status RunDrive(const DriveArgs& a) {
  if (a.waypoints.empty() == a.script.empty()) {
    return InvalidArgument("drive: give exactly one of --waypoints and --script");
  }
  if (!(a.seconds > 0 && a.seconds <= 1e6)) return InvalidArgument("--seconds must be in (0, 1e6]");
  if (a.laps < 1 || a.laps > 100000 || (a.laps > 1 && a.waypoints.empty())) {
    return InvalidArgument("--laps: expected 1 to 100000 laps of --waypoints, got " + std::to_string(a.laps));
  }
  OM_ASSIGN_OR_RETURN(worlds::World world, worlds::LoadWorld(a.world));
  OM_ASSIGN_OR_RETURN(Pose2 start, ParsePose(a.start, world, "--start"));
  const RobotDescription description;
  sim::SimOptions sim_options{.seed = a.seed};
  sim_options.laser.rate_hz = a.laser_rate_hz;
  sim_options.odometry.rate_hz = a.odometry_rate_hz;
  if (!a.odometry_bias.empty()) {
    OM_ASSIGN_OR_RETURN(std::vector<double> b, ParseNumbers(a.odometry_bias, ',', "--odometry-bias"));
    if (b.size() != 3) {
      return InvalidArgument("--odometry-bias: expected LEFT,RIGHT,SEPARATION (fractions), got '" + a.odometry_bias +
                             "'");
    }
    sim_options.odometry.bias_left = b[0];
    sim_options.odometry.bias_right = b[1];
    sim_options.odometry.bias_separation = b[2];
  }
  sim_options.laser.sweep = a.laser_sweep;
  if (!a.laser_phase.empty()) {
    OM_ASSIGN_OR_RETURN(sim_options.laser_phase_s, ParseNumbers(a.laser_phase, ',', "--laser-phase"));
  }
  Result<std::shared_ptr<const sim::SimModel>> made = sim::SimModel::FromWorld(world, description, sim_options);
  if (!made.ok()) return InvalidArgument("drive: " + made.status().message());
  const std::shared_ptr<const sim::SimModel> model = *made;
  sim::SimulatedRobot robot(model, start);
  OM_ASSIGN_OR_RETURN(std::unique_ptr<LogRecorder> rec, LogRecorder::Create(a.out));
  ClearanceSink clear;
  clear.front = model->lasers().empty() ? "" : model->lasers()[0].id;
  TeeSink tee(rec.get(), &clear);
  std::vector<ScriptStep> steps;
  std::unique_ptr<RouteDriver> driver;
  if (!a.script.empty()) {
    OM_ASSIGN_OR_RETURN(Script s, config::LoadYamlFile<Script>(a.script));
    steps = s.steps;
  } else {
    std::vector<Point2> route;
    std::stringstream ss(a.waypoints);
    std::string pt;
    while (std::getline(ss, pt, ';')) {
      OM_ASSIGN_OR_RETURN(std::vector<double> v, ParseNumbers(pt, ',', "--waypoints"));
      if (v.size() != 2) return InvalidArgument("--waypoints: expected \"x,y;x,y;...\", got '" + pt + "'");
      route.push_back({v[0], v[1]});
    }
    const std::vector<Point2> lap = route;
    for (int k = 1; k < a.laps; ++k) route.insert(route.end(), lap.begin(), lap.end());
    driver = std::make_unique<RouteDriver>(route, a.loop, RouteDriverOptions{});
  }
  const Duration control = Duration::FromMilliseconds(100);  // 10 Hz control loop
  const Time end = Time::FromSeconds(a.seconds);
  double script_t = 0;
  size_t step_i = 0;
  int64_t contacts = 0;
  std::vector<nav::TimedPose> truth{{robot.Now().seconds(), robot.ground_truth()}};
  while (robot.Now() < end) {
    VelocityCommand c;
    if (driver) {
      if (driver->Done()) break;
      c = driver->Command(robot.ground_truth(), clear.clearance);
    } else {
      while (step_i < steps.size() && robot.Now().seconds() >= script_t + steps[step_i].duration_s - 1e-9) {
        script_t += steps[step_i++].duration_s;
      }
      if (step_i >= steps.size()) break;
      c = {.linear_mps = steps[step_i].linear_mps, .angular_radps = steps[step_i].angular_radps};
    }
    c.stamp = robot.Now();
    rec->AddCommand(c);
    OM_RETURN_IF_ERROR(robot.base().Send(c));
    if (a.truth.empty()) {
      OM_RETURN_IF_ERROR(robot.SpinUntil(robot.Now() + control, tee));
    } else {  // step by step, the ground truth at each
      for (const Time until = robot.Now() + control; robot.Now() < until;) {
        OM_RETURN_IF_ERROR(robot.SpinUntil(robot.Now() + model->step(), tee));
        truth.push_back({robot.Now().seconds(), robot.ground_truth()});
      }
    }
    contacts += robot.state().base.in_contact;
  }
  OM_RETURN_IF_ERROR(robot.base().Stop());
  OM_RETURN_IF_ERROR(rec->Close());
  if (!a.truth.empty()) OM_RETURN_IF_ERROR(WriteFileAtomically(a.truth, nav::FormatTrajectory(truth)));
  const Pose2 t = robot.ground_truth(), o = robot.state().odometry.X_OB;
  const nlohmann::json j = {{"log", a.out}, {"world", world.name}, {"seconds", robot.Now().seconds()},
                            {"records", rec->records_written()},
                            {"start", {start.x, start.y, start.theta}},
                            {"ground_truth_end", {t.x, t.y, t.theta}},
                            {"odometry_end", {o.x, o.y, o.theta}},
                            {"control_periods_in_contact", contacts},
                            {"route_done", driver ? driver->Done() : step_i >= steps.size()}};
  std::cout << j.dump(2) << "\n";
  return Status::Ok();
}

struct BenchArgs {
  double seconds = 600;
  int fans = 20000;
  bool json = false;
};

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU seconds of this thread: the one-core cost, unaffected by other load on
// a shared machine (wall time is reported beside it).
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct NullSink : SensorSink {
  int64_t n = 0;
  void AddScan(std::string_view, const LaserScan&) override { ++n; }
  void AddImage(std::string_view, const OmniImage&) override { ++n; }
  void AddOdometry(const Odometry&) override { ++n; }
};

// Drives the corridor of "floor" back and forth with the route driver for
// `seconds` of simulated time; returns wall seconds.
struct Timing {
  double wall_s = 0, cpu_s = 0;
};

Result<Timing> TimedRun(const worlds::World& world, const sim::SimOptions& o, double seconds,
                        Pose2* end, int64_t* measurements) {
  OM_ASSIGN_OR_RETURN(auto model, sim::SimModel::FromWorld(world, RobotDescription{}, o));
  const worlds::NamedPose* start = world.FindStartPose("corridor");
  sim::SimulatedRobot robot(model, start ? start->X_WB : Pose2{});
  RouteDriver driver({{24, 1}, {2, 1}}, /*loop=*/true, RouteDriverOptions{.cruise_mps = 0.8});
  ClearanceSink clear;
  clear.front = model->lasers().empty() ? "" : model->lasers()[0].id;
  NullSink count;
  TeeSink tee(&clear, &count);
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuSeconds();
  const Time stop = Time::FromSeconds(seconds);
  while (robot.Now() < stop) {
    OM_RETURN_IF_ERROR(robot.base().Send(driver.Command(robot.ground_truth(), clear.clearance)));
    OM_RETURN_IF_ERROR(robot.SpinUntil(robot.Now() + Duration::FromMilliseconds(100), tee));
  }
  const Timing t{Since(t0), ThreadCpuSeconds() - c0};
  *end = robot.ground_truth();
  *measurements = count.n;
  return t;
}

Status RunBench(const BenchArgs& a) {
  if (!(a.seconds > 0) || a.fans <= 0) return InvalidArgument("--seconds and --fans must be > 0");
  OM_ASSIGN_OR_RETURN(worlds::World world, worlds::LoadWorld("floor"));
  const sim::SimOptions full{.seed = 1, .physics_rate_hz = 100};
  Pose2 end;
  int64_t measurements = 0, m2 = 0;
  OM_ASSIGN_OR_RETURN(Timing wall, TimedRun(world, full, a.seconds, &end, &measurements));
  sim::SimOptions physics_only = full;
  physics_only.lasers = false;
  Pose2 end2;
  OM_ASSIGN_OR_RETURN(Timing wall_physics, TimedRun(world, physics_only, a.seconds, &end2, &m2));

  // Ray throughput of the 2D path at the laser plane, from poses in the corridor.
  OM_ASSIGN_OR_RETURN(auto model, sim::SimModel::FromWorld(world, RobotDescription{}, full));
  const sim::SegmentGrid& grid = model->grid(0);
  const sim::FanTable& fan = model->fan();
  const double range = full.laser.range_max_m;
  sim::Rng rng(9);
  std::vector<Pose2> poses;
  for (int i = 0; i < 256; ++i) {
    poses.push_back({1 + 24 * rng.Uniform(), 0.3 + 1.4 * rng.Uniform(), 6.2832 * rng.Uniform() - 3.1416});
  }
  sim::SegmentGrid::Scratch scratch;
  std::vector<sim::RayHit> hits;
  double checksum = 0;
  double t0 = ThreadCpuSeconds();
  for (int i = 0; i < a.fans; ++i) {
    grid.CastFan(poses[i % poses.size()], fan, range, &scratch, &hits);
    checksum += hits[i % hits.size()].distance < 100 ? hits[i % hits.size()].distance : 0;
  }
  const double fan_rays = static_cast<double>(a.fans) * fan.size() / (ThreadCpuSeconds() - t0);
  const int single = a.fans * fan.size() / 10;
  t0 = ThreadCpuSeconds();
  for (int i = 0; i < single; ++i) {
    const Pose2& p = poses[i % poses.size()];
    const sim::RayHit h = grid.CastRay({p.x, p.y}, p.theta + 0.0061 * (i % 1024), range);
    checksum += h.hit() ? h.distance : 0;
  }
  const double dda_rays = single / (ThreadCpuSeconds() - t0);
  const int brute = std::max(1000, single / 200);
  t0 = ThreadCpuSeconds();
  for (int i = 0; i < brute; ++i) {
    const Pose2& p = poses[i % poses.size()];
    const sim::RayHit h = grid.CastRayBruteForce({p.x, p.y}, p.theta + 0.0061 * (i % 1024), range);
    checksum += h.hit() ? h.distance : 0;
  }
  const double brute_rays = brute / (ThreadCpuSeconds() - t0);

  const nlohmann::json j = {
      {"benchmark", "sim"},
      {"world", "floor"},
      {"sim_seconds", a.seconds},
      {"physics_rate_hz", full.physics_rate_hz},
      {"laser_rate_hz", full.laser.rate_hz},
      {"lasers", model->lasers().size()},
      {"beams_per_scan", fan.size()},
      {"timing", "thread CPU time (one core); *_wall use wall-clock time"},
      {"real_time_factor", a.seconds / wall.cpu_s},
      {"real_time_factor_wall", a.seconds / wall.wall_s},
      {"real_time_factor_physics_only", a.seconds / wall_physics.cpu_s},
      {"measurements", measurements},
      {"end_pose", {end.x, end.y, end.theta}},
      {"segments_at_laser_height", grid.size()},
      {"rays_per_second", fan_rays},
      {"rays_per_second_single_ray_grid", dda_rays},
      {"baseline_rays_per_second_brute_force", brute_rays},
      {"speedup_vs_brute_force", fan_rays / brute_rays},
      {"checksum", checksum},
  };
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto scan = std::make_shared<ScanArgs>();
  CLI::App* s = ctx.root.add_subcommand("scan", "Print both simulated URG-04LX scans at a pose");
  s->add_option("--world", scan->world, "built-in world name or world file")->required();
  s->add_option("--pose", scan->pose, "X,Y,THETA (m, m, rad) of the base in W, or a start pose name")
      ->required();
  s->add_option("--seed", scan->seed, "noise seed")->capture_default_str();
  s->add_flag("--exact", scan->exact, "no range noise (still mm-quantised)");
  s->add_flag("--json", scan->json, "print the scans as JSON (no return = null)");
  ctx.OnRun(s, [scan] { return RunScan(*scan); });

  auto drive = std::make_shared<DriveArgs>();
  CLI::App* d = ctx.root.add_subcommand("drive", "Drive the simulated robot headless and record the run");
  d->add_option("--world", drive->world, "built-in world name or world file")->capture_default_str();
  d->add_option("--start", drive->start, "X,Y,THETA or a start pose name")->capture_default_str();
  d->add_option("--waypoints", drive->waypoints, "\"x,y;x,y;...\" in W, driven by pure pursuit");
  d->add_flag("--loop", drive->loop, "after the last waypoint, drive back to the first");
  d->add_option("--laps", drive->laps, "drive the waypoints this many times (until --seconds at most)")
      ->capture_default_str();
  d->add_option("--script", drive->script, "velocity script YAML: steps: [{duration, linear, angular}]");
  d->add_option("--seconds", drive->seconds, "simulated time limit")->capture_default_str();
  d->add_option("--seed", drive->seed, "scenario seed")->capture_default_str();
  d->add_option("--laser-phase", drive->laser_phase,
                "s per laser, \"A,B\": delay of each laser's first scan (lasers on their own clocks)");
  d->add_option("--laser-rate", drive->laser_rate_hz, "Hz, scans per second of every laser (a whole fraction "
                "of the 100 Hz physics)")->capture_default_str();
  d->add_option("--odometry-rate", drive->odometry_rate_hz, "Hz, odometry messages per second (a whole "
                "fraction of the 100 Hz physics)")->capture_default_str();
  d->add_option("--odometry-bias", drive->odometry_bias, "LEFT,RIGHT,SEPARATION: systematic scale errors of the "
                "wheels and of the wheel separation (fractions, each in (-0.5, 0.5)); default none");
  d->add_flag("--laser-sweep", drive->laser_sweep, "beams taken one after another as the laser's mirror turns "
              "(67 ms per URG-04LX scan, each beam where the base then is); default: each scan from one pose");
  d->add_option("--out", drive->out, "run log to write (omnimerge log format)")->required();
  d->add_option("--truth", drive->truth, "ground-truth trajectory to write (X_WB at every physics step, the "
                "trajectory format; for eval trajectory --reference)");
  ctx.OnRun(d, [drive] { return RunDrive(*drive); });

  auto bench = std::make_shared<BenchArgs>();
  CLI::App* b = ctx.Group("bench", kBenchDescription)
                    ->add_subcommand("sim", "Simulator real-time factor and 2D ray throughput");
  b->add_option("--seconds", bench->seconds, "simulated seconds per run")->capture_default_str();
  b->add_option("--fans", bench->fans, "682-beam fans for the ray benchmark")->capture_default_str();
  b->add_flag("--json", bench->json, "pretty-print the JSON");
  ctx.OnRun(b, [bench] { return RunBench(*bench); });
}

OMNIMERGE_COMMAND(sim, Add);

}  // namespace
}  // namespace omnimerge::app
