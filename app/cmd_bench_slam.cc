// omnimerge bench psm --json: PSM speed (682- and 1364-beam scans) and
// accuracy on seeded simulated pairs (polygon rooms, true offsets up to 0.5 m
// and 20 degrees, identity initial guess), against a point-to-point ICP
// baseline (nanoflann k-d tree) written for this benchmark, on the same pairs.
// omnimerge bench ekf --landmarks N --json: time of one EKF update with N
// reference scans in the state.
#include <chrono>
#include <iostream>
#include <memory>
#include <nanoflann.hpp>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <random>

#include <Eigen/Dense>

#include "app/command.h"
#include "nav/scan/psm.h"
#include "nav/scan/testing/polygon_room.h"
#include "nav/slam/ekf_slam.h"
#include "nav/slam/testing/ekf_workload.h"

namespace omnimerge::app {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a) { return std::chrono::duration<double, std::milli>(Clock::now() - a).count(); }

// Point-to-point ICP baseline (Besl & McKay), nearest neighbours by k-d tree.
struct Cloud {
  std::vector<Point2> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return d == 0 ? pts[i].x : pts[i].y; }
  template <class B> bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 2>;

Pose2 Icp(const Cloud& ref, const Tree& tree, const std::vector<Point2>& cur, Pose2 T) {
  for (int it = 0; it < 50; ++it) {
    Eigen::Vector2d mr = Eigen::Vector2d::Zero(), mc = Eigen::Vector2d::Zero();
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
    for (const Point2& p : cur) {
      const Point2 q = T * p;
      const double query[2] = {q.x, q.y};
      size_t idx;
      double d2;
      nanoflann::KNNResultSet<double> rs(1);
      rs.init(&idx, &d2);
      tree.findNeighbors(rs, query, nanoflann::SearchParams());
      if (d2 > 0.3 * 0.3) continue;
      pairs.emplace_back(Eigen::Vector2d(ref.pts[idx].x, ref.pts[idx].y), Eigen::Vector2d(q.x, q.y));
    }
    if (pairs.size() < 10) break;
    for (auto& [r, c] : pairs) { mr += r; mc += c; }
    mr /= pairs.size();
    mc /= pairs.size();
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    for (auto& [r, c] : pairs) H += (c - mc) * (r - mr).transpose();
    const double th = std::atan2(H(0, 1) - H(1, 0), H(0, 0) + H(1, 1));
    const Eigen::Rotation2Dd R(th);
    const Eigen::Vector2d t = mr - R * mc;
    T = Pose2{t.x(), t.y(), th} * T;
    if (std::abs(th) < 1e-5 && t.norm() < 1e-5) break;
  }
  return T;
}

struct PsmArgs {
  int pairs = 200;
  uint32_t seed = 1;
  bool json = false;
  bool failures = false;  // list every pair PSM misses (true offset, answer, outcome)
};

