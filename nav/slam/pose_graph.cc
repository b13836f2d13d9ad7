#include "nav/slam/pose_graph.h"

#include "nav/slam/parallel_for.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <future>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>
#include <string>
#include <system_error>
#include <tuple>

namespace omnimerge::nav {
namespace {

// rad^2: the variance of a quantity an edge says nothing about (the rotation
// of an odometry-translation edge).
constexpr double kNoInformationVar = 1e6;
constexpr int kMinOdometryFactorSteps = 20;  // well-measured steps needed to scale the odometry edges
constexpr double kOdometryFactorScaledBelow = 0.25;  // the spread's factor is used as it is below this

// A loop or place match whose scans see through each other (more than
// loop_max_seen_through of their points) is no match: nav/scan/polar_scan.h.
// `refused` counts the matches that do not.
bool FreeSpaceAgrees(const PolarScan& ref, const PolarScan& cur, const ScanStep& m, const PoseGraphOptions& o,
                     std::atomic<int>* refused) {
  const bool agrees = SeenThroughFraction(ref, cur, m.X_PC, o.steps.free_space_margin_m,
                                          o.steps.free_space_margin_rel) <= o.loop_max_seen_through;
  if (!agrees) ++*refused;
  return agrees;
}

template <typename T>
T WrapAngle(const T& a) {
  const T two_pi(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

// Residual sqrt_info * (X_a^-1 X_b - z), poses as (x, y, theta).
struct RelativePoseError {
  RelativePoseError(const Pose2& z, const Eigen::Matrix3d& sqrt_info) : z_(z), L_(sqrt_info) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T e[3] = {c * dx + s * dy - T(z_.x), -s * dx + c * dy - T(z_.y),
                    WrapAngle(b[2] - a[2] - T(z_.theta))};
    for (int i = 0; i < 3; ++i) {
      r[i] = T(L_(i, 0)) * e[0] + T(L_(i, 1)) * e[1] + T(L_(i, 2)) * e[2];
    }
    return true;
  }
  Pose2 z_;
  Eigen::Matrix3d L_;
};

bool SqrtInfo(const Eigen::Matrix3d& cov, Eigen::Matrix3d* L) {
  if (!cov.allFinite()) return false;
  Eigen::LLT<Eigen::Matrix3d> llt((0.5 * (cov + cov.transpose())).inverse());
  if (llt.info() != Eigen::Success) return false;
  *L = llt.matrixU();
  return L->allFinite();
}

// Place search (pose_graph.h): supported PSM-validated signature matches.
template <typename PoseOf>
std::vector<PoseGraphInput::Edge> PlaceLoops(const PoseGraphInput& in, const std::vector<double>& path,
                                             const PoseOf& pose, const ScanStepMatcher& matcher,
                                             const PoseGraphOptions& o, PoseGraphResult* res) {
  const int n = static_cast<int>(in.initial.size());
  std::vector<int> kf;
  std::vector<ScanSignature> sig;
  for (int i = 0; i < n; ++i) {
    if (!in.scans[i] || (!kf.empty() && path[i] - path[kf.back()] < o.place_spacing_m)) continue;
    kf.push_back(i);
    sig.push_back(MakeScanSignature(*in.scans[i], o.place.signature));
  }
  struct Match {
    int j, i;
    Pose2 X_ji;
    Eigen::Matrix3d cov;
    double correction = 0;  // how far it moves node i, over the radius the place search allows
  };
  // Does PSM, started where loop X_ji (node i in node j's frame) puts node
  // i + d in node j + d's frame, land there? Both passes usually run the same way.
  const auto agrees_at = [&](int j, int i, const Pose2& X_ji, int d) {
    const int i2 = i + d, j2 = j + d;
    if (i2 < 0 || i2 >= n || j2 < 0 || j2 >= n || !in.scans[i2] || !in.scans[j2]) return false;
    const Pose2 predicted = pose(j2).Between(pose(j)) * X_ji * pose(i).Between(pose(i2));
    if (TranslationDistance(predicted, Pose2::Identity()) > 2.0) return false;
    const std::optional<ScanStep> m = matcher.MatchFrom(*in.scans[j2], *in.scans[i2], predicted);
    return m && m->overlap >= o.grid_min_overlap && PlacesAgree(m->X_PC, predicted, 0, o.place);
  };
  // Each keyframe's matches on their own (in parallel), then in keyframe order.
  std::vector<std::vector<Match>> per_keyframe(kf.size());
  std::atomic<int> refused = 0;
  const PlaceSearchOptions& po = o.place;
  ParallelFor(static_cast<int>(kf.size()), o.threads, [&](int q) {
    const int i = kf[q];
    std::vector<std::tuple<double, int, double>> cand;  // (signature distance, node, heading)
    for (int c = 0; c < q; ++c) {
      const int j = kf[c];
      if (i - j < o.min_node_gap || path[i] - path[j] < po.min_path_m) continue;
      const SignatureMatch m = CompareSignatures(sig[c], sig[q], po.signature);
      cand.emplace_back(m.distance_m, j, m.theta_rad);
    }
    for (const auto& [distance, candidate, theta] : BestPlaceCandidates(std::move(cand), po)) {
      const int j = candidate;  // a variable, not a binding: lambdas below capture it (clang 14)
      std::optional<ScanPlaceMatch> pm =
          MatchPlace(matcher, *in.scans[j], *in.scans[i], theta, o.grid_step_m, o.grid_min_overlap, po);
      if (!pm) continue;
      // Poses whose scans contradict each other's free space are no match.
      std::vector<ScanStep>& rivals = pm->rivals;
      std::erase_if(rivals,
                    [&](const ScanStep& r) { return !FreeSpaceAgrees(*in.scans[j], *in.scans[i], r, o, &refused); });
      std::optional<ScanStep> m = std::move(pm->match);
      if (!FreeSpaceAgrees(*in.scans[j], *in.scans[i], *m, o, &refused)) {
        if (rivals.empty()) continue;
        m = std::move(rivals.front());
        rivals.erase(rivals.begin());
      }
      // An alias for one scan pair may not be one for its neighbours: the
      // match (or a rival) that the neighbours confirm clearly best is kept.
      bool ambiguous = !rivals.empty();
      if (ambiguous && o.place_disambiguation_nodes > 0) {
        const auto score = [&](const Pose2& X_ji) {
          int hits = 0;
          for (int d = 1; d <= o.place_disambiguation_nodes; ++d) {
            hits += agrees_at(j, i, X_ji, -d) + agrees_at(j, i, X_ji, d);
          }
          return hits;
        };
        rivals.push_back(std::move(*m));
        std::vector<int> hits;
        for (const ScanStep& r : rivals) hits.push_back(score(r.X_PC));
        const size_t best = std::max_element(hits.begin(), hits.end()) - hits.begin();
        int second = 0;
        for (size_t r = 0; r < hits.size(); ++r) {
          if (r != best && TranslationDistance(rivals[r].X_PC, rivals[best].X_PC) > 0.5 * po.ambiguity_m) {
            second = std::max(second, hits[r]);
          }
        }
        m = std::move(rivals[best]);
        ambiguous = hits[best] < o.place_disambiguation_min_hits || hits[best] < second + o.place_disambiguation_margin;
      }
      if (ambiguous) continue;
      const Pose2 implied = pose(j) * m->X_PC;  // node i where the match puts it
      if (!WithinPlaceCorrection(implied, pose(i), path[i] - path[j], o.loop_radius_m, po)) continue;
      const double allowed = PlaceCorrectionRadius(path[i] - path[j], o.loop_radius_m, po);
      per_keyframe[q].push_back({j, i, m->X_PC, m->covariance, TranslationDistance(implied, pose(i)) / allowed});
    }
  });
  std::vector<Match> all;
  for (const std::vector<Match>& f : per_keyframe) all.insert(all.end(), f.begin(), f.end());
  res->place_matches += static_cast<int>(all.size());
  // Node B.i in A.i's frame, by the chain and by the two loops (and the chain
  // between their older nodes).
  const auto chain_and_loops = [&](const Match& A, const Match& B) {
    return std::pair(pose(A.i).Between(pose(B.i)), A.X_ji.Inverse() * pose(A.j).Between(pose(B.j)) * B.X_ji);
  };
  // Conflicts (pose_graph.h): the most plausible match first (the smallest
  // correction for the radius allowed), each left out that conflicts with
  // one kept; those kept stay in keyframe order.
  std::vector<int> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return all[a].correction < all[b].correction; });
  std::vector<bool> kept(all.size(), o.place_conflict_m <= 0);
  for (size_t k = 0; k < order.size() && o.place_conflict_m > 0; ++k) {
    const Match& B = all[order[k]];
    bool conflicts = false;
    for (size_t h = 0; h < k && !conflicts; ++h) {
      const Match& A = all[order[h]];
      const double di = std::abs(path[A.i] - path[B.i]), dj = std::abs(path[A.j] - path[B.j]);
      if (!kept[order[h]] || std::min(di, dj) > o.place_support_path_m) continue;  // both chains long: unknown
      const auto [chain, loops] = chain_and_loops(A, B);
      conflicts = TranslationDistance(chain, loops) > o.place_conflict_m + o.place_conflict_fraction * std::max(di, dj);
    }
    kept[order[k]] = !conflicts;
    res->place_conflicts += conflicts ? 1 : 0;
  }
  std::vector<Match> found;
  for (size_t k = 0; k < all.size(); ++k) {
    if (kept[k]) found.push_back(all[k]);
  }
  res->matches_seen_through += refused;
  // Support: two matches from different keyframes close along the path whose
  // loops agree with the local chains between them; failing that, a node a
  // few steps from i matched by PSM from where this match predicts it, near
  // the node as far from j (both passes usually run the same way).
  const auto predicted_support = [&](const Match& A) {
    return o.place_support_nodes > 0 && (agrees_at(A.j, A.i, A.X_ji, -o.place_support_nodes) ||
                                         agrees_at(A.j, A.i, A.X_ji, o.place_support_nodes));
  };
  std::vector<PoseGraphInput::Edge> edges;
  for (size_t a = 0; a < found.size(); ++a) {
    bool supported = false;
    for (size_t b = 0; b < found.size() && !supported; ++b) {
      const Match &A = found[a], &B = found[b];
      if (A.i == B.i || std::abs(path[A.i] - path[B.i]) > o.place_support_path_m ||
          std::abs(path[A.j] - path[B.j]) > o.place_support_path_m + 2 * o.place_spacing_m) {
        continue;
      }
      const auto [chain, loops] = chain_and_loops(A, B);
      const double span = std::abs(path[A.i] - path[B.i]) + std::abs(path[A.j] - path[B.j]);
      supported = PlacesAgree(chain, loops, 0.02 * span, o.place);
    }
    if (supported || predicted_support(found[a])) {
      const Match& A = found[a];
      edges.push_back({A.j, A.i, A.X_ji, o.loop_covariance_scale * A.cov, true, false});
    }
  }
  res->place_loops = static_cast<int>(edges.size());
  return edges;
}

}  // namespace

