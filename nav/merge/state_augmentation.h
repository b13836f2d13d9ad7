// Map merging by state augmentation: Eqs. (14)-(17) of Tungadi et al.
// (seed 000), after Davison's feature initialisation.
//
// State layout (Eq. (1)): X = [theta_v, x_v, y_v, L_1, ..., L_n] with
// L_i = (x_Li, y_Li, phi_Li), the pose of reference scan i in the map frame.
//
// A new landmark is initialised from the robot pose and a relative-pose
// measurement H = (x_h, y_h, phi_h) of the landmark in the robot frame
// (the inverse of the observation model Eq. (2)):
//   L_new = g(x_v, H) = ( x_v + cos(theta_v) x_h - sin(theta_v) y_h,
//                         y_v + sin(theta_v) x_h + cos(theta_v) y_h,
//                         theta_v + phi_h )
// Eq. (14): X_new = [X, L_new]
// Eq. (15): P_new = [[P, P_{:,xv} D_L^T], [D_L P_{xv,:}, P_LL]]
// Eq. (16): D_L = dg/dx_v  (3 x 3, columns in state order theta, x, y)
// Eq. (17): P_LL = D_L P_xvxv D_L^T + (dg/dH) R (dg/dH)^T
//
// Read as: "P_{L_i}^{new} P_{L_i}^{new}" in the printed Eq. (15) is the block
// P_{L_i^new L_i^new} of Eq. (17) (a typesetting slip). When merging a loaded
// map, each of its reference scans is appended "one by one" this way with H_i
// = the pose of loaded reference i relative to the robot (through the merge
// transform) and R_i its first-order covariance (see PlanMerge).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::nav {

// Index of the first element of landmark i (0-based) in the state.
inline int LandmarkIndex(int i) { return 3 + 3 * i; }
// Robot pose as a Pose2 from state elements [theta, x, y].
Pose2 RobotPose(const Eigen::VectorXd& X);
// Landmark i as a Pose2 from state elements [x, y, phi].
Pose2 LandmarkPose(const Eigen::VectorXd& X, int i);

// g(x_v, H) and its Jacobians. x_v in state order (theta, x, y); H = (x, y, phi).
Eigen::Vector3d InitLandmark(const Eigen::Vector3d& x_v, const Eigen::Vector3d& H);
Eigen::Matrix3d InitJacobianRobot(const Eigen::Vector3d& x_v, const Eigen::Vector3d& H);        // D_L
Eigen::Matrix3d InitJacobianMeasurement(const Eigen::Vector3d& x_v, const Eigen::Vector3d& H);  // dg/dH

// Appends one landmark (Eqs. (14)-(17)). R: 3 x 3 covariance of H (m^2, rad^2).
// Rejects non-finite inputs and a non-symmetric / non-PSD R.
Status AugmentState(const Eigen::Vector3d& H, const Eigen::Matrix3d& R, Eigen::VectorXd* X,
                    Eigen::MatrixXd* P);

// A loaded map: its reference poses (in its own frame M2) and covariance
// (3 n x 3 n, landmark blocks in the same (x, y, phi) layout, no robot part).
struct LoadedMapState {
  std::vector<Pose2> references;  // L_i in M2
  Eigen::MatrixXd covariance;     // 3n x 3n, m^2 / rad^2
};

// What a merge appends: the frame relation and, per loaded reference, the
// measurement H_i and its covariance R_i for AugmentState (Eqs. (14)-(17)).
struct MergePlan {
  Pose2 X_M2M1;                        // the current map frame M1 in the loaded map's frame M2
  std::vector<Eigen::Vector3d> H;      // loaded reference i relative to the robot (x, y, phi)
  std::vector<Eigen::Matrix3d> R;      // its covariance given the robot pose
};

// The merge of seed 000 section V. PSM says the current reference scan L_a
// (in M1) was seen from loaded reference L_j (in M2) at relative pose
// z = X_{Lj,La} with covariance Sigma_z. Then X_M2M1 = L_j * z * L_a^-1 and
// each loaded reference i, relative to the robot x_v, is
//   H_i = x_v^-1 * L_a * z^-1 * L_j^-1 * L_i       (independent of any frame).
// R_i, read as: the covariance of H_i *given the robot pose* (Eq. (17) adds
// the robot's own uncertainty through D_L P_xvxv D_L^T, so R_i must not count
// it again): R_i = J Sigma J^T with J the Jacobian of H_i over
// (L_a, z, L_j, L_i) and Sigma their joint covariance: for L_a the Schur
// complement P_aa - P_av P_vv^-1 P_va (L_a conditioned on x_v), Sigma_z, and
// the loaded map's blocks of L_j and L_i with their cross-covariance.
//
// Seed 000 transforms the current map into the loaded map's frame before
// appending; here the appended references are placed relative to the robot,
// so the merged state stays in the current frame M1 (the same merged map up
// to the one rigid transform X_M2M1, which is reported). This keeps the
// robot's frame and every landmark index stable during a run.
//
// x_v: robot (x, y, theta) in M1; P_vv, P_av, P_aa: covariance blocks in
// state order (robot (theta, x, y), landmark (x, y, phi)).
Result<MergePlan> PlanMerge(const LoadedMapState& loaded, int loaded_ref, const Pose2& x_v,
                            const Pose2& L_a, const Eigen::Matrix3d& P_vv,
                            const Eigen::Matrix3d& P_av, const Eigen::Matrix3d& P_aa,
                            const Pose2& z, const Eigen::Matrix3d& Sigma_z);

// PlanMerge applied to a raw state [theta_v, x_v, y_v, L_1..L_n] whose
// landmark `current_ref` is L_a: appends every loaded reference with
// AugmentState; returns the plan's X_M2M1.
Result<Pose2> MergeLoadedMap(const LoadedMapState& loaded, int current_ref, int loaded_ref,
                             const Pose2& z, const Eigen::Matrix3d& Sigma_z, Eigen::VectorXd* X,
                             Eigen::MatrixXd* P);

}  // namespace omnimerge::nav
