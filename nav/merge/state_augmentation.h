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
// transform) and R_i its first-order covariance (see MergeLoadedMap).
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

// Re-expresses the whole state in another frame: the robot pose and every
// landmark are premultiplied by X_NM (new frame N <- old frame M). The
// transform is taken as exact, so P is rotated, not inflated.
void TransformState(const Pose2& X_NM, Eigen::VectorXd* X, Eigen::MatrixXd* P);

// A loaded map: its reference poses (in its own frame M2) and covariance
// (3 n x 3 n, landmark blocks in the same (x, y, phi) layout, no robot part).
struct LoadedMapState {
  std::vector<Pose2> references;  // L_i in M2
  Eigen::MatrixXd covariance;     // 3n x 3n, m^2 / rad^2
};

struct MergeResult {
  Pose2 X_M2M1;                      // the current map frame M1 expressed in the loaded map's frame M2
  std::vector<int> appended_landmarks;  // state indices (landmark numbers) of the loaded references
};

// The whole merge of seed 000 section V. The match says the current
// reference scan `current_ref` (a landmark of the state, frame M1) was seen
// from loaded reference `loaded_ref` at relative pose z = X_{Lj,La} (PSM
// result, covariance Sigma_z). Then:
//   X_M2M1 = L_j * z * L_a^-1;  the state is transformed into M2;
//   each loaded reference i is appended with H_i = x_v^-1 * L_i, i.e.
//   H_i = x_v^-1 * L_a * z^-1 * L_j^-1 * L_i (independent of the frame M2).
// R_i, read as: the covariance of H_i *given the robot pose* (Eq. (17) adds
// the robot's own uncertainty through D_L P_xvxv D_L^T, so R_i must not count
// it again): R_i = J Sigma J^T with J the Jacobian of H_i over
// (L_a, z, L_j, L_i), Sigma their joint covariance: for L_a the Schur
// complement P_aa - P_av P_vv^-1 P_va (L_a conditioned on x_v), Sigma_z, and
// the loaded map's blocks of L_j and L_i with their cross-covariance.
// Afterwards the state holds both maps in frame M2.
Result<MergeResult> MergeLoadedMap(const LoadedMapState& loaded, int current_ref, int loaded_ref,
                                   const Pose2& z, const Eigen::Matrix3d& Sigma_z,
                                   Eigen::VectorXd* X, Eigen::MatrixXd* P);

}  // namespace omnimerge::nav
