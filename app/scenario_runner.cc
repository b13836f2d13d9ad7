#include "app/scenario_runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "app/alignment.h"
#include "app/output.h"
#include "app/progress.h"
#include "app/route_driver.h"
#include "robot/log_replay.h"
#include "nav/map/occupancy_grid.h"
#include "nav/merge/online_mapper.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"
#include "sim/sim_robot.h"
#include "worlds/route_planner.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge::app {
namespace {

using Clock = std::chrono::steady_clock;

// A start pose drawn uniformly in the region's free space (clearance 0.5 m).
Result<Pose2> DrawStart(const worlds::World& world, const sim::SimModel& model,
                        const std::string& region_name, std::mt19937_64& rng) {
  const worlds::Region* region = world.FindRegion(region_name);
  if (!region) return NotFound("world '" + world.name + "' has no region '" + region_name + "'");
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const Point2& p : region->polygon) {
    x0 = std::min(x0, p.x); x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y); y1 = std::max(y1, p.y);
  }
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), ut(-std::numbers::pi, std::numbers::pi);
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const Point2 p{ux(rng), uy(rng)};
    const double theta = ut(rng);
    if (!worlds::PointInPolygon(region->polygon, p)) continue;
    bool clear = true;
    for (const worlds::Segment2& s : model.collision()) {
      if (worlds::DistanceToSegment(s, p) < 0.5) { clear = false; break; }
    }
    if (clear) return Pose2{p.x, p.y, theta};
  }
  return FailedPrecondition("region '" + region_name + "' has no free spot with 0.5 m clearance");
}

// Ground-truth trajectory of a run, for lookups by time.
struct Trajectory {
  std::vector<std::pair<Time, Pose2>> poses;
  Pose2 At(Time t) const {
    auto it = std::lower_bound(poses.begin(), poses.end(), t,
                               [](const auto& a, Time b) { return a.first < b; });
    if (it == poses.end()) return poses.back().second;
    return it->second;
  }
};

// Forwards to the mapper and keeps the front clearance for the driver.
class Tap : public SensorSink {
 public:
  explicit Tap(nav::OnlineMapper* mapper) : mapper_(mapper) {}
  void AddScan(std::string_view id, const LaserScan& s) override {
    if (id == "laser_front") clearance_ = FrontClearance(s, 0.5);
    mapper_->AddScan(id, s);
  }
  void AddImage(std::string_view id, const OmniImage& i) override { mapper_->AddImage(id, i); }
  void AddOdometry(const Odometry& o) override { mapper_->AddOdometry(o); }
  double clearance() const { return clearance_; }

 private:
  nav::OnlineMapper* mapper_;
  double clearance_ = std::numeric_limits<double>::infinity();
};

struct LoadedMap {
  std::string name;
  nav::SavedMap map;
  PreparedMap info;
};

struct RunOutput {
  std::unique_ptr<nav::OnlineMapper> mapper;
  Trajectory truth;
  double simulated_s = 0;
  std::string log_path;  // when recorded
};

uint64_t RunSeed(uint64_t scenario_seed, size_t run_index) {
  return scenario_seed * 1000003ull + run_index * 7919ull + 17;
}

class Runner {
 public:
  Runner(const Scenario& s, const RunScenarioOptions& o, uint64_t seed)
      : s_(s), o_(o), seed_(seed) {}

  Status Init() {
    std::string world = s_.world;
    if (world.find('/') != std::string::npos && !std::filesystem::path(world).is_absolute() &&
        !o_.scenario_dir.empty()) {
      world = (std::filesystem::path(o_.scenario_dir) / world).string();
    }
    OM_ASSIGN_OR_RETURN(world_, worlds::LoadWorld(world));
    OM_ASSIGN_OR_RETURN(render::Scene scene, render::SceneFromWorld(world_));
    render::OmniCameraOptions co;
    co.noise_seed = seed_;
    OM_ASSIGN_OR_RETURN(camera_, render::OmniCamera::Create(scene, co));
    spdlog::info("camera: {}", camera_->renderer());
    return Status::Ok();
  }

