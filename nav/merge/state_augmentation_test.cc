#include "nav/merge/state_augmentation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Cholesky>
#include <random>

namespace omnimerge::nav {
namespace {

Eigen::Matrix3d NumericJacobian(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& f,
                                const Eigen::Vector3d& at) {
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d p = at, m = at;
    p(k) += 1e-6;
    m(k) -= 1e-6;
    Eigen::Vector3d d = f(p) - f(m);
    d(2) = NormalizeAngle(d(2));
    J.col(k) = d / 2e-6;
  }
  return J;
}

Eigen::MatrixXd RandomCovariance(int n, std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = g(rng) * scale;
  return A * A.transpose() + 1e-6 * Eigen::MatrixXd::Identity(n, n);
}

TEST(StateAugmentation, AnalyticJacobiansMatchNumerical) {  // Eq. (16), dg/dH of Eq. (17)
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d xv(u(rng), u(rng), u(rng)), H(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d Dn =
        NumericJacobian([&](const Eigen::Vector3d& x) { return InitLandmark(x, H); }, xv);
    const Eigen::Matrix3d Gn =
        NumericJacobian([&](const Eigen::Vector3d& h) { return InitLandmark(xv, h); }, H);
    EXPECT_LT((InitJacobianRobot(xv, H) - Dn).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_LT((InitJacobianMeasurement(xv, H) - Gn).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(StateAugmentation, NewLandmarkInvertsTheObservationModel) {  // Eq. (2) round trip
  const Eigen::Vector3d xv(0.7, 1.0, -2.0), H(1.5, -0.4, 0.3);
  const Eigen::Vector3d L = InitLandmark(xv, H);
  const Pose2 rel = Pose2{xv(1), xv(2), xv(0)}.Between(Pose2{L(0), L(1), L(2)});
  EXPECT_NEAR(rel.x, H(0), 1e-12);
  EXPECT_NEAR(rel.y, H(1), 1e-12);
  EXPECT_NEAR(rel.theta, H(2), 1e-12);
}

// Eq. (15)/(17) is first-order propagation of [X; g(x_v, H)] over [X; H]:
// every block must equal J blkdiag(P, R) J^T with J built numerically.
TEST(StateAugmentation, CovarianceBlocksEqualNumericalPropagation) {
  std::mt19937_64 rng(2);
  const int n = 3 + 3 * 4;
  Eigen::VectorXd X(n);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int i = 0; i < n; ++i) X(i) = u(rng);
  Eigen::MatrixXd P = RandomCovariance(n, rng, 0.1);
  const Eigen::Matrix3d R = RandomCovariance(3, rng, 0.05);
  const Eigen::Vector3d H(1.2, 0.3, -0.5);

  Eigen::VectorXd Xa = X;
  Eigen::MatrixXd Pa = P;
  ASSERT_TRUE(AugmentState(H, R, &Xa, &Pa).ok());
  ASSERT_EQ(Xa.size(), n + 3);

  auto f = [&](const Eigen::VectorXd& xh) {
    Eigen::VectorXd out(n + 3);
    out.head(n) = xh.head(n);
    out.tail<3>() = InitLandmark(xh.head<3>(), xh.tail<3>());
    return out;
  };
  Eigen::VectorXd xh(n + 3);
  xh << X, H;
  Eigen::MatrixXd J(n + 3, n + 3);
  for (int k = 0; k < n + 3; ++k) {
    Eigen::VectorXd p = xh, m = xh;
    p(k) += 1e-6;
    m(k) -= 1e-6;
    J.col(k) = (f(p) - f(m)) / 2e-6;
  }
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n + 3, n + 3);
  S.topLeftCorner(n, n) = P;
  S.bottomRightCorner<3, 3>() = R;
  const Eigen::MatrixXd expected = J * S * J.transpose();
  EXPECT_LT((Pa - expected).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((Pa - Pa.transpose()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StateAugmentation, RejectsBadInput) {
  Eigen::VectorXd X = Eigen::VectorXd::Zero(3);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(3, 3);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  EXPECT_FALSE(AugmentState(Eigen::Vector3d(std::nan(""), 0, 0), R, &X, &P).ok());
  R(0, 1) = 5;  // not symmetric
  EXPECT_FALSE(AugmentState(Eigen::Vector3d(1, 0, 0), R, &X, &P).ok());
  Eigen::VectorXd bad = Eigen::VectorXd::Zero(4);
  EXPECT_FALSE(AugmentState(Eigen::Vector3d(1, 0, 0), Eigen::Matrix3d::Identity(), &bad, &P).ok());
  EXPECT_EQ(X.size(), 3);  // untouched on error
}

// Two maps of one world in different frames; an exact match must put every
// loaded reference where it truly is relative to the current map.
TEST(MergeLoadedMap, RecoversTheTrueFrameAndPlacesLoadedReferences) {
  const Pose2 X_W_M1{2.0, -1.0, 0.8}, X_W_M2{-3.0, 4.0, -2.1};
  const std::vector<Pose2> current_W = {{0, 0, 0}, {0.7, 0.1, 0.2}, {1.4, 0.3, 0.4}};
  const std::vector<Pose2> loaded_W = {{1.5, 0.2, 0.5}, {2.2, 0.6, 1.0}, {2.6, 1.3, 1.6}};
  const Pose2 robot_W{1.45, 0.25, 0.45};

  Eigen::VectorXd X(3 + 3 * 3);
  const Pose2 r1 = X_W_M1.Inverse() * robot_W;
  X.head<3>() << r1.theta, r1.x, r1.y;
  for (int i = 0; i < 3; ++i) {
    const Pose2 L = X_W_M1.Inverse() * current_W[i];
    X.segment<3>(LandmarkIndex(i)) << L.x, L.y, L.theta;
  }
  Eigen::MatrixXd P = 1e-4 * Eigen::MatrixXd::Identity(X.size(), X.size());
  LoadedMapState loaded;
  for (const Pose2& L : loaded_W) loaded.references.push_back(X_W_M2.Inverse() * L);
  loaded.covariance = 1e-4 * Eigen::MatrixXd::Identity(9, 9);

  // PSM says: current reference 2 seen from loaded reference 0.
  const Pose2 z = loaded_W[0].Between(current_W[2]);
  auto merged = MergeLoadedMap(loaded, 2, 0, z, 1e-5 * Eigen::Matrix3d::Identity(), &X, &P);
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  const Pose2 truth = X_W_M2.Inverse() * X_W_M1;
  EXPECT_NEAR(TranslationDistance(*merged, truth), 0, 1e-9);
  EXPECT_NEAR(RotationDistance(*merged, truth), 0, 1e-9);
  ASSERT_EQ(X.size(), 3 + 3 * 6);
  for (int i = 0; i < 3; ++i) {
    const Pose2 expected = X_W_M1.Inverse() * loaded_W[i];  // the state stays in M1
    const Pose2 got = LandmarkPose(X, 3 + i);
    EXPECT_NEAR(TranslationDistance(got, expected), 0, 1e-9) << i;
    EXPECT_NEAR(RotationDistance(got, expected), 0, 1e-9) << i;
  }
  // Covariance stays symmetric positive definite.
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 0);
  // The matched loaded reference is known relative to the robot better than a
  // far one (its R has no loaded-map relative uncertainty added).
  const int kj = LandmarkIndex(3), kf = LandmarkIndex(5);
  const double near_var = P.block(kj, kj, 2, 2).trace(), far_var = P.block(kf, kf, 2, 2).trace();
  EXPECT_LT(near_var, far_var);
}

// R_i of PlanMerge is first-order propagation: compare with Monte Carlo.
TEST(PlanMerge, CovarianceMatchesMonteCarloGivenTheRobot) {
  std::mt19937_64 rng(9);
  const Pose2 x_v{1.0, 0.5, 0.3}, L_a{0.9, 0.4, 0.25};
  LoadedMapState loaded;
  loaded.references = {{0, 0, 0}, {1.5, 0.5, 0.7}};
  loaded.covariance = Eigen::MatrixXd::Zero(6, 6);
  loaded.covariance.block<3, 3>(0, 0) = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  loaded.covariance.block<3, 3>(3, 3) = Eigen::Vector3d(4e-4, 4e-4, 4e-5).asDiagonal();
  const Eigen::Matrix3d Sz = Eigen::Vector3d(2e-4, 1e-4, 2e-5).asDiagonal();
  const Eigen::Matrix3d Paa = Eigen::Vector3d(3e-4, 3e-4, 3e-5).asDiagonal();
  const Pose2 z{0.2, -0.1, 0.05};
  auto plan = PlanMerge(loaded, 0, x_v, L_a, 1e-3 * Eigen::Matrix3d::Identity(),
                        Eigen::Matrix3d::Zero(), Paa, z, Sz);
  ASSERT_TRUE(plan.ok());
  // Sample the inputs independently (P_av = 0, so L_a given x_v is P_aa).
  std::normal_distribution<double> g(0, 1);
  auto draw = [&](const Pose2& p, const Eigen::Matrix3d& C) {
    const Eigen::Matrix3d Lc = C.llt().matrixL();
    const Eigen::Vector3d e = Lc * Eigen::Vector3d(g(rng), g(rng), g(rng));
    return Pose2{p.x + e(0), p.y + e(1), p.theta + e(2)};
  };
  const int kN = 20000;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int k = 0; k < kN; ++k) {
    const Pose2 a = draw(L_a, Paa), zz = draw(z, Sz);
    const Pose2 j = draw(loaded.references[0], loaded.covariance.block<3, 3>(0, 0));
    const Pose2 i = draw(loaded.references[1], loaded.covariance.block<3, 3>(3, 3));
    const Pose2 H = x_v.Inverse() * a * zz.Inverse() * j.Inverse() * i;
    Eigen::Vector3d d(H.x - plan->H[1](0), H.y - plan->H[1](1), NormalizeAngle(H.theta - plan->H[1](2)));
    C += d * d.transpose();
  }
  C /= kN;
  // Sample variances have relative standard error sqrt(2 / N) ~ 1 %; allow 5 %
  // plus the (small) second-order terms the linearisation drops.
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(C(r, r), plan->R[1](r, r), 0.05 * plan->R[1](r, r)) << r;
  }
}

}  // namespace
}  // namespace omnimerge::nav
