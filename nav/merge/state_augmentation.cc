#include "nav/merge/state_augmentation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace omnimerge::nav {
namespace {

// Pose2 <-> (x, y, theta) vectors.
Eigen::Vector3d Vec(const Pose2& p) { return {p.x, p.y, p.theta}; }
Pose2 FromVec(const Eigen::Vector3d& v) { return {v.x(), v.y(), NormalizeAngle(v.z())}; }

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

// H_i as a function of the 12 parameters (L_a, z, L_j, L_i), each (x, y, theta),
// for a fixed robot pose.
Eigen::Vector3d RelativeRef(const Pose2& x_v, const Eigen::Matrix<double, 12, 1>& q) {
  const Pose2 L_a = FromVec(q.segment<3>(0)), z = FromVec(q.segment<3>(3));
  const Pose2 L_j = FromVec(q.segment<3>(6)), L_i = FromVec(q.segment<3>(9));
  return Vec(x_v.Inverse() * L_a * z.Inverse() * L_j.Inverse() * L_i);
}

}  // namespace

Pose2 RobotPose(const Eigen::VectorXd& X) { return {X(1), X(2), X(0)}; }

Pose2 LandmarkPose(const Eigen::VectorXd& X, int i) {
  const int k = LandmarkIndex(i);
  return {X(k), X(k + 1), X(k + 2)};
}

Eigen::Vector3d InitLandmark(const Eigen::Vector3d& x_v, const Eigen::Vector3d& H) {
  const double c = std::cos(x_v(0)), s = std::sin(x_v(0));
  return {x_v(1) + c * H(0) - s * H(1), x_v(2) + s * H(0) + c * H(1),
          NormalizeAngle(x_v(0) + H(2))};
}

Eigen::Matrix3d InitJacobianRobot(const Eigen::Vector3d& x_v, const Eigen::Vector3d& H) {
  const double c = std::cos(x_v(0)), s = std::sin(x_v(0));
  Eigen::Matrix3d D;
  // columns: theta_v, x_v, y_v
  D << -s * H(0) - c * H(1), 1, 0,
        c * H(0) - s * H(1), 0, 1,
        1,                   0, 0;
  return D;
}

Eigen::Matrix3d InitJacobianMeasurement(const Eigen::Vector3d& x_v, const Eigen::Vector3d&) {
  const double c = std::cos(x_v(0)), s = std::sin(x_v(0));
  Eigen::Matrix3d G;
  G << c, -s, 0,
       s,  c, 0,
       0,  0, 1;
  return G;
}

Status AugmentState(const Eigen::Vector3d& H, const Eigen::Matrix3d& R, Eigen::VectorXd* X,
                    Eigen::MatrixXd* P) {
  const int n = static_cast<int>(X->size());
  if (n < 3 || (n - 3) % 3 != 0 || P->rows() != n || P->cols() != n) {
    return InvalidArgument("state augmentation: state of size " + std::to_string(n) +
                           " and covariance " + std::to_string(P->rows()) + "x" +
                           std::to_string(P->cols()) + " do not fit [theta, x, y, L_1..L_n]");
  }
  if (!H.allFinite() || !AllFinite(R)) {
    return InvalidArgument("state augmentation: measurement or its covariance is not finite");
  }
  if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1 + R.cwiseAbs().maxCoeff()) ||
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(R).eigenvalues().minCoeff() < -1e-12) {
    return InvalidArgument("state augmentation: measurement covariance is not symmetric PSD");
  }
  const Eigen::Vector3d x_v = X->head<3>();
  const Eigen::Matrix3d D = InitJacobianRobot(x_v, H);
  const Eigen::Matrix3d G = InitJacobianMeasurement(x_v, H);

  X->conservativeResize(n + 3);
  X->tail<3>() = InitLandmark(x_v, H);                         // Eq. (14)
  Eigen::MatrixXd Pn(n + 3, n + 3);
  Pn.topLeftCorner(n, n) = *P;
  const Eigen::MatrixXd cross = D * P->topRows(3);             // D_L P_{xv,:}, 3 x n
  Pn.bottomLeftCorner(3, n) = cross;                           // Eq. (15)
  Pn.topRightCorner(n, 3) = cross.transpose();
  Pn.bottomRightCorner<3, 3>() =                               // Eq. (17)
      D * P->topLeftCorner<3, 3>() * D.transpose() + G * R * G.transpose();
  Pn.bottomRightCorner<3, 3>() =
      0.5 * (Pn.bottomRightCorner<3, 3>() + Pn.bottomRightCorner<3, 3>().transpose());
  *P = std::move(Pn);
  return Status::Ok();
}