  Result<RunOutput> Drive(const ScenarioRun& run, size_t run_index,
                          const std::vector<const LoadedMap*>& preload) {
    sim::SimOptions so;
    so.seed = RunSeed(seed_, run_index);
    OM_ASSIGN_OR_RETURN(auto model, sim::SimModel::FromWorld(world_, description_, so));
    std::mt19937_64 rng(so.seed);
    Pose2 start;
    if (!run.start.pose.empty()) {
      start = {run.start.pose[0], run.start.pose[1], run.start.pose[2]};
    } else if (!run.start.start.empty()) {
      const worlds::NamedPose* p = world_.FindStartPose(run.start.start);
      if (!p) return NotFound("run '" + run.name + "': world has no start pose '" + run.start.start + "'");
      start = p->X_WB;
    } else {
      OM_ASSIGN_OR_RETURN(start, DrawStart(world_, *model, run.start.region, rng));
    }
    RunOutput out;
    OM_ASSIGN_OR_RETURN(out.mapper, nav::OnlineMapper::Create(description_, mapper_options_));
    for (const LoadedMap* m : preload) {
      OM_RETURN_IF_ERROR(out.mapper->AddLoadedMap(m->map).WithContext("preloading '" + m->name + "'"));
    }
    sim::SimulatedRobot robot(model, start);
    Tap tap(out.mapper.get());
    std::unique_ptr<LogRecorder> recorder;
    if (o_.record_logs) {
      OM_RETURN_IF_ERROR(EnsureDirectory(o_.out_dir + "/maps"));
      out.log_path = o_.out_dir + "/maps/" + run.name + ".omlog";
      OM_ASSIGN_OR_RETURN(recorder, LogRecorder::Create(out.log_path));
    }
    TeeSink tee(&tap, recorder.get());
    SensorSink& sink = recorder ? static_cast<SensorSink&>(tee) : tap;
    std::vector<Point2> route = run.route;
    if (run.tour) {
      OM_ASSIGN_OR_RETURN(worlds::Tour tour, worlds::PlanTour(world_, {start.x, start.y}));
      route = std::move(tour.waypoints);
      spdlog::info("run '{}': tour of {:.1f} m through {} regions", run.name, tour.length_m, tour.regions.size());
    }
    RouteDriverOptions dopt;
    dopt.cruise_mps = run.speed_mps;
    RouteDriver driver(route, run.loop_route, dopt);
    if (run.from_nearest) driver.StartNearest({start.x, start.y});
    const Duration step = Duration::FromMilliseconds(100);
    Progress progress("run " + run.name, static_cast<int64_t>(run.duration_s));
    Time t;
    for (; t.seconds() < run.duration_s && !driver.Done(); t += step) {
      const VelocityCommand cmd = driver.Command(robot.ground_truth(), tap.clearance());
      OM_RETURN_IF_ERROR(robot.base().Send(cmd));
      OM_RETURN_IF_ERROR(robot.SpinUntil(t, sink));
      out.truth.poses.emplace_back(t, robot.ground_truth());
      if (out.mapper->WantsImage()) {
        OM_ASSIGN_OR_RETURN(OmniImage image, camera_->Capture(robot.ground_truth(), t));
        sink.AddImage("omnicam", image);
      }
      progress.Update(static_cast<int64_t>(t.seconds()));
    }
    out.simulated_s = t.seconds();
    if (recorder) OM_RETURN_IF_ERROR(recorder->Close().WithContext("recording run '" + run.name + "'"));
    spdlog::info("run '{}': {:.0f} s simulated, {} references, {} events", run.name, out.simulated_s,
                 out.mapper->references(), out.mapper->events().size());
    return out;
  }

  // Ground truth of every landmark of the mapper's state.
  std::vector<Pose2> LandmarkTruth(const RunOutput& r, const std::vector<const LoadedMap*>& preload) const {
    std::vector<Pose2> gt;
    for (const nav::ReferenceOrigin& o : r.mapper->origins()) {
      if (o.map < 0) {
        gt.push_back(r.truth.At(o.stamp));
      } else {
        const auto& g = preload[o.map]->map.ground_truth_X_WR;
        gt.push_back(g && o.index < static_cast<int>(g->size()) ? (*g)[o.index] : Pose2{});
      }
    }
    return gt;
  }