Status PoseGraphOptions::Validate() const {
  OM_RETURN_IF_ERROR(steps.Validate());
  if (!(loop_radius_m > 0) || !(loop_radius_per_m >= 0) || !(max_loop_radius_m >= loop_radius_m)) {
    return InvalidArgument("pose graph: need loop_radius > 0, loop_radius_per_m >= 0, "
                           "max_loop_radius >= loop_radius");
  }
  if (loop_stride < 1 || !(grid_spacing_m >= 0) || grid_every < 1 || !(grid_step_m >= 0) ||
      !(grid_min_overlap >= 0 && grid_min_overlap <= 1) || min_node_gap < 1 || max_candidates < 0 ||
      rounds < 1 || max_iterations < 1 || threads < 0) {
    return InvalidArgument("pose graph: strides, gaps, rounds and iterations must be positive, threads >= 0");
  }
  if (!(min_gap_path_m >= 0)) return InvalidArgument("pose graph: min_gap_path must be >= 0 m");
  if (!(still_merge_m >= 0) || !(still_merge_rad >= 0) || !std::isfinite(still_merge_m + still_merge_rad)) {
    return InvalidArgument("pose graph: still_merge and still_merge_rotation must be finite and >= 0");
  }
  OM_RETURN_IF_ERROR(place.Validate());
  if (!(place_spacing_m > 0) || !(place_support_path_m > 0)) {
    return InvalidArgument("pose graph: place-search spacing and support path must be > 0");
  }
  if (!(place_conflict_m >= 0) || !(place_conflict_fraction >= 0) ||
      !std::isfinite(place_conflict_m + place_conflict_fraction)) {
    return InvalidArgument("pose graph: place_conflict and place_conflict_fraction must be finite and >= 0");
  }
  if (!(loop_max_seen_through > 0 && loop_max_seen_through <= 1)) {
    return InvalidArgument("pose graph: loop_max_seen_through must be in (0, 1]");
  }
  if (place_disambiguation_nodes < 0 || place_disambiguation_min_hits < 1 || place_disambiguation_margin < 1) {
    return InvalidArgument("pose graph: place disambiguation needs nodes >= 0, min hits >= 1, margin >= 1");
  }
  if (!(loop_covariance_scale > 0) || !(loop_cauchy_sigma > 0) || !(loop_outlier_chi2 > 0) ||
      !(huber_sigma >= 0) ||
      !(odometry_floor_var > 0)) {
    return InvalidArgument("pose graph: covariance scale, loss scales and floor must be > 0");
  }
  if (!(odometry_edge_sigma_m >= 0) || !(odometry_edge_sigma_per_m >= 0)) {
    return InvalidArgument("pose graph: odometry edge sigmas must be >= 0");
  }
  if (!(odometry_edge_min_factor > 0 && odometry_edge_min_factor <= 1) || !(odometry_edge_huber_sigma >= 0)) {
    return InvalidArgument("pose graph: need odometry_edge_min_factor in (0, 1] and odometry_edge_huber_sigma >= 0");
  }
  return Status::Ok();
}

