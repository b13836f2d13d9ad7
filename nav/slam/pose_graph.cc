#include "nav/slam/pose_graph.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <cmath>

namespace omnimerge::nav {
namespace {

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

}  // namespace

Status PoseGraphOptions::Validate() const {
  if (!(loop_radius_m > 0) || min_node_gap < 1 || rounds < 1 || !(huber_sigma > 0) ||
      max_iterations < 1 || !(odometry_floor_var > 0)) {
    return InvalidArgument("pose graph: options must be positive");
  }
  return Status::Ok();
}

Result<PoseGraphResult> OptimizePoseGraph(const EkfSlam& slam, const PoseGraphOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  const auto& nodes = slam.nodes();
  if (nodes.empty()) return FailedPrecondition("pose graph: the SLAM run has no scans");
  const int n = static_cast<int>(nodes.size());
  std::vector<std::array<double, 3>> x(n);
  for (int i = 0; i < n; ++i) x[i] = {nodes[i].X_MB.x, nodes[i].X_MB.y, nodes[i].X_MB.theta};
  PoseGraphResult res;
  ceres::Problem problem;
  auto add = [&](int a, int b, const Pose2& z, const Eigen::Matrix3d& cov) {
    Eigen::Matrix3d L;
    if (a == b || !z.IsFinite() || !SqrtInfo(cov, &L)) return false;
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseError, 3, 3, 3>(
        new RelativePoseError(z, L));
    problem.AddResidualBlock(cost, new ceres::HuberLoss(o.huber_sigma), x[a].data(), x[b].data());
    return true;
  };
  // Odometry between consecutive nodes.
  for (int i = 1; i < n; ++i) {
    Eigen::Matrix3d cov = nodes[i].odom_cov;
    cov.diagonal().array() += o.odometry_floor_var;
    res.odometry_edges += add(i - 1, i, nodes[i - 1].X_OB.Between(nodes[i].X_OB), cov);
  }
  // The EKF's PSM observations: node in the frame of the reference's node.
  const auto& refs = slam.references();
  for (const ScanObservation& ob : slam.observations()) {
    const int rn = refs[ob.reference].node;
    if (rn < 0 || ob.node >= n) continue;
    res.observation_edges += add(rn, ob.node, ob.X_RB, ob.covariance);
  }
  const PolarScanMatcher psm(slam.options().psm);
  if (o.consecutive_matches) {
    for (int i = 1; i < n; ++i) {
      if (!nodes[i - 1].scan || !nodes[i].scan) continue;
      const PsmMatch m = psm.Match(*nodes[i - 1].scan, *nodes[i].scan,
                                   nodes[i - 1].X_OB.Between(nodes[i].X_OB));
      if (m.ok()) res.consecutive_edges += add(i - 1, i, m.X_RC, m.covariance);
    }
  }
  problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (int round = 1; round < o.rounds; ++round) {
    // Loop closures between reference scans near each other in the graph.
    int added = 0;
    for (size_t a = 0; a < refs.size(); ++a) {
      const int na = refs[a].node;
      if (na < 0) continue;
      for (size_t b = a + 1; b < refs.size(); ++b) {
        const int nb = refs[b].node;
        if (nb < 0 || nb - na < o.min_node_gap) continue;
        const Pose2 pa{x[na][0], x[na][1], x[na][2]}, pb{x[nb][0], x[nb][1], x[nb][2]};
        if (TranslationDistance(pa, pb) > o.loop_radius_m) continue;
        ++res.loop_candidates;
        const PsmMatch m = psm.Match(refs[a].scan, refs[b].scan, pa.Between(pb));
        if (m.ok()) added += add(na, nb, m.X_RC, m.covariance);
      }
    }
    res.loop_edges += added;
    if (added == 0) break;
    ceres::Solve(so, &problem, &summary);
  }
  res.final_cost = summary.final_cost;
  for (int i = 0; i < n; ++i) {
    res.poses.push_back({nodes[i].stamp.seconds(), {x[i][0], x[i][1], NormalizeAngle(x[i][2])}});
  }
  return res;
}

}  // namespace omnimerge::nav