  Result<LoadedMap> Prepare(const ScenarioRun& run, size_t index,
                            const std::vector<const LoadedMap*>& preload) {
    OM_ASSIGN_OR_RETURN(RunOutput r, Drive(run, index, preload));
    OM_ASSIGN_OR_RETURN(nav::SavedMap map, r.mapper->Snapshot(run.name));
    map.ground_truth_X_WR = LandmarkTruth(r, preload);
    PreparedMap info;
    info.name = run.name;
    info.log_path = r.log_path;
    info.X_WM = r.truth.poses.empty() ? Pose2{} : r.truth.poses.front().second;
    info.references = static_cast<int>(map.references.size());
    {
      std::vector<Point2> est, tru;
      for (size_t i = 0; i < map.references.size(); ++i) {
        est.push_back({map.references[i].X_MR.x, map.references[i].X_MR.y});
        tru.push_back({(*map.ground_truth_X_WR)[i].x, (*map.ground_truth_X_WR)[i].y});
      }
      info.map_rms_error_m = AlignedRms(est, tru);
      spdlog::info("map '{}': {} references, RMS error {:.3f} m against ground truth", run.name,
                   est.size(), info.map_rms_error_m);
    }
    const std::string dir = o_.out_dir + "/maps";
    OM_RETURN_IF_ERROR(EnsureDirectory(dir));
    info.map_path = dir + "/" + run.name + ".ommap";
    OM_RETURN_IF_ERROR(nav::SaveMap(map, info.map_path));
    return LoadedMap{run.name, std::move(map), std::move(info)};
  }

  Result<RunReport> Evaluate(const ScenarioRun& run, const RunOutput& r,
                             const std::vector<const LoadedMap*>& preload) const;

  const Scenario& s_;
  const RunScenarioOptions& o_;
  uint64_t seed_;
  worlds::World world_;
  RobotDescription description_;
  nav::OnlineMapperOptions mapper_options_;
  std::unique_ptr<render::OmniCamera> camera_;
};