namespace {

// Nodes in range and distinct, a finite measurement, a positive-definite
// covariance (its upper Cholesky factor of the inverse in *L).
bool ValidEdge(const PoseGraphInput::Edge& e, int n, Eigen::Matrix3d* L = nullptr) {
  Eigen::Matrix3d l;
  return e.a != e.b && e.a >= 0 && e.b >= 0 && e.a < n && e.b < n && e.X_ab.IsFinite() &&
         SqrtInfo(e.covariance, L ? L : &l);
}

// An observation edge between nodes at least min_node_gap apart: a loop the
// EKF closed.
bool LoopObservation(const PoseGraphInput::Edge& e, const PoseGraphOptions& o) {
  return e.observation && e.robust && std::abs(e.a - e.b) >= o.min_node_gap;
}

// The loss of an edge in the graph: Cauchy on robust edges (loops, robust
// observations), Huber on scaled odometry-translation edges, Huber or none
// (plain least squares) on the others.
std::unique_ptr<ceres::LossFunction> EdgeLoss(const PoseGraphInput::Edge& e, const PoseGraphOptions& o) {
  if (e.robust) return std::make_unique<ceres::CauchyLoss>(o.loop_cauchy_sigma);
  if (e.odometry && o.odometry_edge_huber_sigma > 0) {
    return std::make_unique<ceres::HuberLoss>(o.odometry_edge_huber_sigma);
  }
  if (o.huber_sigma > 0) return std::make_unique<ceres::HuberLoss>(o.huber_sigma);
  return nullptr;
}

struct GraphRun {
  std::string name;                      // which run (pose_graph.h)
  std::vector<std::array<double, 3>> x;  // X_MB per node as (x m, y m, theta rad)
  PoseGraphResult res;
  std::vector<PoseGraphInput::Edge> loops;  // every loop edge added (place search, local rounds)
  int gated_left = 0;                       // loop observations left out
};

// One optimisation of the graph from its initial poses: the place search, the
// local rounds, the outlier passes. With `gate_loop_observations` the EKF's
// loop observations are not edges from the start: each enters at the start of
// a local round once it moves its newer node no further from the graph's
// estimate than that round's loop radius; those that never do are added at
// the end (least squares for one solve, then Cauchy, then the outlier passes
// again), and the run before that is returned too.

Result<std::vector<GraphRun>> RunGraph(const PoseGraphInput& in, const PoseGraphOptions& o,
                                       bool gate_loop_observations, const PoseGraphProgress& progress) {
  const int n = static_cast<int>(in.initial.size());
  GraphRun run;
  run.name = gate_loop_observations ? "gated" : "ungated";
  std::vector<std::array<double, 3>>& x = run.x;
  x.resize(n);
  for (int i = 0; i < n; ++i) x[i] = {in.initial[i].x, in.initial[i].y, in.initial[i].theta};
  // Path length along the initial trajectory, for the loop radius.
  std::vector<double> path(n, 0);
  for (int i = 1; i < n; ++i) path[i] = path[i - 1] + TranslationDistance(in.initial[i - 1], in.initial[i]);
  PoseGraphResult& res = run.res;
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  struct Robust {
    ceres::ResidualBlockId id;
    bool observation;
    int a, b;  // nodes
  };
  std::vector<Robust> loops;  // every robust edge: loops and, optionally, observations
  auto add = [&](const PoseGraphInput::Edge& e, ceres::LossFunctionWrapper* wrapper = nullptr) {
    Eigen::Matrix3d L;
    if (!ValidEdge(e, n, &L)) return false;
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseError, 3, 3, 3>(
        new RelativePoseError(e.X_ab, L));
    ceres::LossFunction* loss = e.robust && wrapper ? wrapper : EdgeLoss(e, o).release();
    const ceres::ResidualBlockId id = problem.AddResidualBlock(cost, loss, x[e.a].data(), x[e.b].data());
    if (e.robust) loops.push_back({id, e.observation, e.a, e.b});
    if (e.robust && !e.observation) run.loops.push_back(e);
    return true;
  };
  std::vector<PoseGraphInput::Edge> gated;  // loop observations not yet in the graph
  for (const auto& e : in.edges) {
    if (gate_loop_observations && LoopObservation(e, o) && ValidEdge(e, n)) {
      gated.push_back(e);
    } else if (!add(e)) {
      return InvalidArgument("pose graph: an input edge is invalid");
    }
  }
  // Every node must be in the problem (a node with no edge is left where it is).
  for (int i = 0; i < n; ++i) {
    if (!problem.HasParameterBlock(x[i].data())) problem.AddParameterBlock(x[i].data(), 3);
  }
  problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = o.supernodal_cholesky ? ceres::SUITE_SPARSE : ceres::EIGEN_SPARSE;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.rounds = 1;
  // One progress line per stage; `solved`: with the solve that ended it.
  const auto report = [&](const std::string& stage, bool solved) {
    if (!progress) return;
    char buf[96] = "";
    if (solved) {
      std::snprintf(buf, sizeof(buf), "; solved: cost %.4g, %d iterations, %.1f s", summary.final_cost,
                    static_cast<int>(summary.iterations.size()), summary.total_time_in_seconds);
    }
    progress(stage + buf);
  };
  report("initial solve: " + std::to_string(n) + " nodes, " + std::to_string(problem.NumResidualBlocks()) + " edges",
         true);
  const ScanStepMatcher matcher(o.steps);
  std::set<std::pair<int, int>> tried;
  auto pose = [&](int i) { return Pose2{x[i][0], x[i][1], x[i][2]}; };
  const auto loop_radius = [&](int i, int j) {
    return std::min(o.max_loop_radius_m, o.loop_radius_m + o.loop_radius_per_m * (path[i] - path[j]));
  };
  // Place edges are plain least squares until the first local round has
  // found the loop edges around them, then Cauchy like the other loops.
  const auto make_robust = [&](std::vector<ceres::LossFunctionWrapper*>& losses) {
    if (losses.empty()) return;
    for (auto* w : losses) w->Reset(new ceres::CauchyLoss(o.loop_cauchy_sigma), ceres::TAKE_OWNERSHIP);
    losses.clear();
    ceres::Solve(so, &problem, &summary);
    ++res.rounds;
  };
  std::vector<ceres::LossFunctionWrapper*> place_losses;
  const auto make_place_edges_robust = [&] { make_robust(place_losses); };
  if (o.place_search && o.place.candidates > 0) {
    const std::vector<PoseGraphInput::Edge> place_loops = PlaceLoops(in, path, pose, matcher, o, &res);
    for (const auto& e : place_loops) {
      auto* w = new ceres::LossFunctionWrapper(nullptr, ceres::TAKE_OWNERSHIP);
      if (add(e, w)) {
        place_losses.push_back(w);
        tried.insert({e.a, e.b});
      } else {
        delete w;
      }
    }
    if (!place_losses.empty()) {
      ceres::Solve(so, &problem, &summary);
      ++res.rounds;
    }
    report("place search: " + std::to_string(res.place_matches) + " matches, " + std::to_string(res.place_conflicts) +
               " left out for conflicts, " + std::to_string(res.place_loops) + " kept as loops",
           !place_losses.empty());
  }
  // The searching nodes that run the start grid: the first, then each first
  // one grid_spacing_m of path past the last (by path, not by node count: the
  // logs here have a scan every 0.1 to 1 m); or every grid_every-th.
  std::vector<char> runs_grid(n, 0);
  for (int i = o.min_node_gap, last = -1; i < n; i += o.loop_stride) {
    if (o.grid_spacing_m <= 0) {
      runs_grid[i] = (i / o.loop_stride) % o.grid_every == 0;
    } else if (in.scans[i] && (last < 0 || path[i] - path[last] >= o.grid_spacing_m)) {
      runs_grid[i] = 1;
      last = i;
    }
  }
  for (int round = 1; round < o.rounds && o.max_candidates > 0; ++round) {
    // Which pairs to match depends only on the poses, so the matches run in
    // parallel and their edges are added in the same order after.
    struct Job {
      int j, i;
      std::optional<ScanStep> m;
      int64_t grid_matches = 0;
    };
    std::vector<Job> jobs;
    std::atomic<int> refused = 0;
    for (int i = o.min_node_gap; i < n; i += o.loop_stride) {
      if (!in.scans[i]) continue;
      const Pose2 pi = pose(i);
      std::vector<std::pair<double, int>> cand;
      for (int j = 0; j + o.min_node_gap <= i; ++j) {
        if (!in.scans[j]) continue;
        const double d = std::hypot(x[j][0] - pi.x, x[j][1] - pi.y);
        if (d <= loop_radius(i, j)) cand.emplace_back(d, j);
      }
      std::sort(cand.begin(), cand.end());
      std::vector<int> picked;
      for (const auto& [dist, j] : cand) {
        if (static_cast<int>(picked.size()) >= o.max_candidates) break;
        // Spread the candidates over different passes (not neighbours of one).
        bool near_picked = false;
        for (int k : picked) near_picked = near_picked || std::abs(k - j) < o.min_node_gap / 2;
        if (near_picked || tried.count({j, i})) continue;
        picked.push_back(j);
        tried.insert({j, i});
        ++res.loop_candidates;
        jobs.push_back({j, i, std::nullopt});
      }
    }
    ParallelFor(static_cast<int>(jobs.size()), o.threads, [&](int k) {
      Job& b = jobs[k];
      const int i = b.i, j = b.j;
      const Pose2 pi = pose(i);
      std::optional<ScanStep>& m = b.m;
      const auto agreeing = [&](std::optional<ScanStep> c) {
        if (c && !FreeSpaceAgrees(*in.scans[j], *in.scans[i], *c, o, &refused)) c.reset();
        return c;
      };
      m = agreeing(matcher.MatchFrom(*in.scans[j], *in.scans[i], pose(j).Between(pi)));
      // A match converges from about a metre; when the radius allows a larger
      // error, start from a grid of positions of node i (in M) around its
      // estimate, and keep the accepted match overlapping most.
      const double r = loop_radius(i, j);
      if (!m && o.grid_step_m > 0 && r > o.grid_step_m && runs_grid[i]) {
        const int g = static_cast<int>(std::floor(r / o.grid_step_m));
        for (int gx = -g; gx <= g; ++gx) {
          for (int gy = -g; gy <= g; ++gy) {
            if ((gx == 0 && gy == 0) || std::hypot(gx, gy) * o.grid_step_m > r) continue;
            const Pose2 moved{pi.x + gx * o.grid_step_m, pi.y + gy * o.grid_step_m, pi.theta};
            ++b.grid_matches;
            std::optional<ScanStep> c = agreeing(matcher.MatchFrom(*in.scans[j], *in.scans[i], pose(j).Between(moved)));
            if (!c || c->overlap < o.grid_min_overlap) continue;
            if (!m || c->overlap > m->overlap + 0.02 ||
                (c->overlap > m->overlap - 0.02 && c->residual_m < m->residual_m)) {
              m = c;
            }
          }
        }
      }
    });
    int added = 0, admitted = 0;
    std::vector<PoseGraphInput::Edge> still_gated;
    for (const PoseGraphInput::Edge& e : gated) {
      const int older = std::min(e.a, e.b), newer = std::max(e.a, e.b);
      const Pose2 implied = older == e.a ? pose(e.a) * e.X_ab : pose(e.b) * e.X_ab.Inverse();
      if (TranslationDistance(implied, pose(newer)) > loop_radius(newer, older)) {
        still_gated.push_back(e);
      } else if (add(e)) {
        ++admitted;
      }
    }
    gated.swap(still_gated);
    added += admitted;
    res.matches_seen_through += refused;
    for (const Job& b : jobs) {
      res.grid_matches += b.grid_matches;
      if (!b.m) continue;
      PoseGraphInput::Edge e{b.j, b.i, b.m->X_PC, o.loop_covariance_scale * b.m->covariance, true};
      if (add(e)) ++added;
    }
    if (added > 0) {
      ceres::Solve(so, &problem, &summary);
      ++res.rounds;
    }
    report("loop round " + std::to_string(round) + ": " + std::to_string(jobs.size()) + " pairs tried, " +
               std::to_string(added - admitted) + " new loop edges" +
               (admitted > 0 ? ", " + std::to_string(admitted) + " EKF loop observations in reach" : ""),
           added > 0);
    make_place_edges_robust();
    if (added == 0) break;
  }
  make_place_edges_robust();  // when there was no local round
  // Robust edges the optimum does not agree with (squared whitened residual
  // over loop_outlier_chi2, without the loss) are wrong matches: removed, and
  // the graph solved again, until none is left.
  const auto remove_outliers = [&] {
    for (int pass = 0; pass < 5 && !loops.empty(); ++pass) {
      std::vector<Robust> keep;
      int removed = 0;
      for (const Robust& l : loops) {
        double r[3];
        problem.EvaluateResidualBlock(l.id, false, nullptr, r, nullptr);
        if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] > o.loop_outlier_chi2) {
          problem.RemoveResidualBlock(l.id);
          ++removed;
          ++(l.observation ? res.observation_edges_removed : res.loop_edges_removed);
        } else {
          keep.push_back(l);
        }
      }
      loops.swap(keep);
      if (removed == 0) break;
      ceres::Solve(so, &problem, &summary);
      ++res.rounds;
      report("outlier pass " + std::to_string(pass + 1) + ": " + std::to_string(removed) + " edges removed", true);
    }
  };
  const auto finish = [&] {
    res.loop_pairs.clear();
    for (const Robust& l : loops) {
      if (!l.observation) res.loop_pairs.emplace_back(std::min(l.a, l.b), std::max(l.a, l.b));
    }
    res.loop_edges = static_cast<int>(res.loop_pairs.size());
    res.final_cost = summary.final_cost;
    run.gated_left = static_cast<int>(gated.size());
  };
  remove_outliers();
  finish();
  std::vector<GraphRun> runs = {run};
  if (!gated.empty() && o.late_loop_observations) {
    report(std::to_string(gated.size()) + " of the EKF's loop observations never came within a loop radius: "
           "added now", false);
    std::vector<ceres::LossFunctionWrapper*> late;
    for (const PoseGraphInput::Edge& e : gated) {
      auto* w = new ceres::LossFunctionWrapper(nullptr, ceres::TAKE_OWNERSHIP);
      if (add(e, w)) {
        late.push_back(w);
      } else {
        delete w;
      }
    }
    gated.clear();
    ceres::Solve(so, &problem, &summary);
    ++res.rounds;
    make_robust(late);
    remove_outliers();
    finish();
    run.name = "gated, late observations";
    runs.push_back(run);
  }
  return runs;
}