Status RunPsm(const PsmArgs& a) {
  if (a.pairs <= 0) return InvalidArgument("--pairs must be positive");
  nlohmann::json out = {{"benchmark", "psm"}, {"pairs", a.pairs}, {"seed", a.seed},
                        {"max_offset_m", 0.5}, {"max_offset_deg", 20}, {"range_noise_m", 0.01}};
  for (const bool combined : {false, true}) {
    std::mt19937 rng(a.seed);
    const nav::PolarScanMatcher psm;
    // The same matcher with one heading, as the SLAM runs it from its odometry
    // guess (nav/scan/psm.h, "Orientation hypotheses").
    const nav::PolarScanMatcher psm_one_heading({.orientation_hypotheses = 1});
    std::vector<double> t_psm, t_one_heading, t_icp;
    int ok = 0, within = 0, within_one_heading = 0, icp_within = 0, beams = 0;
    nlohmann::json missed = nlohmann::json::array();
    for (int k = 0; k < a.pairs; ++k) {
      const auto [ref, cur, X_RC] = nav::testing::RandomScanPair(rng, combined);
      beams = ref.size();
      nav::PsmMatch m;
      auto t0 = Clock::now();
      for (int rep = 0; rep < 3; ++rep) m = psm.Match(ref, cur);
      t_psm.push_back(Ms(t0) / 3);
      ok += m.ok();
      // Success: within 2 cm and 0.5 degree of the truth.
      const auto hits = [&X_RC](const Pose2& X) {
        return TranslationDistance(X, X_RC) < 0.02 && RotationDistance(X, X_RC) < 0.5 * std::numbers::pi / 180;
      };
      const bool hit = m.ok() && hits(m.X_RC);
      within += hit;
      t0 = Clock::now();
      const nav::PsmMatch m1 = psm_one_heading.Match(ref, cur);
      t_one_heading.push_back(Ms(t0));
      within_one_heading += m1.ok() && hits(m1.X_RC);
      if (a.failures && !hit) {
        missed.push_back({{"pair", k},
                          {"true_X_RC", {X_RC.x, X_RC.y, X_RC.theta}},
                          {"X_RC", {m.X_RC.x, m.X_RC.y, m.X_RC.theta}},
                          {"error_m", TranslationDistance(m.X_RC, X_RC)},
                          {"error_deg", RotationDistance(m.X_RC, X_RC) * 180 / std::numbers::pi},
                          {"outcome", PsmOutcomeName(m.outcome)},
                          {"why", m.why},
                          {"iterations", m.iterations},
                          {"overlap", m.overlap},
                          {"mean_residual_m", m.mean_residual_m}});
      }
      // ICP on the same preprocessed points, in base frames.
      Cloud rc;
      for (const Point2& p : ref.Points()) rc.pts.push_back(ref.X_BS * p);
      std::vector<Point2> cc;
      for (const Point2& p : cur.Points()) cc.push_back(cur.X_BS * p);
      t0 = Clock::now();
      Tree tree(2, rc, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      const Pose2 icp = Icp(rc, tree, cc, Pose2::Identity());
      t_icp.push_back(Ms(t0));
      icp_within += hits(icp);
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
    const double mp = median(t_psm), mi = median(t_icp);
    out[std::to_string(beams) + "_beams"] = {
        {"ms_per_match", mp},
        {"success_rate", static_cast<double>(within) / a.pairs},
        {"converged_rate", static_cast<double>(ok) / a.pairs},
        {"success_rate_one_heading", static_cast<double>(within_one_heading) / a.pairs},
        // Means show what the retries of doubtful matches cost (the median does not).
        {"ms_per_match_mean", mean(t_psm)},
        {"ms_per_match_mean_one_heading", mean(t_one_heading)},
        {"baseline_icp_ms_per_match", mi},
        {"baseline_icp_success_rate", static_cast<double>(icp_within) / a.pairs},
        {"speedup_vs_icp", mi / mp}};
    if (a.failures) out[std::to_string(beams) + "_beams"]["failures"] = missed;
  }
  std::cout << (a.json ? out.dump(2) : out.dump()) << "\n";
  return Status::Ok();
}

struct EkfArgs {
  int landmarks = 1000;
  int updates = 20;
  int active = 40;  // references, compressed updates (the laser-log setting)
  bool json = false;
};

// Mean ms per update (each followed by a prediction) over a drive back along
// the path (nav/slam/testing/ekf_workload.h). With compressed updates the
// mean includes the full updates of the pending terms.
Result<double> LocalUpdateMs(const EkfArgs& a, int active) {
  OM_ASSIGN_OR_RETURN(nav::EkfSlam slam, nav::testing::StraightPathFilter(a.landmarks, active));
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0, 0.01);
  const int count = std::max(a.updates, 4 * 3 * (a.active + 1));  // several full updates of the terms
  const auto t0 = Clock::now();
  for (int k = 0; k < count; ++k) {
    nav::testing::NoisyUpdate(slam, nav::testing::LocalReference(a.landmarks, k, rng), rng, N);
    slam.Predict(0.05, 0.05);
  }
  // The pending terms applied to the whole covariance: part of the cost.
  if (!slam.covariance().allFinite()) return Internal("bench ekf: the covariance is not finite");
  return Ms(t0) / count;
}

Status RunEkf(const EkfArgs& a) {
  if (a.landmarks <= 0 || a.updates <= 0 || a.active <= 0) {
    return InvalidArgument("--landmarks, --updates and --active must be positive");
  }
  const Eigen::Matrix3d R = nav::testing::BenchObservationCovariance();
  OM_ASSIGN_OR_RETURN(nav::EkfSlam slam, nav::testing::StraightPathFilter(a.landmarks));
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0, 0.01);
  std::vector<double> t_upd, t_pred;
  int accepted = 0;
  for (int k = 0; k < a.updates; ++k) {
    const int i = static_cast<int>(rng() % a.landmarks);
    auto t0 = Clock::now();
    accepted += nav::testing::NoisyUpdate(slam, i, rng, N);
    t_upd.push_back(Ms(t0));
    t0 = Clock::now();
    slam.Predict(0.05, 0.05);
    t_pred.push_back(Ms(t0));
  }
  std::sort(t_upd.begin(), t_upd.end());
  std::sort(t_pred.begin(), t_pred.end());
  // Baseline: the textbook update with dense Eigen products, H as a dense
  // 3 x n matrix, the simple form P - K S K^T (the dense Joseph form
  // (I-KH) P (I-KH)^T is O(n^3) and would take tens of seconds here).
  const int n = slam.state_size();
  Eigen::MatrixXd P = slam.covariance();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
  H.leftCols<3>().setIdentity();
  H.block<3, 3>(0, 3).setIdentity();
  auto t0 = Clock::now();
  const Eigen::MatrixXd PHt = P * H.transpose();
  const Eigen::Matrix3d S = H * PHt + R;
  const Eigen::MatrixXd K = PHt * S.inverse();
  P.noalias() -= K * (S * K.transpose());
  const double dense_ms = Ms(t0);
  const Eigen::MatrixXd& Pj = P;
  OM_ASSIGN_OR_RETURN(const double local_full_ms, LocalUpdateMs(a, 0));
  OM_ASSIGN_OR_RETURN(const double local_compressed_ms, LocalUpdateMs(a, a.active));
  const nlohmann::json j = {{"benchmark", "ekf"},
                            {"landmarks", a.landmarks},
                            {"state_size", n},
                            {"updates", a.updates},
                            {"accepted", accepted},
                            {"update_ms", t_upd[t_upd.size() / 2]},
                            {"predict_ms", t_pred[t_pred.size() / 2]},
                            {"baseline_dense_update_ms", dense_ms},
                            {"speedup_vs_dense", dense_ms / t_upd[t_upd.size() / 2]},
                            {"local_update_ms", local_full_ms},
                            {"active_references", a.active},
                            {"compressed_local_update_ms", local_compressed_ms},
                            {"compressed_speedup", local_full_ms / local_compressed_ms},
                            {"check", Pj(0, 0)}};
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  CLI::App* bench = ctx.Group("bench", kBenchDescription);
  auto p = std::make_shared<PsmArgs>();
  CLI::App* psm = bench->add_subcommand("psm", "Polar Scan Matching speed and accuracy vs ICP");
  psm->add_option("--pairs", p->pairs, "simulated scan pairs")->capture_default_str();
  psm->add_option("--seed", p->seed, "seed")->capture_default_str();
  psm->add_flag("--json", p->json, "pretty-print the JSON");
  psm->add_flag("--failures", p->failures, "list the pairs PSM misses (true offset, answer, outcome)");
  ctx.OnRun(psm, [p] { return RunPsm(*p); });
  auto e = std::make_shared<EkfArgs>();
  CLI::App* ekf = bench->add_subcommand("ekf", "EKF SLAM update time vs a dense textbook update");
  ekf->add_option("--landmarks", e->landmarks, "reference scans in the state")->capture_default_str();
  ekf->add_option("--updates", e->updates, "timed updates")->capture_default_str();
  ekf->add_option("--active", e->active, "active references of the compressed filter")->capture_default_str();
  ekf->add_flag("--json", e->json, "pretty-print the JSON");
  ctx.OnRun(ekf, [e] { return RunEkf(*e); });
}

OMNIMERGE_COMMAND(bench_slam, Add);

}  // namespace
}  // namespace omnimerge::app
