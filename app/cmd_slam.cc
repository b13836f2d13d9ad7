// omnimerge slam --log FILE --out DIR: EKF SLAM (optionally the pose-graph
// back end) over a recorded run; writes trajectory.txt, map.png, result.json.
// omnimerge eval relations --log FILE --relations FILE [--json]: the
// Kümmerle et al. 2009 relations metric of that trajectory.
// omnimerge eval trajectory --log FILE --reference FILE [--picture P.png]
// [--json]: its absolute error against a reference trajectory (a corrected
// log's poses).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/command.h"
#include "app/log_tools.h"
#include "config/yaml_loader.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/map_consistency.h"
#include "nav/slam/pose_graph.h"
#include "nav/slam/trajectory.h"
#include "robot/file_io.h"

namespace omnimerge::app {
namespace {

inline constexpr int kSlamResultVersion = 1;

struct SlamArgs {
  // The pose graph is the default: it beat the EKF on every log measured
  // (docs/slam.md, "Which back end"); `ekf` is the seed's system, the baseline.
  std::string log, out, relations, reference, picture, backend = "graph";
  bool json = false;
  double max_range_m = 30.0;
  std::string lasers = "laser_front,laser_rear";  // sensor ids, the first the pair's frame
  std::string graph_options;  // YAML file of nav::PoseGraphOptions (its Fields() keys), empty = the defaults
};

struct SlamRun {
  std::unique_ptr<nav::EkfSlam> slam;
  std::vector<nav::TimedPose> poses;
  std::vector<std::pair<int, int>> loops;  // node pairs the back end closed a loop between (the picture's)
  std::vector<std::pair<int, int>> disagreeing;  // node pairs of reference scans that disagree (the picture's)
  nlohmann::json info;
};

// A pair of reference scans whose median point-to-surface distance is above
// this disagrees (the map picture and `disagreeing_pairs`): five times the
// 0.02 m typical of the real logs measured (docs/slam.md).
inline constexpr double kDisagreeingPairM = 0.1;

// The EKF's loop closures for the picture: its accepted place and
// caller-supplied closures, and its re-observations of references taken at
// least the place search's minimum path (`place.min_path_m`, along `poses`)
// before the observing scan (the covariance-gated search closes most loops
// that way). Node pairs, older first, each once.
std::vector<std::pair<int, int>> EkfLoopClosures(const nav::EkfSlam& slam,
                                                 const std::vector<nav::TimedPose>& poses) {
  const int n = static_cast<int>(poses.size());
  std::vector<double> path(n, 0);  // m travelled at each scan
  for (int i = 1; i < n; ++i) path[i] = path[i - 1] + TranslationDistance(poses[i - 1].pose, poses[i].pose);
  std::set<std::pair<int, int>> pairs;
  const auto add = [&](int reference, int node) {
    const int taken = slam.references()[reference].node;
    if (taken >= 0 && taken < n && node >= 0 && node < n && taken != node) {
      pairs.emplace(std::min(taken, node), std::max(taken, node));
    }
  };
  for (const nav::LoopClosureAttempt& c : slam.loop_closures()) {
    if (c.accepted) add(c.reference, c.node);
  }
  for (const nav::ScanObservation& o : slam.observations()) {
    const int taken = slam.references()[o.reference].node;
    if (taken >= 0 && taken < n && o.node < n && path[o.node] - path[taken] >= slam.options().place.min_path_m) {
      add(o.reference, o.node);
    }
  }
  return {pairs.begin(), pairs.end()};
}

// The map's consistency (nav/slam/map_consistency.h) as result.json has it:
// the figures and the `worst` pairs (at most 5, by their median, with the
// two scans' stamps).
nlohmann::json ConsistencyJson(const nav::MapConsistency& c, const nav::PlacedScans& m) {
  std::vector<nav::PairConsistency> worst = c.pairs;
  const size_t k = std::min<size_t>(5, worst.size());
  std::partial_sort(worst.begin(), worst.begin() + k, worst.end(),
                    [](const auto& p, const auto& q) { return p.median_m > q.median_m; });
  nlohmann::json w = nlohmann::json::array();
  for (size_t i = 0; i < k; ++i) {
    w.push_back({{"stamp_a_s", m.stamp_s[worst[i].a]},
                 {"stamp_b_s", m.stamp_s[worst[i].b]},
                 {"median_m", worst[i].median_m},
                 {"points", worst[i].points},
                 {"loop", worst[i].loop}});
  }
  const auto disagreeing = std::count_if(c.pairs.begin(), c.pairs.end(), [](const nav::PairConsistency& p) {
    return p.median_m > kDisagreeingPairM;
  });
  return {{"pairs", c.pairs.size()},
          {"pairs_left_out", c.pairs_left_out},
          {"disagreeing_pairs", disagreeing},
          {"loop_pairs", c.loop_pairs},
          {"mean_median_m", c.mean_median_m},
          {"loop_mean_median_m", c.loop_mean_median_m},
          {"worst", w}};
}

Result<SlamRun> RunSlam(const SlamArgs& a) {
  if (a.backend != "ekf" && a.backend != "graph" && a.backend != "scan") {
    return InvalidArgument("--backend must be ekf, graph or scan, got '" + a.backend + "'");
  }
  // Read before the run, so that a bad file fails at once, not after the EKF.
  nav::PoseGraphOptions go;
  if (!a.graph_options.empty()) {
    if (a.backend == "ekf") return InvalidArgument("--graph-options: the ekf back end runs no pose graph");
    OM_ASSIGN_OR_RETURN(go, config::LoadYamlFile<nav::PoseGraphOptions>(a.graph_options));
  }
  // Recorded runs (CARMEN logs above all) have odometry that can be stale or
  // jump: the scan-matched step is the prediction (docs/slam.md).
  nav::EkfSlamOptions o = nav::LaserLogSlamOptions(/*for_pose_graph=*/a.backend != "ekf");
  if (!(a.max_range_m > o.prep.min_range_m) || !std::isfinite(a.max_range_m)) {
    return InvalidArgument(fmt::format("--max-range must be a finite range in m above the scans' minimum ({} m), "
                                       "got {}", o.prep.min_range_m, a.max_range_m));
  }
  o.prep.max_range_m = a.max_range_m;
  o.lasers.clear();
  for (size_t from = 0;;) {
    const size_t comma = a.lasers.find(',', from);
    o.lasers.push_back(a.lasers.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
    if (comma == std::string::npos) break;
    from = comma + 1;
  }
  const bool distinct = o.lasers.size() == 1 || (o.lasers.size() == 2 && o.lasers[0] != o.lasers[1]);
  if (!distinct || std::count(o.lasers.begin(), o.lasers.end(), "") > 0) {
    return InvalidArgument("--lasers: expected one or two different sensor ids, comma-separated "
                           "(laser_front,laser_rear), got '" + a.lasers + "'");
  }
  OM_ASSIGN_OR_RETURN(nav::EkfSlam slam, nav::EkfSlam::Create(o));
  SlamRun run;
  run.slam = std::make_unique<nav::EkfSlam>(std::move(slam));
  OM_ASSIGN_OR_RETURN(std::unique_ptr<Robot> robot, OpenRecordedRun(a.log));
  const auto t0 = std::chrono::steady_clock::now();
  OM_RETURN_IF_ERROR(ReplayAll(*robot, *run.slam));
  run.slam->EndOfInput();
  const double ekf_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (run.slam->nodes().empty()) return InvalidArgument(a.log + ": no usable laser scans");
  const auto& nodes = run.slam->nodes();
  const bool odometry_moves = std::any_of(nodes.begin(), nodes.end(), [&](const nav::ScanNode& n) {
    const Pose2& o = nodes.front().X_OB;
    return TranslationDistance(n.X_OB, o) > 1e-6 || RotationDistance(n.X_OB, o) > 1e-6;
  });
  if (!odometry_moves) {
    spdlog::info("{}: the odometry never moves (none in the log, or all zero): the steps come from the scans alone",
                 a.log);
  }
  run.poses = run.slam->MapTrajectory();
  run.loops = EkfLoopClosures(*run.slam, run.poses);
  const nav::EkfSlamStats& st = run.slam->stats();
  // A turn scale off by more than 5 % says the wheel separation the odometry
  // is read with is not the robot's (nav/slam/turn_scale.h).
  if (st.turn_scale_chunks > 0 && std::abs(st.turn_scale - 1) > 0.05) {
    spdlog::info("the odometry turns {:.1f} % too {} (turn scale {:.3f} from {} turns of 0.5 rad measured by the "
                 "scans): check the wheel separation it is read with",
                 100 * std::abs(1 / st.turn_scale - 1), st.turn_scale < 1 ? "far" : "little", st.turn_scale,
                 st.turn_scale_chunks);
  }
  run.info = {{"backend", a.backend},
              {"scans", st.scans},
              {"scans_ignored", st.scans_ignored},
              {"scans_alone", st.scans_alone},
              {"odometry", st.odometry},
              {"reference_scans", run.slam->landmarks()},
              {"matches_tried", st.matches_tried},
              {"matches_ok", st.matches_ok},
              {"matches_gated", st.matches_gated},
              {"matches_checked", st.matches_checked},
              {"matches_ambiguous", st.matches_ambiguous},
              {"matches_seen_through", st.matches_seen_through},
              {"grid_searches", st.grid_searches},
              {"step_fallbacks", st.step_fallbacks},
              {"step_bridges", st.step_bridges},
              {"step_sparse", st.step_sparse},
              {"place_closures", st.place_closures},
              {"odometry_turn_scale", st.turn_scale},
              {"odometry_turn_scale_chunks", st.turn_scale_chunks},
              {"match_failures", st.match_failures},
              {"ekf_seconds", ekf_s}};
  if (!a.graph_options.empty()) run.info["graph_options"] = a.graph_options;
  if (a.backend != "ekf") {
    // "scan": the scan-matched steps chained (no observations, no loops): the
    // scan-matching-only baseline of the relations benchmark.
    if (a.backend == "scan") {
      go.observation_edges = false;
      go.max_candidates = 0;
      go.place_search = false;
    }
    spdlog::info("EKF done in {:.1f} s ({} scans, {} reference scans); pose graph (steps, loop search) ...",
                 ekf_s, run.slam->nodes().size(), run.slam->landmarks());
    const auto t1 = std::chrono::steady_clock::now();
    OM_ASSIGN_OR_RETURN(nav::PoseGraphResult g,
                        nav::OptimizePoseGraph(*run.slam, go, [](const std::string& line) {
                          spdlog::info("pose graph: {}", line);
                        }));
    spdlog::info("pose graph done in {:.1f} s: {} loop edges kept, {} rounds",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), g.loop_edges,
                 g.rounds);
    if (g.odometry_edge_factor < 1) {
      spdlog::info("the odometry held the steps at {:.3f} of its edges' nominal sigma (its measured spread about "
                   "the scan-matched steps)",
                   g.odometry_edge_factor);
    }
    run.poses = g.poses;
    run.loops = g.loop_pairs;
    run.info["graph"] = {
        {"odometry_edges", g.odometry_edges}, {"observation_edges", g.observation_edges},
        {"step_edges", g.step_edges}, {"bridged_steps", g.bridged_steps}, {"sparse_steps", g.sparse_steps},
        {"odometry_translation_edges", g.odometry_translation_edges},
        {"odometry_edge_factor", g.odometry_edge_factor}, {"loop_edges", g.loop_edges},
        {"loop_edges_removed", g.loop_edges_removed}, {"loop_observations_left_out", g.loop_observations_left_out},
        {"graph_runs", g.graph_runs}, {"graph_run_kept", g.graph_run_kept}, {"node_gap", g.node_gap},
        {"observation_edges_removed", g.observation_edges_removed}, {"rounds", g.rounds},
        {"loop_candidates", g.loop_candidates}, {"grid_matches", g.grid_matches},
        {"matches_seen_through", g.matches_seen_through}, {"final_cost", g.final_cost},
        {"place_matches", g.place_matches}, {"place_conflicts", g.place_conflicts},
        {"place_loops", g.place_loops}, {"scans_merged", g.scans_merged},
        {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count()}};
  }
  const auto t2 = std::chrono::steady_clock::now();
  const nav::PlacedScans map = nav::ReferenceScansAt(*run.slam, run.poses);
  OM_ASSIGN_OR_RETURN(const std::vector<nav::OverlappingPair> pairs, nav::OverlappingScanPairs(map.scans, map.X_MB));
  OM_ASSIGN_OR_RETURN(nav::MapConsistency consistency, nav::EvaluateMapConsistency(map.scans, map.X_MB, pairs));
  for (const nav::PairConsistency& p : consistency.pairs) {
    if (p.median_m > kDisagreeingPairM) {
      run.disagreeing.emplace_back(run.slam->references()[p.a].node, run.slam->references()[p.b].node);
    }
  }
  spdlog::info("map consistency: {:.4f} m (mean of the pairs' median point-to-line distances) over {} "
               "reference-scan pairs ({:.4f} m over {} loop pairs), {} disagreeing by more than {} m",
               consistency.mean_median_m, consistency.pairs.size(), consistency.loop_mean_median_m,
               consistency.loop_pairs, run.disagreeing.size(), kDisagreeingPairM);
  run.info["map_consistency"] = ConsistencyJson(consistency, map);
  run.info["map_consistency"]["seconds"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t2).count();
  return run;
}

// A top-down picture in metres: the bounds of `extent` (at least 0.02 m per
// pixel, at most about 3000 px across), and a strip below it with a scale bar
// (1, 2 or 5 times a power of ten metres, at most a quarter of the map's
// width) and `legend` after the bar's length.
struct Canvas {
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;  // m, bounds
  double res = 0.02;                                     // m per pixel
  int map_h = 0;                                         // px above the strip
  cv::Mat img;
  cv::Point Px(double x, double y) const {
    return cv::Point(static_cast<int>((x - x0) / res) + 10, static_cast<int>((y1 - y) / res) + 10);
  }
  void Dot(const Point2& p, const cv::Vec3b& colour) {
    const cv::Point q = Px(p.x, p.y);
    if (q.x >= 0 && q.y >= 0 && q.x < img.cols && q.y < map_h) img.at<cv::Vec3b>(q) = colour;
  }
  void Path(const std::vector<nav::TimedPose>& poses, const cv::Scalar& colour) {
    for (size_t i = 1; i < poses.size(); ++i) {
      if (!poses[i - 1].pose.IsFinite() || !poses[i].pose.IsFinite()) continue;
      cv::line(img, Px(poses[i - 1].pose.x, poses[i - 1].pose.y), Px(poses[i].pose.x, poses[i].pose.y), colour, 1,
               cv::LINE_AA);
    }
  }
};

Canvas MakeCanvas(const std::vector<Point2>& extent, const std::string& legend) {
  Canvas c;
  for (const Point2& p : extent) {
    c.x0 = std::min(c.x0, p.x);
    c.y0 = std::min(c.y0, p.y);
    c.x1 = std::max(c.x1, p.x);
    c.y1 = std::max(c.y1, p.y);
  }
  c.res = std::max(0.02, std::max(c.x1 - c.x0, c.y1 - c.y0) / 3000);
  const int map_w = static_cast<int>((c.x1 - c.x0) / c.res) + 21;
  c.map_h = static_cast<int>((c.y1 - c.y0) / c.res) + 21;
  double bar_m = 0.1;
  for (const double m : {0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0}) {
    if (m / c.res <= 0.25 * map_w) bar_m = m;
  }
  const int bar_px = static_cast<int>(bar_m / c.res);
  char bar_text[32];
  std::snprintf(bar_text, sizeof(bar_text), "%g m | ", bar_m);
  const std::string text = bar_text + legend;
  const double font = std::clamp(map_w / 1500.0, 0.4, 1.2);  // legible on large maps too
  const int strip = static_cast<int>(30 * font) + 8;         // px below the map
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, 1, &baseline);
  const int w = std::max(map_w, 10 + bar_px + 8 + size.width + 10), h = c.map_h + strip;
  c.img = cv::Mat(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int y_bar = h - strip / 2;
  cv::line(c.img, cv::Point(10, y_bar), cv::Point(10 + bar_px, y_bar), cv::Scalar(0, 0, 0), 2);
  cv::putText(c.img, text, cv::Point(10 + bar_px + 8, y_bar + size.height / 2), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return c;
}

Result<std::vector<uint8_t>> EncodePng(const cv::Mat& img) {
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", img, png)) return Internal("cannot encode the PNG");
  return png;
}

// Map picture: every reference scan's points at the trajectory's pose of the
// scan it was taken at, the trajectory in red, the loop closures the back end
// kept in green (EKF: EkfLoopClosures; graph: its loop edges), the pairs of
// reference scans that disagree (kDisagreeingPairM) in orange between their
// poses, a scale bar and a legend.
Result<std::vector<uint8_t>> DrawMap(const SlamRun& run) {
  std::vector<Point2> pts;
  for (const nav::ReferenceScan& r : run.slam->references()) {
    if (r.node < 0 || r.node >= static_cast<int>(run.poses.size())) continue;
    const Pose2 X_MS = run.poses[r.node].pose * r.scan.X_BS;
    for (const Point2& p : r.scan.Points()) pts.push_back(X_MS * p);
  }
  std::vector<Point2> extent = pts;
  for (const auto& p : run.poses) extent.push_back({p.pose.x, p.pose.y});
  const int nodes = static_cast<int>(run.poses.size());
  Canvas c = MakeCanvas(extent, "red: trajectory (" + std::to_string(nodes) + " scans) | green: " +
                                    std::to_string(run.loops.size()) + " loop closures (" +
                                    run.info.value("backend", "") + ") | orange: " +
                                    std::to_string(run.disagreeing.size()) + " scan pairs disagreeing by > 0.1 m");
  for (const auto& p : pts) c.Dot(p, cv::Vec3b(0, 0, 0));
  for (const auto& [a, b] : run.disagreeing) {
    if (a < 0 || b < 0 || a >= nodes || b >= nodes) continue;
    cv::line(c.img, c.Px(run.poses[a].pose.x, run.poses[a].pose.y), c.Px(run.poses[b].pose.x, run.poses[b].pose.y),
             cv::Scalar(0, 140, 255), 2, cv::LINE_AA);
  }
  for (const auto& [a, b] : run.loops) {
    if (a < 0 || b < 0 || a >= nodes || b >= nodes) continue;
    const cv::Point pb = c.Px(run.poses[b].pose.x, run.poses[b].pose.y);
    cv::line(c.img, c.Px(run.poses[a].pose.x, run.poses[a].pose.y), pb, cv::Scalar(40, 170, 40), 1, cv::LINE_AA);
    cv::circle(c.img, pb, 2, cv::Scalar(40, 170, 40), cv::FILLED, cv::LINE_AA);
  }
  c.Path(run.poses, cv::Scalar(40, 40, 220));  // on top of the loops
  return EncodePng(c.img);
}

// Alignment picture: the reference trajectory in black, the estimate moved
// into the reference's frame (X_RM) in red, a scale bar and the error.
Result<std::vector<uint8_t>> DrawAlignment(const std::vector<nav::TimedPose>& estimate,
                                           const std::vector<nav::TimedPose>& reference,
                                           const nav::AbsoluteTrajectoryError& e, const std::string& backend) {
  std::vector<nav::TimedPose> aligned;
  std::vector<Point2> extent;
  for (const nav::TimedPose& p : estimate) {
    aligned.push_back({p.stamp_s, e.X_RM * p.pose});
    if (p.pose.IsFinite()) extent.push_back({aligned.back().pose.x, aligned.back().pose.y});
  }
  for (const nav::TimedPose& p : reference) {
    if (p.pose.IsFinite()) extent.push_back({p.pose.x, p.pose.y});
  }
  char err[96];
  std::snprintf(err, sizeof(err), "%.3f m rms, %.3f m max", e.rmse_m, e.max_m);
  Canvas c = MakeCanvas(extent, "black: reference (" + std::to_string(reference.size()) + " poses) | red: " +
                                    backend + " (" + std::to_string(aligned.size()) + "), aligned: " + err);
  c.Path(reference, cv::Scalar(0, 0, 0));
  c.Path(aligned, cv::Scalar(40, 40, 220));
  return EncodePng(c.img);
}

Status RunSlamCommand(const SlamArgs& a) {
  OM_ASSIGN_OR_RETURN(SlamRun run, RunSlam(a));
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) return IoError("cannot create '" + a.out + "': " + ec.message());
  const std::string dir = a.out + "/";
  OM_RETURN_IF_ERROR(WriteFileAtomically(dir + "trajectory.txt", nav::FormatTrajectory(run.poses)));
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> png, DrawMap(run));
  OM_RETURN_IF_ERROR(WriteFileAtomically(dir + "map.png", png));
  nlohmann::json j = run.info;
  j["version"] = kSlamResultVersion;
  j["log"] = a.log;
  const Pose2 last = run.poses.back().pose;
  j["final_pose"] = {last.x, last.y, last.theta};
  j["trajectory"] = "trajectory.txt";
  j["map"] = "map.png";
  OM_RETURN_IF_ERROR(WriteFileAtomically(dir + "result.json", j.dump(2) + "\n"));
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

// What both eval commands print: their figures, with the log, back end and
// the run's counters.
Status PrintEvaluation(const SlamArgs& a, const SlamRun& run, nlohmann::json j) {
  j["version"] = kSlamResultVersion;
  j["log"] = a.log;
  j["backend"] = a.backend;
  j["run"] = run.info;
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

Status RunRelations(const SlamArgs& a) {
  OM_ASSIGN_OR_RETURN(std::vector<nav::Relation> rel, nav::ReadRelations(a.relations));
  OM_ASSIGN_OR_RETURN(SlamRun run, RunSlam(a));
  OM_ASSIGN_OR_RETURN(nav::RelationsError e, nav::EvaluateRelations(run.poses, rel));
  return PrintEvaluation(a, run,
                         {{"relations_file", a.relations},
                          {"relations", e.relations},
                          {"skipped", e.skipped},
                          {"ambiguous", e.ambiguous},
                          {"translational_error_mean", e.translational_error_mean},
                          {"translational_error_std", e.translational_error_std},
                          {"rotational_error_mean_deg", e.rotational_error_mean_deg},
                          {"rotational_error_std_deg", e.rotational_error_std_deg},
                          {"translational_error_max", e.translational_error_max},
                          {"translational_error_sq_mean", e.translational_error_sq_mean}});
}

Status RunTrajectoryError(const SlamArgs& a) {
  OM_ASSIGN_OR_RETURN(std::vector<nav::TimedPose> reference, ReadReferenceTrajectory(a.reference));
  OM_ASSIGN_OR_RETURN(SlamRun run, RunSlam(a));
  OM_ASSIGN_OR_RETURN(nav::AbsoluteTrajectoryError e, nav::EvaluateAbsoluteTrajectory(run.poses, reference));
  // The estimate and the reference on the pairs the reference's poses
  // overlap in: which of the two the scans agree with better (a corrected
  // log's poses are a SLAM result too).
  OM_ASSIGN_OR_RETURN(const nav::ReferenceConsistency c, nav::CompareWithReference(*run.slam, run.poses, reference));
  spdlog::info("against the reference: {:.3f} m rms; the scans agree to {:.4f} m at the estimate's poses and "
               "{:.4f} m at the reference's, on the reference's {} pairs",
               e.rmse_m, c.at_estimate.mean_median_m, c.at_reference.mean_median_m, c.pairs);
  if (!a.picture.empty()) {
    OM_ASSIGN_OR_RETURN(std::vector<uint8_t> png, DrawAlignment(run.poses, reference, e, a.backend));
    OM_RETURN_IF_ERROR(WriteFileAtomically(a.picture, png));
  }
  return PrintEvaluation(a, run,
                         {{"reference", a.reference},
                          {"poses", e.poses},
                          {"skipped", e.skipped},
                          {"ate_rmse_m", e.rmse_m},
                          {"ate_mean_m", e.mean_m},
                          {"ate_max_m", e.max_m},
                          {"rotation_rmse_deg", e.rotation_rmse_deg},
                          {"alignment_X_RM", {e.X_RM.x, e.X_RM.y, e.X_RM.theta}},
                          {"map_consistency_on_reference_pairs",
                           {{"estimate", ConsistencyJson(c.at_estimate, c.estimate)},
                            {"reference", ConsistencyJson(c.at_reference, c.reference)}}}});
}

// The options every SLAM command takes: the log, the back end, the range gate
// and --json.
void AddRunOptions(CLI::App* cmd, SlamArgs& a, const std::string& json_help) {
  cmd->add_option("--log", a.log, "omnimerge or CARMEN log")->required();
  cmd->add_option("--backend", a.backend, "ekf | graph | scan")->capture_default_str();
  cmd->add_option("--max-range", a.max_range_m, "m, range gate")->capture_default_str();
  cmd->add_option("--lasers", a.lasers,
                  "sensor ids, comma-separated: two are combined where both are in the log (the pair in the "
                  "first one's frame), one is used alone")
      ->capture_default_str();
  cmd->add_option("--graph-options", a.graph_options,
                  "YAML file of pose-graph options (PoseGraphOptions in nav/slam/pose_graph.h; keys left out keep "
                  "their defaults)");
  cmd->add_flag("--json", a.json, json_help);
}

void Add(CommandContext& ctx) {
  auto a = std::make_shared<SlamArgs>();
  CLI::App* cmd = ctx.root.add_subcommand("slam", "EKF SLAM over reference scans (PSM) on a recorded run");
  AddRunOptions(cmd, *a, "pretty-print the result");
  cmd->add_option("--out", a->out, "output folder")->required();
  ctx.OnRun(cmd, [a] { return RunSlamCommand(*a); });

  auto b = std::make_shared<SlamArgs>();
  CLI::App* rel = ctx.Group("eval", "Evaluate against reference data")
                      ->add_subcommand("relations", "Kümmerle et al. 2009 relations metric of SLAM on a log");
  AddRunOptions(rel, *b, "pretty-print the JSON");
  rel->add_option("--relations", b->relations, "relations file (t1 t2 dx dy dz roll pitch yaw)")
      ->required();
  ctx.OnRun(rel, [b] { return RunRelations(*b); });

  auto c = std::make_shared<SlamArgs>();
  CLI::App* ate = ctx.Group("eval", "Evaluate against reference data")
                      ->add_subcommand("trajectory", "Absolute trajectory error of SLAM on a log against a reference");
  AddRunOptions(ate, *c, "pretty-print the JSON");
  ate->add_option("--reference", c->reference,
                  "reference trajectory: an omnimerge trajectory file, or a CARMEN log whose laser lines hold "
                  "the reference poses (a corrected log)")
      ->required();
  ate->add_option("--picture", c->picture, "write a PNG: the reference and the aligned estimate");
  ctx.OnRun(ate, [c] { return RunTrajectoryError(*c); });
}

OMNIMERGE_COMMAND(slam, Add);

}  // namespace
}  // namespace omnimerge::app