// The robust cost (Ceres' convention: half the loss of the squared whitened
// residual) of `edges` at poses x, each with its loss in the graph
// (EdgeLoss). An invalid edge adds nothing.
double Objective(const std::vector<std::array<double, 3>>& x, const std::vector<const PoseGraphInput::Edge*>& edges,
                 const PoseGraphOptions& o) {
  double cost = 0;
  for (const PoseGraphInput::Edge* e : edges) {
    Eigen::Matrix3d L;
    if (!SqrtInfo(e->covariance, &L)) continue;
    double r[3];
    RelativePoseError(e->X_ab, L)(x[e->a].data(), x[e->b].data(), r);
    double rho[3] = {r[0] * r[0] + r[1] * r[1] + r[2] * r[2], 0, 0};
    if (const auto loss = EdgeLoss(*e, o)) loss->Evaluate(rho[0], rho);
    cost += 0.5 * rho[0];
  }
  return cost;
}

// The node gap (pose_graph.h, "The gap"): min_node_gap, or the nodes that
// cover min_gap_path_m at the median step of the initial poses where fewer.
int NodeGap(const PoseGraphInput& in, const PoseGraphOptions& o) {
  std::vector<double> step;
  for (size_t i = 1; i < in.initial.size(); ++i) step.push_back(TranslationDistance(in.initial[i - 1], in.initial[i]));
  if (step.empty() || !(o.min_gap_path_m > 0)) return o.min_node_gap;
  const auto mid = step.begin() + step.size() / 2;
  std::nth_element(step.begin(), mid, step.end());
  if (!(*mid > 0) || !std::isfinite(*mid)) return o.min_node_gap;
  const double nodes = std::ceil(o.min_gap_path_m / *mid);
  return nodes < o.min_node_gap ? std::max(1, static_cast<int>(nodes)) : o.min_node_gap;
}

