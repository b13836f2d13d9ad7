#include "nav/slam/pose_graph.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

// Covariance of the (x, y) of the end of a chain of steps (x, y, theta) with
// covariances Qs, started exactly (first-order propagation).
Eigen::Matrix2d ChainCovariance(const std::vector<Pose2>& steps,
                                const std::vector<Eigen::Matrix3d>& Qs) {
  Pose2 X;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // of (x, y, theta) of X
  for (size_t k = 0; k < steps.size(); ++k) {
    const Pose2& u = steps[k];
    const Eigen::Matrix3d& Q = Qs[k];
    const double c = std::cos(X.theta), s = std::sin(X.theta);
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();  // d(X*u)/dX
    F(0, 2) = -s * u.x - c * u.y;
    F(1, 2) = c * u.x - s * u.y;
    Eigen::Matrix3d G = Eigen::Matrix3d::Identity();  // d(X*u)/du
    G.topLeftCorner<2, 2>() << c, -s, s, c;
    S = F * S * F.transpose() + G * Q * G.transpose();
    X = X * u;
  }
  return S.topLeftCorner<2, 2>();
}

// A square of `side` steps per edge (0.5 m each, 90-degree turns at the
// corners), driven once: node k's true pose.
std::vector<Pose2> Square(int side) {
  std::vector<Pose2> truth{Pose2::Identity()};
  for (int e = 0; e < 4; ++e) {
    for (int k = 0; k < side; ++k) {
      const bool corner = k == side - 1;
      truth.push_back(truth.back() * Pose2{0.5, 0, corner ? std::numbers::pi / 2 : 0});
    }
  }
  return truth;
}

struct NoisyChain {
  PoseGraphInput input;
  std::vector<Pose2> truth;
  Eigen::Matrix3d Q;  // step noise covariance
};

NoisyChain MakeSquare(uint32_t seed, double sigma_xy, double sigma_theta) {
  NoisyChain c;
  c.truth = Square(10);
  const int n = static_cast<int>(c.truth.size());
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0, 1);
  c.Q = Eigen::Vector3d(sigma_xy * sigma_xy, sigma_xy * sigma_xy, sigma_theta * sigma_theta).asDiagonal();
  c.input.initial.push_back(c.truth[0]);
  for (int i = 0; i < n; ++i) {
    c.input.stamps_s.push_back(i * 0.5);
    c.input.scans.push_back(nullptr);
  }
  for (int i = 1; i < n; ++i) {
    const Pose2 u = c.truth[i - 1].Between(c.truth[i]);
    const Pose2 z{u.x + sigma_xy * N(rng), u.y + sigma_xy * N(rng), u.theta + sigma_theta * N(rng)};
    c.input.edges.push_back({i - 1, i, z, c.Q, false});
    c.input.initial.push_back(c.input.initial.back() * z);
  }
  return c;
}

// Bound on node k's position error in the closed loop: it is at most as
// uncertain as the shorter of the two open chains joining it to node 0 (the
// forward one, or the backward one through the loop edge, whose own noise is
// negligible here). Four standard deviations of the larger axis.
double NodeBound(const NoisyChain& c, int k, const Eigen::Matrix3d& loop_cov) {
  const int n = static_cast<int>(c.truth.size());
  std::vector<Pose2> fwd, bwd;
  std::vector<Eigen::Matrix3d> qf, qb;
  for (int i = 1; i <= k; ++i) {
    fwd.push_back(c.truth[i - 1].Between(c.truth[i]));
    qf.push_back(c.Q);
  }
  // Backward: from node n-1 (= node 0 through the loop edge) down to k; each
  // step is the inverse of a measured one, covariance J Q J^T with J the
  // Jacobian of the inverse.
  for (int i = n - 1; i > k; --i) {
    const Pose2 u = c.truth[i - 1].Between(c.truth[i]);
    const double cs = std::cos(u.theta), sn = std::sin(u.theta);
    Eigen::Matrix3d J;
    J << -cs, -sn, sn * u.x - cs * u.y,  //
        sn, -cs, cs * u.x + sn * u.y,    //
        0, 0, -1;
    bwd.push_back(u.Inverse());
    qb.push_back(J * c.Q * J.transpose());
  }
  const Eigen::Matrix2d Sf = ChainCovariance(fwd, qf);
  Eigen::Matrix2d Sb = ChainCovariance(bwd, qb);
  Sb += loop_cov.topLeftCorner<2, 2>();
  const double vf = Sf.eigenvalues().real().maxCoeff(), vb = Sb.eigenvalues().real().maxCoeff();
  return 4 * std::sqrt(std::min(vf, vb));
}