Result<MergePlan> PlanMerge(const LoadedMapState& loaded, int loaded_ref, const Pose2& x_v,
                            const Pose2& L_a, const Eigen::Matrix3d& P_vv,
                            const Eigen::Matrix3d& P_av, const Eigen::Matrix3d& P_aa,
                            const Pose2& z, const Eigen::Matrix3d& Sigma_z) {
  const int n = static_cast<int>(loaded.references.size());
  if (loaded.covariance.rows() != 3 * n || loaded.covariance.cols() != 3 * n) {
    return InvalidArgument("merge: loaded map has " + std::to_string(n) +
                           " references but a covariance of size " +
                           std::to_string(loaded.covariance.rows()));
  }
  if (loaded_ref < 0 || loaded_ref >= n) {
    return InvalidArgument("merge: loaded reference " + std::to_string(loaded_ref) +
                           " out of range (map has " + std::to_string(n) + ")");
  }
  if (!z.IsFinite() || !Sigma_z.allFinite() || !x_v.IsFinite() || !L_a.IsFinite() ||
      !P_vv.allFinite() || !P_av.allFinite() || !P_aa.allFinite()) {
    return InvalidArgument("merge: match or state is not finite");
  }
  MergePlan plan;
  const Pose2& L_j = loaded.references[loaded_ref];
  plan.X_M2M1 = L_j * z * L_a.Inverse();

  // Covariance of L_a given x_v (Schur complement).
  Eigen::Matrix3d P_aa_v = P_aa;
  if (P_vv.determinant() > 1e-300) {
    P_aa_v = P_aa - P_av * P_vv.ldlt().solve(P_av.transpose());
    P_aa_v = 0.5 * (P_aa_v + P_aa_v.transpose());
  }
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 12, 1> q;
    q << Vec(L_a), Vec(z), Vec(L_j), Vec(loaded.references[i]);
    Eigen::Matrix<double, 12, 12> Sigma = Eigen::Matrix<double, 12, 12>::Zero();
    Sigma.block<3, 3>(0, 0) = P_aa_v;
    Sigma.block<3, 3>(3, 3) = Sigma_z;
    Sigma.block<3, 3>(6, 6) = loaded.covariance.block<3, 3>(3 * loaded_ref, 3 * loaded_ref);
    Sigma.block<3, 3>(9, 9) = loaded.covariance.block<3, 3>(3 * i, 3 * i);
    Sigma.block<3, 3>(6, 9) = loaded.covariance.block<3, 3>(3 * loaded_ref, 3 * i);
    Sigma.block<3, 3>(9, 6) = Sigma.block<3, 3>(6, 9).transpose();
    // Central-difference Jacobian of H_i over q (twelve small pose products).
    Eigen::Matrix<double, 3, 12> J;
    for (int k = 0; k < 12; ++k) {
      constexpr double h = 1e-6;
      Eigen::Matrix<double, 12, 1> qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      Eigen::Vector3d d = RelativeRef(x_v, qp) - RelativeRef(x_v, qm);
      d(2) = NormalizeAngle(d(2));
      J.col(k) = d / (2 * h);
    }
    Eigen::Matrix3d R = J * Sigma * J.transpose();
    plan.H.push_back(RelativeRef(x_v, q));
    plan.R.push_back(0.5 * (R + R.transpose()));
  }
  return plan;
}

Result<Pose2> MergeLoadedMap(const LoadedMapState& loaded, int current_ref, int loaded_ref,
                             const Pose2& z, const Eigen::Matrix3d& Sigma_z, Eigen::VectorXd* X,
                             Eigen::MatrixXd* P) {
  const int n_current = (static_cast<int>(X->size()) - 3) / 3;
  if (current_ref < 0 || current_ref >= n_current) {
    return InvalidArgument("merge: current reference " + std::to_string(current_ref) +
                           " out of range (state has " + std::to_string(n_current) + ")");
  }
  const int ka = LandmarkIndex(current_ref);
  OM_ASSIGN_OR_RETURN(MergePlan plan,
                      PlanMerge(loaded, loaded_ref, RobotPose(*X), LandmarkPose(*X, current_ref),
                                P->topLeftCorner<3, 3>(), P->block<3, 3>(ka, 0),
                                P->block<3, 3>(ka, ka), z, Sigma_z));
  for (size_t i = 0; i < plan.H.size(); ++i) OM_RETURN_IF_ERROR(AugmentState(plan.H[i], plan.R[i], X, P));
  return plan.X_M2M1;
}

}  // namespace omnimerge::nav