// Progress lines of runs that go side by side, in the order of one after the
// other: run k's lines (after its prefix) are held until runs 0..k-1 are done.
class OrderedProgress {
 public:
  OrderedProgress(const PoseGraphProgress& out, std::vector<std::string> prefixes)
      : out_(out), prefix_(std::move(prefixes)), held_(prefix_.size()), done_(prefix_.size(), false) {}
  PoseGraphProgress Channel(int k) {
    return [this, k](const std::string& line) {
      const std::lock_guard lock(mutex_);
      if (k == live_) {
        Emit(k, line);
      } else {
        held_[k].push_back(line);
      }
    };
  }
  void Done(int k) {
    const std::lock_guard lock(mutex_);
    done_[k] = true;
    while (live_ < static_cast<int>(done_.size()) && done_[live_]) {
      if (++live_ < static_cast<int>(done_.size())) {
        for (const std::string& line : held_[live_]) Emit(live_, line);
        held_[live_].clear();
      }
    }
  }

 private:
  void Emit(int k, const std::string& line) {
    if (out_) out_(prefix_[k] + line);
  }
  std::mutex mutex_;
  const PoseGraphProgress& out_;
  std::vector<std::string> prefix_;
  std::vector<std::vector<std::string>> held_;
  std::vector<bool> done_;
  int live_ = 0;  // the first run not done: its lines go out as they come
};

}  // namespace