TEST(PoseGraph, NoisySquareLoopClosesWithinTheChainBound) {
  const double sxy = 0.02, sth = 0.01;  // m, rad per step
  NoisyChain c = MakeSquare(7, sxy, sth);
  const int n = static_cast<int>(c.truth.size());
  // The last node is back at the start; the loop edge says so (exactly, with
  // a small covariance).
  const Eigen::Matrix3d loop_cov = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  c.input.edges.push_back({0, n - 1, c.truth[0].Between(c.truth[n - 1]), loop_cov, true});
  const double open_end_error = TranslationDistance(c.input.initial.back(), c.truth.back());
  // The test means something: the open chain ends outside the closed tolerance.
  const double closed_tolerance = 4 * std::sqrt(1e-4) + 1e-3;  // m, 4 sigma of the loop edge
  ASSERT_GT(open_end_error, closed_tolerance);
  auto r = OptimizeGraph(c.input, PoseGraphOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(static_cast<int>(r->poses.size()), n);
  EXPECT_EQ(r->loop_edges, 1);
  EXPECT_EQ(r->loop_edges_removed, 0);
  for (int k = 0; k < n; ++k) {
    const double e = TranslationDistance(r->poses[k].pose, c.truth[k]);
    EXPECT_LE(e, NodeBound(c, k, loop_cov)) << "node " << k;
  }
  // Closing the loop brings the end back to the start.
  EXPECT_LE(TranslationDistance(r->poses.back().pose, c.truth.back()), closed_tolerance)
      << "open chain ended " << open_end_error << " m off";
}

TEST(PoseGraph, TheNodeGapCoversMinGapPathOnASparseChain) {
  // 0.5 m between nodes: 30 nodes are 15 m of path, so 8 m take 16 nodes.
  const NoisyChain c = MakeSquare(7, 0.02, 0.01);
  auto r = OptimizeGraph(c.input, PoseGraphOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->node_gap, 16);
  PoseGraphOptions o;
  o.min_gap_path_m = 0;  // off: the node count alone
  EXPECT_EQ(OptimizeGraph(c.input, o)->node_gap, 30);
  o.min_gap_path_m = 20;  // more than 30 nodes cover: 30
  EXPECT_EQ(OptimizeGraph(c.input, o)->node_gap, 30);
  o.min_gap_path_m = -1;
  EXPECT_FALSE(OptimizeGraph(c.input, o).ok());
}

TEST(PoseGraph, AnEkfLoopBeyondTheLoopRadiusIsStillClosed) {
  // The EKF's loop observation (an observation edge 40 nodes back) says the
  // last node is back at the start, where the chain ends metres off: beyond
  // the loop radius (1 m + 2 % of 20 m of path), so gated like the graph's own
  // loop matches it never enters. Added late (least squares, then Cauchy), it
  // closes the loop, and that run is kept over the gated one.
  NoisyChain c = MakeSquare(3, 0.02, 0.06);
  const int n = static_cast<int>(c.truth.size());
  const Eigen::Matrix3d loop_cov = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  c.input.edges.push_back({0, n - 1, c.truth[0].Between(c.truth[n - 1]), loop_cov, true, true});
  const PoseGraphOptions o;
  const double radius = o.loop_radius_m + o.loop_radius_per_m * 20.0;
  const double open_end_error = TranslationDistance(c.input.initial.back(), c.truth.back());
  ASSERT_GT(open_end_error, 1.5 * radius);
  auto r = OptimizeGraph(c.input, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->graph_runs, 3);  // gated, gated with the late observation, ungated
  EXPECT_NE(r->graph_run_kept, "gated");
  EXPECT_EQ(r->loop_observations_left_out, 0);
  EXPECT_EQ(r->observation_edges_removed, 0);
  const double closed_tolerance = 4 * std::sqrt(1e-4) + 1e-3;  // m, 4 sigma of the loop edge
  EXPECT_LE(TranslationDistance(r->poses.back().pose, c.truth.back()), closed_tolerance)
      << "open chain ended " << open_end_error << " m off";
  // Never added late, the loop is still closed by the ungated run, kept for
  // its lower robust cost (compare_ungated).
  PoseGraphOptions not_late = o;
  not_late.late_loop_observations = false;
  auto ungated = OptimizeGraph(c.input, not_late);
  ASSERT_TRUE(ungated.ok()) << ungated.status().message();
  EXPECT_EQ(ungated->graph_runs, 2);
  EXPECT_EQ(ungated->graph_run_kept, "ungated");
  EXPECT_LE(TranslationDistance(ungated->poses.back().pose, c.truth.back()), closed_tolerance);
  // Gated, never added late and not run ungated, the loop stays open.
  PoseGraphOptions only_gated = not_late;
  only_gated.compare_ungated = false;
  auto open = OptimizeGraph(c.input, only_gated);
  ASSERT_TRUE(open.ok()) << open.status().message();
  EXPECT_EQ(open->graph_runs, 1);
  EXPECT_EQ(open->loop_observations_left_out, 1);
  EXPECT_GT(TranslationDistance(open->poses.back().pose, c.truth.back()), radius);
}

TEST(PoseGraph, WrongLoopEdgeIsRemovedAndTheRightOneKept) {
  const double sxy = 0.02, sth = 0.01;
  NoisyChain c = MakeSquare(11, sxy, sth);
  const int n = static_cast<int>(c.truth.size());
  const Eigen::Matrix3d loop_cov = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  c.input.edges.push_back({0, n - 1, c.truth[0].Between(c.truth[n - 1]), loop_cov, true});
  // A wrong match: node 20 (the far corner) said to be 3 m from where it is.
  Pose2 wrong = c.truth[5].Between(c.truth[20]);
  wrong.x += 3;
  c.input.edges.push_back({5, 20, wrong, loop_cov, true});
  auto r = OptimizeGraph(c.input, PoseGraphOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->loop_edges_removed, 1);
  EXPECT_EQ(r->loop_edges, 1);
  // The kept one is the true loop, reported by its nodes (older first).
  ASSERT_EQ(r->loop_pairs.size(), 1u);
  EXPECT_EQ(r->loop_pairs[0], std::make_pair(0, n - 1));
  for (int k = 0; k < n; ++k) {
    EXPECT_LE(TranslationDistance(r->poses[k].pose, c.truth[k]), NodeBound(c, k, loop_cov)) << "node " << k;
  }
}

// A ring corridor (outer 20 m square, inner 16 m) with seeded boxes along
// its walls, driven 1.3 times round its centre line in 0.5 m steps (the
// second lap 0.2 m to the side). The steps carry a heading bias of 4 mrad
// each, so the first lap ends metres off: beyond the 4 m the local loop search
// reaches, within what the place search allows.
struct RingRun {
  testing::PolygonRoom room;
  std::vector<Pose2> truth;
  std::vector<PolarScan> scans;
  PoseGraphInput input;
};

RingRun MakeRing(uint32_t seed) {
  RingRun r;
  r.room.AddPolyline({{-10, -10}, {10, -10}, {10, 10}, {-10, 10}}, true);
  r.room.AddPolyline({{-8, -8}, {8, -8}, {8, 8}, {-8, 8}}, true);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 40; ++k) {  // boxes against the walls, so places differ
    const double t = -8.5 + 17 * U(rng);
    const bool outer = U(rng) < 0.5;
    const double off = outer ? 9.7 : 8.3, h = 0.15 + 0.2 * U(rng);
    const int side = static_cast<int>(4 * U(rng));
    const double cx[4] = {t, off, -t, -off}, cy[4] = {-off, t, off, -t};
    r.room.AddBox(cx[side], cy[side], h, h, U(rng));
  }
  Pose2 p{-9, -9, 0};
  const int steps_per_side = 36, n = static_cast<int>(4 * steps_per_side * 1.3);
  for (int i = 0; i < n; ++i) {
    const bool lap2 = i >= 4 * steps_per_side;
    Pose2 q = p;
    if (lap2) q = q * Pose2{0, 0.2, 0};  // inside the ring: 0.2 m to the left
    r.truth.push_back(q);
    p = p * Pose2{0.5, 0, (i + 1) % steps_per_side == 0 ? std::numbers::pi / 2 : 0};
  }
  for (const Pose2& X_WB : r.truth) r.scans.push_back(testing::CastCombinedScan(r.room, X_WB, rng, 8.0));
  const Eigen::Matrix3d Q = Eigen::Vector3d(0.01 * 0.01, 0.01 * 0.01, 0.005 * 0.005).asDiagonal();
  r.input.initial.push_back(r.truth[0]);
  for (int i = 0; i < n; ++i) {
    r.input.stamps_s.push_back(i);
    r.input.scans.push_back(&r.scans[i]);
    if (i == 0) continue;
    Pose2 z = r.truth[i - 1].Between(r.truth[i]);
    z.theta += 0.004;
    r.input.edges.push_back({i - 1, i, z, Q, false});
    r.input.initial.push_back(r.input.initial.back() * z);
  }
  return r;
}