Result<RunReport> Runner::Evaluate(const ScenarioRun& run, const RunOutput& r,
                                   const std::vector<const LoadedMap*>& preload) const {
  RunReport rep;
  rep.scenario = s_.name;
  rep.run = run.name;
  rep.seed = seed_;
  rep.simulated_seconds = r.simulated_s;
  for (const LoadedMap* m : preload) rep.loaded_maps.push_back(m->name);
  const double radius = rep.revisit_radius_m;
  const std::vector<nav::ReferenceOrigin>& origins = r.mapper->origins();
  const std::vector<Pose2> gt = LandmarkTruth(r, preload);

  auto truth_of = [&](int map, int index) -> Pose2 {
    if (map < 0) return index < static_cast<int>(gt.size()) ? gt[index] : Pose2{};
    const auto& g = preload[map]->map.ground_truth_X_WR;
    return g && index < static_cast<int>(g->size()) ? (*g)[index] : Pose2{};
  };
  // Frame of each loaded map in W, by alignment of its estimates to its truth.
  std::vector<Pose2> X_W_loaded;
  for (const LoadedMap* m : preload) {
    std::vector<Point2> est, tru;
    for (size_t i = 0; i < m->map.references.size() && m->map.ground_truth_X_WR; ++i) {
      est.push_back({m->map.references[i].X_MR.x, m->map.references[i].X_MR.y});
      tru.push_back({(*m->map.ground_truth_X_WR)[i].x, (*m->map.ground_truth_X_WR)[i].y});
    }
    X_W_loaded.push_back(AlignRigid(est, tru));
  }
  // The merged state stays in the run's own frame (nav/merge/state_augmentation.h):
  // the robot's start pose in W.
  const Pose2 X_W_current = r.truth.poses.empty() ? Pose2{} : r.truth.poses.front().second;
  std::vector<bool> merged(preload.size(), false);
  std::vector<int> detected_at;  // references with an accepted event
  for (const nav::MapperEvent& e : r.mapper->events()) {
    JudgedEvent j;
    j.kind = e.kind == nav::MapperEvent::Kind::kMerge ? "merge"
             : e.kind == nav::MapperEvent::Kind::kLoopClosure ? "loop_closure" : "rejected";
    j.time_s = e.stamp.seconds();
    j.reference = e.reference;
    j.map = e.map < 0 ? "current" : preload[e.map]->name;
    j.matched_reference = e.matched;
    j.posterior = e.posterior;
    j.reason = e.reason;
    j.contradiction = e.contradiction;
    const Pose2 here = r.truth.At(e.stamp);
    j.where_W = {here.x, here.y};
    const Pose2 there = truth_of(e.map, e.matched);
    j.gt_distance_m = TranslationDistance(here, there);
    j.correct = j.gt_distance_m <= radius;
    if (e.kind != nav::MapperEvent::Kind::kRejected && e.reference < static_cast<int>(gt.size())) {
      const Pose2 truth_match = there.Between(gt[e.reference]);
      j.match_error_m = TranslationDistance(truth_match, e.X_match);
      j.match_error_deg = RotationDistance(truth_match, e.X_match) * 180 / std::numbers::pi;
    }
    if (e.kind == nav::MapperEvent::Kind::kMerge) {
      const Pose2 truth_M2M1 = X_W_loaded[e.map].Inverse() * X_W_current;
      j.transform_error_m = TranslationDistance(truth_M2M1 * Pose2{}, e.X_M2M1 * Pose2{});
      j.transform_error_deg = RotationDistance(truth_M2M1, e.X_M2M1) * 180 / std::numbers::pi;
      const Pose2 truth_ref = X_W_current.Inverse() * gt[e.reference];
      j.drift_m = TranslationDistance(truth_ref, e.X_M1R);
      j.drift_deg = RotationDistance(truth_ref, e.X_M1R) * 180 / std::numbers::pi;
      if (j.correct) merged[e.map] = true;
      rep.posterior_pictures.push_back(
          DrawPosterior(e.posterior_all, "posterior at the merge with '" + j.map + "'"));
      rep.place_query_ms = e.query_ms;
      rep.exhaustive_match_ms = std::max(rep.exhaustive_match_ms, e.exhaustive_ms);
    }
    if (j.kind != "rejected") detected_at.push_back(e.reference);
    rep.events.push_back(j);
  }
  rep.place_query_ms = r.mapper->mean_query_ms();
  // Missed merges: loaded maps the robot truly came within the radius of.
  for (size_t m = 0; m < preload.size(); ++m) {
    const auto& g = preload[m]->map.ground_truth_X_WR;
    if (!g || merged[m]) continue;
    bool visited = false;
    for (const auto& [t, p] : r.truth.poses) {
      for (const Pose2& q : *g) visited = visited || TranslationDistance(p, q) <= radius;
      if (visited) break;
    }
    if (visited) rep.reachable_maps_missed.push_back(preload[m]->name);
  }
  // False negatives: this run's references taken within the radius of an
  // earlier reference (older than the filter's excluded recent ones) or of a
  // loaded one, with no accepted event.
  const int excluded = mapper_options_.filter.exclude_recent;
  for (size_t k = 0; k < origins.size(); ++k) {
    if (origins[k].map >= 0) continue;
    if (std::find(detected_at.begin(), detected_at.end(), static_cast<int>(k)) != detected_at.end()) continue;
    bool revisit = false;
    for (size_t i = 0; i < origins.size() && !revisit; ++i) {
      const bool older_own = origins[i].map < 0 && origins[i].index + excluded < origins[k].index;
      const bool loaded = origins[i].map >= 0;
      revisit = (older_own || loaded) && TranslationDistance(gt[i], gt[k]) <= radius;
    }
    for (size_t m = 0; m < preload.size() && !revisit; ++m) {
      const auto& g = preload[m]->map.ground_truth_X_WR;
      for (size_t q = 0; g && q < g->size() && !revisit; ++q) revisit = TranslationDistance((*g)[q], gt[k]) <= radius;
    }
    if (revisit) rep.false_negatives_W.push_back({gt[k].x, gt[k].y});
  }
  // Final map against ground truth.
  OM_ASSIGN_OR_RETURN(nav::SavedMap final_map, r.mapper->Snapshot(run.name));
  std::vector<Point2> est, tru;
  std::vector<Pose2> est_poses, gt_poses;
  std::vector<LaserScan> scans;
  for (size_t i = 0; i < final_map.references.size() && i < gt.size(); ++i) {
    est.push_back({final_map.references[i].X_MR.x, final_map.references[i].X_MR.y});
    tru.push_back({gt[i].x, gt[i].y});
  }
  Pose2 X_WM;
  rep.map_rms_error_m = AlignedRms(est, tru, &X_WM);
  for (size_t i = 0; i < est.size(); ++i) {
    for (const LaserScan& s : final_map.references[i].scans) {
      est_poses.push_back(X_WM * final_map.references[i].X_MR);
      gt_poses.push_back(gt[i]);
      scans.push_back(s);
    }
  }
  rep.references = static_cast<int>(est.size());
  const nav::GridOptions go;
  const nav::OccupancyGrid est_grid = nav::OccupancyGrid::FromScans(est_poses, scans, go);
  const nav::OccupancyGrid gt_grid = nav::OccupancyGrid::FromScans(gt_poses, scans, go);
  rep.acceptance_index = nav::CompareGrids(est_grid, gt_grid).acceptance_index;

  // Picture: the estimated map in W, ground-truth path, event markers.
  const std::vector<uint8_t> cells = est_grid.ToImage();
  cv::Mat grey(est_grid.height(), est_grid.width(), CV_8UC1, const_cast<uint8_t*>(cells.data()));
  cv::Mat pic;
  cv::cvtColor(grey, pic, cv::COLOR_GRAY2BGR);
  const double res = est_grid.resolution();
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>((x - est_grid.min_x()) / res),
                     est_grid.height() - 1 - static_cast<int>((y - est_grid.min_y()) / res));
  };
  for (size_t i = 1; i < r.truth.poses.size(); ++i) {
    const Pose2& a = r.truth.poses[i - 1].second;
    const Pose2& b = r.truth.poses[i].second;
    cv::line(pic, px(a.x, a.y), px(b.x, b.y), cv::Scalar(150, 150, 150), 1, cv::LINE_AA);
  }
  for (const JudgedEvent& e : rep.events) {
    if (e.kind == "rejected") continue;
    const cv::Scalar c = e.correct ? cv::Scalar(0, 220, 255) : cv::Scalar(255, 0, 255);
    cv::circle(pic, px(e.where_W.x, e.where_W.y), e.kind == "merge" ? 9 : 6, c, 2, cv::LINE_AA);
  }
  for (const Point2& p : rep.false_negatives_W) {
    cv::circle(pic, px(p.x, p.y), 6, cv::Scalar(255, 120, 0), 2, cv::LINE_AA);
  }
  rep.map_picture = pic;
  rep.problems = r.mapper->problems();
  return rep;
}

}  // namespace