Result<PoseGraphResult> OptimizeGraph(const PoseGraphInput& in, const PoseGraphOptions& options,
                                      const PoseGraphProgress& progress) {
  OM_RETURN_IF_ERROR(options.Validate());
  const int n = static_cast<int>(in.initial.size());
  if (n == 0) return FailedPrecondition("pose graph: no nodes");
  if (static_cast<int>(in.stamps_s.size()) != n || static_cast<int>(in.scans.size()) != n) {
    return InvalidArgument("pose graph: stamps, initial poses and scans must have one entry per node");
  }
  PoseGraphOptions o = options;
  o.min_node_gap = NodeGap(in, options);  // in the result (node_gap)
  // Whether the graph runs ungated too (compare_ungated, pose_graph.h) is
  // known before it starts: with more than one thread the two runs go side by
  // side (each its own problem; the same bytes as one after the other), and
  // the progress lines keep the order of one after the other.
  int loop_observations = 0;
  for (const auto& e : in.edges) loop_observations += LoopObservation(e, o) && ValidEdge(e, n) ? 1 : 0;
  const bool ungated_too = o.compare_ungated && o.gate_loop_observations && loop_observations > 0;
  enum { kGated, kUngated };
  OrderedProgress ordered(progress, {"", "ungated run: "});
  const auto run = [&](int k) {
    Result<std::vector<GraphRun>> r = RunGraph(in, o, k == kGated && o.gate_loop_observations, ordered.Channel(k));
    ordered.Done(k);
    return r;
  };
  std::future<Result<std::vector<GraphRun>>> ungated_alongside;  // waited for on every return
  if (ungated_too && ThreadCount(o.threads) >= 2) {
    try {
      ungated_alongside = std::async(std::launch::async, run, kUngated);
    } catch (const std::system_error&) {
      // No thread to be had: it runs after the gated one.
    }
  }
  OM_ASSIGN_OR_RETURN(std::vector<GraphRun> runs, run(kGated));
  if (runs.size() > 1 || ungated_too) {
    // The graph again with every loop observation of the EKF an edge from the
    // start (pose_graph.h); of the runs, the one with the lowest robust cost
    // over the edges of them all is kept.
    OM_ASSIGN_OR_RETURN(std::vector<GraphRun> ungated,
                        ungated_alongside.valid() ? ungated_alongside.get() : run(kUngated));
    runs.push_back(std::move(ungated.front()));
  } else {
    ordered.Done(kUngated);
  }
  size_t kept = 0;
  if (runs.size() > 1) {
    std::vector<const PoseGraphInput::Edge*> all;  // the input's edges and every run's loop edges, once
    for (const auto& e : in.edges) all.push_back(&e);
    std::set<std::tuple<int, int, double, double, double>> seen;
    for (const GraphRun& r : runs) {
      for (const PoseGraphInput::Edge& e : r.loops) {
        if (seen.insert({e.a, e.b, e.X_ab.x, e.X_ab.y, e.X_ab.theta}).second) all.push_back(&e);
      }
    }
    std::vector<double> cost;
    std::string costs;
    for (size_t k = 0; k < runs.size(); ++k) {
      cost.push_back(Objective(runs[k].x, all, o));
      if (cost[k] < cost[kept]) kept = k;
      costs += (k ? ", " : "") + runs[k].name + " " + std::to_string(cost[k]);
    }
    if (progress) {
      progress("robust cost over the " + std::to_string(all.size()) + " edges of " + std::to_string(runs.size()) +
               " runs: " + costs + "; kept: " + runs[kept].name);
    }
  }
  GraphRun& best = runs[kept];
  PoseGraphResult res = std::move(best.res);
  res.loop_observations_left_out = best.gated_left;
  res.graph_runs = static_cast<int>(runs.size());
  res.graph_run_kept = best.name;
  res.node_gap = o.min_node_gap;
  for (int i = 0; i < n; ++i) {
    res.poses.push_back({in.stamps_s[i], {best.x[i][0], best.x[i][1], NormalizeAngle(best.x[i][2])}});
  }
  return res;
}