TEST(PoseGraph, PlaceSearchClosesALoopBeyondTheLocalSearchRadius) {
  const RingRun r = MakeRing(3);
  const int lap = 4 * 36;
  const double open_error = TranslationDistance(r.input.initial[lap], r.truth[lap]);
  ASSERT_GT(open_error, 4.5) << "the test needs a loop error beyond the 4 m local search";
  PoseGraphOptions local_only;
  local_only.place_search = false;
  auto a = OptimizeGraph(r.input, local_only);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_GT(TranslationDistance(a->poses[lap].pose, r.truth[lap]), 3.0);
  auto b = OptimizeGraph(r.input, PoseGraphOptions{});
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_GE(b->place_loops, 2);
  // Every node of the second lap within 0.25 m of the truth (the first lap's
  // error is spread over it, a few cm per node).
  double worst = 0;
  for (size_t k = lap; k < r.truth.size(); ++k) {
    worst = std::max(worst, TranslationDistance(b->poses[k].pose, r.truth[k]));
  }
  EXPECT_LT(worst, 0.25) << "open chain was " << open_error << " m off";
}

// The loop and place searches match in parallel and merge in order, and with
// an EKF loop observation the gated and ungated runs go side by side: the
// same bytes with one thread (one run after the other) and with four.
TEST(PoseGraph, TheResultDoesNotDependOnTheThreadCount) {
  RingRun r = MakeRing(3);
  // The second lap's first node (0.2 m inside the first lap) observed from
  // the start, as the EKF would: a loop observation, so the graph runs twice.
  const int back = 4 * 36;
  r.input.edges.push_back({0, back, r.truth[0].Between(r.truth[back]),
                           Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal().toDenseMatrix(), true, true});
  PoseGraphOptions one, four;
  one.threads = 1;
  four.threads = 4;
  // Four threads, with a progress listener: neither changes a byte. The
  // listener hears every stage in order, the runs one after the other,
  // though they ran at once.
  std::vector<std::string> lines;
  auto a = OptimizeGraph(r.input, one);
  auto b = OptimizeGraph(r.input, four, [&](const std::string& line) { lines.push_back(line); });
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->graph_runs, 2);
  ASSERT_GE(lines.size(), 7u);
  EXPECT_EQ(lines[0].rfind("initial solve: ", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("place search: ", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("loop round 1: ", 0), 0u) << lines[2];
  const auto first_ungated = std::find_if(lines.begin(), lines.end(), [](const std::string& l) {
    return l.rfind("ungated run: ", 0) == 0;
  });
  ASSERT_NE(first_ungated, lines.end());
  EXPECT_EQ(first_ungated->rfind("ungated run: initial solve: ", 0), 0u) << *first_ungated;
  // Then only the ungated run's, and the comparison.
  for (auto l = first_ungated; l + 1 != lines.end(); ++l) EXPECT_EQ(l->rfind("ungated run: ", 0), 0u) << *l;
  EXPECT_EQ(lines.back().rfind("robust cost over ", 0), 0u) << lines.back();
  ASSERT_GE(a->place_loops + a->loop_edges, 2) << "the run must have searched and found loops";
  EXPECT_EQ(a->graph_run_kept, b->graph_run_kept);
  EXPECT_EQ(a->loop_edges, b->loop_edges);
  EXPECT_EQ(a->place_loops, b->place_loops);
  EXPECT_EQ(a->grid_matches, b->grid_matches);
  ASSERT_EQ(a->poses.size(), b->poses.size());
  for (size_t k = 0; k < a->poses.size(); ++k) {
    ASSERT_EQ(a->poses[k].pose.x, b->poses[k].pose.x) << k;
    ASSERT_EQ(a->poses[k].pose.y, b->poses[k].pose.y) << k;
    ASSERT_EQ(a->poses[k].pose.theta, b->poses[k].pose.theta) << k;
  }
}

// The two sparse Cholesky factorisations solve the same normal equations:
// they differ in rounding only, so the same loops are kept and every pose
// agrees to far below a millimetre (on the real logs: 1e-11 m).
TEST(PoseGraph, SupernodalAndSimplicialCholeskyGiveTheSameMap) {
  const RingRun r = MakeRing(3);
  PoseGraphOptions simplicial, supernodal;
  supernodal.supernodal_cholesky = true;
  auto a = OptimizeGraph(r.input, simplicial);
  auto b = OptimizeGraph(r.input, supernodal);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_GE(a->place_loops + a->loop_edges, 2) << "the run must have searched and found loops";
  EXPECT_EQ(a->loop_edges, b->loop_edges);
  EXPECT_EQ(a->place_loops, b->place_loops);
  ASSERT_EQ(a->poses.size(), b->poses.size());
  for (size_t k = 0; k < a->poses.size(); ++k) {
    ASSERT_LT(TranslationDistance(a->poses[k].pose, b->poses[k].pose), 1e-6) << k;
    ASSERT_LT(std::abs(a->poses[k].pose.theta - b->poses[k].pose.theta), 1e-7) << k;
  }
}

TEST(PoseGraph, RejectsInvalidInput) {
  PoseGraphInput in;
  EXPECT_FALSE(OptimizeGraph(in, PoseGraphOptions{}).ok());  // no nodes
  in.initial = {Pose2::Identity(), Pose2{1, 0, 0}};
  in.stamps_s = {0, 1};
  in.scans = {nullptr};
  EXPECT_FALSE(OptimizeGraph(in, PoseGraphOptions{}).ok());  // sizes differ
  in.scans = {nullptr, nullptr};
  in.edges.push_back({0, 1, Pose2{1, 0, 0}, Eigen::Matrix3d::Zero(), false});
  EXPECT_FALSE(OptimizeGraph(in, PoseGraphOptions{}).ok());  // singular covariance
  // An EKF loop observation (gated, not added at the start) is checked too.
  PoseGraphInput chain = MakeSquare(5, 0.02, 0.01).input;
  const int last = static_cast<int>(chain.initial.size()) - 1;
  chain.edges.push_back({0, last, Pose2{std::nan(""), 0, 0}, Eigen::Matrix3d::Identity(), true, true});
  const auto nan_observation = OptimizeGraph(chain, PoseGraphOptions{});
  ASSERT_FALSE(nan_observation.ok());
  EXPECT_EQ(nan_observation.status().code(), StatusCode::kInvalidArgument);
  PoseGraphOptions bad;
  bad.loop_radius_m = 0;
  EXPECT_FALSE(bad.Validate().ok());
  PoseGraphOptions bad_threads;
  bad_threads.threads = -1;
  EXPECT_FALSE(bad_threads.Validate().ok());
  PoseGraphOptions bad_grid_spacing;
  bad_grid_spacing.grid_spacing_m = std::nan("");
  EXPECT_FALSE(bad_grid_spacing.Validate().ok());
  bad_grid_spacing.grid_spacing_m = 0;  // every grid_every-th searching node
  EXPECT_TRUE(bad_grid_spacing.Validate().ok());
  PoseGraphOptions bad_odometry_edges;
  bad_odometry_edges.odometry_edge_sigma_per_m = std::nan("");
  EXPECT_FALSE(bad_odometry_edges.Validate().ok());
  PoseGraphOptions no_odometry_edges;
  no_odometry_edges.odometry_edge_sigma_m = 0;  // off
  EXPECT_TRUE(no_odometry_edges.Validate().ok());
  PoseGraphOptions bad_seen_through;
  bad_seen_through.loop_max_seen_through = 0;
  EXPECT_FALSE(bad_seen_through.Validate().ok());
  PoseGraphOptions no_seen_through_check;
  no_seen_through_check.loop_max_seen_through = 1;  // off
  EXPECT_TRUE(no_seen_through_check.Validate().ok());
  PoseGraphOptions bad_conflict;
  bad_conflict.place_conflict_fraction = -0.1;
  EXPECT_FALSE(bad_conflict.Validate().ok());
  PoseGraphOptions no_conflict_check;
  no_conflict_check.place_conflict_m = 0;  // off
  EXPECT_TRUE(no_conflict_check.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::nav