namespace {

// The maps of the scenario's earlier runs, built in order (and the loaded
// .ommap files they name).
class Preparation {
 public:
  Preparation(const Scenario& s, const RunScenarioOptions& o) : s_(s), o_(o) {}

  Status Build(Runner& runner) {
    for (size_t i = 0; i < s_.prepare.size(); ++i) {
      const ScenarioRun& run = s_.prepare[i];
      OM_ASSIGN_OR_RETURN(auto preload, Resolve(run));
      OM_ASSIGN_OR_RETURN(LoadedMap m, runner.Prepare(run, i, preload));
      prepared_.push_back(m.info);
      maps_[run.name] = std::move(m);
    }
    return Status::Ok();
  }

  Result<std::vector<const LoadedMap*>> Resolve(const ScenarioRun& run) {
    std::vector<const LoadedMap*> out;
    for (const std::string& p : run.preload) {
      if (!maps_.count(p)) {
        std::string path = p;
        if (!std::filesystem::path(p).is_absolute() && !o_.scenario_dir.empty()) {
          path = (std::filesystem::path(o_.scenario_dir) / p).string();
        }
        OM_ASSIGN_OR_RETURN(nav::SavedMap m, nav::LoadMap(path));
        maps_[p] = LoadedMap{p, std::move(m), {}};
      }
      out.push_back(&maps_[p]);
    }
    return out;
  }

  const std::vector<PreparedMap>& prepared() const { return prepared_; }

 private:
  const Scenario& s_;
  const RunScenarioOptions& o_;
  std::map<std::string, LoadedMap> maps_;
  std::vector<PreparedMap> prepared_;
};

uint64_t ScenarioSeed(const Scenario& scenario, const RunScenarioOptions& options) {
  return options.use_seed_override ? options.seed_override : scenario.seed;
}

}  // namespace

Result<std::vector<PreparedMap>> PrepareMaps(const Scenario& scenario, const RunScenarioOptions& options) {
  OM_RETURN_IF_ERROR(scenario.Validate());
  Runner runner(scenario, options, ScenarioSeed(scenario, options));
  OM_RETURN_IF_ERROR(runner.Init());
  Preparation prep(scenario, options);
  OM_RETURN_IF_ERROR(prep.Build(runner));
  return prep.prepared();
}

Result<RunReport> RunScenario(const Scenario& scenario, const RunScenarioOptions& options) {
  const auto t0 = Clock::now();
  OM_RETURN_IF_ERROR(scenario.Validate());
  Runner runner(scenario, options, ScenarioSeed(scenario, options));
  OM_RETURN_IF_ERROR(runner.Init());
  Preparation prep(scenario, options);
  OM_RETURN_IF_ERROR(prep.Build(runner));
  OM_ASSIGN_OR_RETURN(auto preload, prep.Resolve(scenario.run));
  OM_ASSIGN_OR_RETURN(RunOutput out, runner.Drive(scenario.run, scenario.prepare.size(), preload));
  OM_ASSIGN_OR_RETURN(RunReport report, runner.Evaluate(scenario.run, out, preload));
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  OM_RETURN_IF_ERROR(WriteRunReport(report, options.out_dir));
  return report;
}

}  // namespace omnimerge::app