Result<PoseGraphResult> OptimizePoseGraph(const EkfSlam& slam, const PoseGraphOptions& o,
                                          const PoseGraphProgress& progress) {
  OM_RETURN_IF_ERROR(o.Validate());
  const auto& nodes = slam.nodes();
  if (nodes.empty()) return FailedPrecondition("pose graph: the SLAM run has no scans");
  const int n = static_cast<int>(nodes.size());
  // Scan k's graph node and its pose in that node's frame (the chained steps
  // since it): a scan the scans and the odometry both say has not moved from
  // its graph node (`still_merge_m`, `still_merge_rad`) joins it (header).
  std::vector<int> node_of(n, 0);
  std::vector<Pose2> X_NK(n);
  std::vector<int> scan_of_node = {0};  // graph node -> its scan
  PoseGraphInput in;
  in.stamps_s.push_back(nodes[0].stamp.seconds());
  in.scans.push_back(nodes[0].scan ? &*nodes[0].scan : nullptr);
  // Consecutive steps; the initial poses are the chained steps (the EKF's
  // poses would carry its own mistakes into the start of the optimisation).
  ScanStepMatcher matcher(o.steps);
  int odometry = 0, steps = 0, bridged = 0, sparse = 0, odometry_translations = 0, merged = 0;
  struct OdometryStep {
    int a, b;          // graph nodes
    Pose2 odom, step;  // the odometry's and the matched step's b in a's frame
    bool weak;         // a corridor, bridged or sparse step: not a measure of the odometry's error
  };
  std::vector<OdometryStep> odometry_steps;
  Eigen::Matrix3d merged_cov = Eigen::Matrix3d::Zero();  // of the steps merged into the last graph node
  in.initial.push_back(nodes[0].X_MB);
  const auto joined = [&](int k) { return scan_of_node[node_of[k]] != k; };  // scan k is not a node of its own
  const auto still = [&](const Pose2& X) {
    return TranslationDistance(X, Pose2::Identity()) < o.still_merge_m &&
           RotationDistance(X, Pose2::Identity()) < o.still_merge_rad;
  };
  for (int i = 1; i < n; ++i) {
    const Pose2 odom = nodes[i - 1].X_OB.Between(nodes[i].X_OB);
    Eigen::Matrix3d cov = nodes[i].odom_cov;
    cov.diagonal().array() += o.odometry_floor_var;
    ScanStep s;
    const PolarScan* prev = nodes[i - 1].scan ? &*nodes[i - 1].scan : nullptr;
    const PolarScan* cur = nodes[i].scan ? &*nodes[i].scan : nullptr;
    if (prev && cur) {
      s = matcher.Step(*prev, *cur, odom, cov);
    } else {
      s.X_PC = odom;
      s.covariance = cov;
    }
    if (s.matched) {
      ++steps;
      bridged += s.bridged ? 1 : 0;
      sparse += s.sparse ? 1 : 0;
    } else {
      ++odometry;
    }
    const int a = node_of[i - 1];
    const Pose2 X_AI = joined(i - 1) ? X_NK[i - 1] * s.X_PC : s.X_PC;  // scan i in graph node a's frame
    const Pose2 odom_AI = nodes[scan_of_node[a]].X_OB.Between(nodes[i].X_OB);
    if (s.matched && still(X_AI) && still(odom_AI)) {
      node_of[i] = a;
      X_NK[i] = X_AI;
      merged_cov += s.covariance;  // the frames are a centimetre apart at most: summed as they are
      ++merged;
      continue;
    }
    const int b = static_cast<int>(in.initial.size());
    node_of[i] = b;
    scan_of_node.push_back(i);
    in.stamps_s.push_back(nodes[i].stamp.seconds());
    in.scans.push_back(cur);
    in.edges.push_back({a, b, X_AI, s.covariance + merged_cov, false});
    merged_cov.setZero();
    in.initial.push_back(in.initial[a] * X_AI);
    if (s.matched && s.odometry_trusted && o.odometry_edge_sigma_m > 0) {
      odometry_steps.push_back({a, b, odom_AI, X_AI, s.corridor || s.bridged || s.sparse});
    }
  }
  // The odometry-translation edges, their sigma scaled by how far the
  // odometry is from the well-measured steps (header).
  double odometry_factor = 1;
  if (o.estimate_odometry_edge_sigma) {
    std::vector<double> z;  // per axis, the odometry's distance from the step over the edge's nominal sigma
    for (const OdometryStep& k : odometry_steps) {
      if (k.weak) continue;
      const double sd = o.odometry_edge_sigma_m + o.odometry_edge_sigma_per_m * std::hypot(k.odom.x, k.odom.y);
      z.push_back(std::abs(k.odom.x - k.step.x) / sd);
      z.push_back(std::abs(k.odom.y - k.step.y) / sd);
    }
    if (static_cast<int>(z.size()) >= 2 * kMinOdometryFactorSteps) {
      std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
      // On quarter octaves: a micrometre in the input must not move the map.
      double f = 1.4826 * z[z.size() / 2];
      if (f > 0) f = std::exp2(std::round(4 * std::log2(f)) / 4);
      // Within 4x of the nominal sigma the nominal holds, from 2x on wholly (header).
      if (f > kOdometryFactorScaledBelow) f = 4 * f * f;
      odometry_factor = std::clamp(f, o.odometry_edge_min_factor, 1.0);
    }
  }
  for (const OdometryStep& k : odometry_steps) {
    const double sd = odometry_factor *
                      (o.odometry_edge_sigma_m + o.odometry_edge_sigma_per_m * std::hypot(k.odom.x, k.odom.y));
    const Eigen::Matrix3d c = Eigen::Vector3d(sd * sd, sd * sd, kNoInformationVar).asDiagonal();
    in.edges.push_back({k.a, k.b, k.odom, c, false, false, odometry_factor < 1});
    ++odometry_translations;
  }
  int observations = 0;
  if (o.observation_edges) {
    const auto& refs = slam.references();
    for (const ScanObservation& ob : slam.observations()) {
      const int rn = refs[ob.reference].node;
      if (rn < 0 || ob.node >= n || rn == ob.node || node_of[rn] == node_of[ob.node]) continue;
      // Ends that joined a graph node move to it: X_NR X_RB X_NB^-1.
      Pose2 X = ob.X_RB;
      if (joined(rn)) X = X_NK[rn] * X;
      if (joined(ob.node)) X = X * X_NK[ob.node].Inverse();
      in.edges.push_back({node_of[rn], node_of[ob.node], X, ob.covariance, o.robust_observations, true});
      ++observations;
    }
  }
  if (merged > 0 && progress) {
    progress(std::to_string(merged) + " of " + std::to_string(n) + " scans joined the graph node before them " +
             "(standing still): " + std::to_string(in.initial.size()) + " graph nodes");
  }
  OM_ASSIGN_OR_RETURN(PoseGraphResult res, OptimizeGraph(in, o, progress));
  // Back to one pose per scan, and the loop pairs by scan.
  std::vector<TimedPose> graph_poses;
  graph_poses.swap(res.poses);
  for (int i = 0; i < n; ++i) {
    const Pose2& X_MN = graph_poses[node_of[i]].pose;
    res.poses.push_back({nodes[i].stamp.seconds(), joined(i) ? X_MN * X_NK[i] : X_MN});
  }
  for (auto& [a, b] : res.loop_pairs) {
    a = scan_of_node[a];
    b = scan_of_node[b];
  }
  res.odometry_edges = odometry;
  res.step_edges = steps;
  res.bridged_steps = bridged;
  res.sparse_steps = sparse;
  res.odometry_translation_edges = odometry_translations;
  res.odometry_edge_factor = odometry_factor;
  res.observation_edges = observations;
  res.scans_merged = merged;
  return res;
}

}  // namespace omnimerge::nav
