#include "nav/slam/ekf_slam.h"

#include "nav/merge/state_augmentation.h"
#include "robot/differential_drive.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <tuple>

namespace omnimerge::nav {
namespace {

// Wheel distances a broken message would not give (not finite, or over 10 m).
bool UsableOdometry(const Odometry& o) {
  return std::isfinite(o.left_m) && std::isfinite(o.right_m) && std::abs(o.left_m) <= 10 &&
         std::abs(o.right_m) <= 10;
}

// Covariance of the inverse pose: J * C * J^T with J = d inv(p) / d p, (x, y, theta).
Eigen::Matrix3d InverseJacobian(const Pose2& p) {
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  Eigen::Matrix3d J;
  J << -c, -s, s * p.x - c * p.y,  //
      s, -c, c * p.x + s * p.y,    //
      0, 0, -1;
  return J;
}

bool FiniteSymmetricPsd3(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) return false;
  Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (m + m.transpose()));
  return llt.info() == Eigen::Success;
}

// Copies the lower triangle of P onto the upper, tile by tile (column-major
// friendly: element by element with mirrored writes it was 3x slower).
void MirrorLower(Eigen::Ref<Eigen::MatrixXd> P) {
  const int n = static_cast<int>(P.rows());
  constexpr int kTile = 64;
  for (int j0 = 0; j0 < n; j0 += kTile) {
    const int j1 = std::min(n, j0 + kTile);
    for (int i0 = j0; i0 < n; i0 += kTile) {
      const int i1 = std::min(n, i0 + kTile);
      for (int i = i0; i < i1; ++i) {
        for (int j = j0; j < std::min(j1, i); ++j) P(j, i) = P(i, j);
      }
    }
  }
}

// Joseph form P - K M^T - M K^T + K S K^T = P - A W^T with A = [K M KS],
// W = [M K -K] (n x 9): one triangular rank-9 product on the lower triangle
// (Eigen's blocked kernel), then mirrored. Memory-bound (bench ekf).
void JosephUpdate(Eigen::Ref<Eigen::MatrixXd> P, const Eigen::MatrixXd& K, const Eigen::MatrixXd& M,
                  const Eigen::Matrix3d& S) {
  const int n = static_cast<int>(P.rows());
  Eigen::MatrixXd A(n, 9), W(n, 9);
  A << K, M, K * S;
  W << M, K, -K;
  P.triangularView<Eigen::Lower>() -= A * W.transpose();
  MirrorLower(P);
  for (int i = 0; i < n; ++i) P(i, i) = std::max(P(i, i), 1e-12);  // guard round-off
}

}  // namespace

Status WheelNoise::Validate() const {
  if (!(wheel_base_m > 0) || !std::isfinite(wheel_base_m)) {
    return InvalidArgument("odometry: wheel_base must be > 0");
  }
  if (!(left_var_per_m >= 0) || !(right_var_per_m >= 0) || !(base_var_per_m >= 0) ||
      !(floor_var >= 0)) {
    return InvalidArgument("odometry: variances must be >= 0");
  }
  return Status::Ok();
}

Status EkfSlamOptions::Validate() const {
  if (lasers.empty() || lasers.size() > 2 || lasers.front().empty() || lasers.back().empty() ||
      (lasers.size() == 2 && lasers[0] == lasers[1])) {
    return InvalidArgument("slam: lasers must name one or two different sensors");
  }
  OM_RETURN_IF_ERROR(odometry.Validate());
  OM_RETURN_IF_ERROR(prep.Validate());
  OM_RETURN_IF_ERROR(psm.Validate());
  if (!(reference_spacing_m > 0) || !(reference_rotation_rad > 0)) {
    return InvalidArgument("slam: reference_spacing and reference_rotation must be > 0");
  }
  if (!(reobserve_radius_m > 0)) return InvalidArgument("slam: reobserve_radius must be > 0");
  if (!(search_gate_sigma >= 0) || !(grid_sigma_threshold_m > 0) || !(grid_step_m > 0) ||
      grid_max_starts < 1 || !(grid_min_overlap >= 0 && grid_min_overlap <= 1)) {
    return InvalidArgument("slam: need search_gate_sigma >= 0, grid_sigma_threshold > 0, "
                           "grid_step > 0, grid_max_starts >= 1, grid_min_overlap in [0, 1]");
  }
  OM_RETURN_IF_ERROR(steps.Validate());
  if (max_matches_per_scan < 1) return InvalidArgument("slam: max_matches_per_scan must be >= 1");
  if (!(update_min_travel_m >= 0) || !(update_min_rotation_rad >= 0)) {
    return InvalidArgument("slam: update_min_travel and update_min_rotation must be >= 0");
  }
  if (!(gate_chi2 > 0) || !(loop_gate_chi2 > 0)) return InvalidArgument("slam: gates must be > 0");
  if (!(max_seen_through > 0 && max_seen_through <= 1)) return InvalidArgument("slam: max_seen_through must be in (0, 1]");
  if (!(pair_max_dt_s > 0)) return InvalidArgument("slam: pair_max_dt must be > 0");
  if (active_max_references < 0) return InvalidArgument("slam: active_max_references must be >= 0");
  OM_RETURN_IF_ERROR(place.Validate());
  OM_RETURN_IF_ERROR(turn_scale.Validate());
  if (place_checks < 1 || place_min_hits < 1 || place_margin < 0 || place_iterations < 1) {
    return InvalidArgument("slam: place_checks, place_min_hits and place_iterations must be >= 1, place_margin >= 0");
  }
  if (!(place_recent_path_m >= 0) || !(place_recent_gate_chi2 > 0)) {
    return InvalidArgument("slam: need place_recent_path >= 0 and place_recent_gate > 0");
  }
  return Status::Ok();
}

EkfSlamOptions LaserLogSlamOptions(bool for_pose_graph) {
  EkfSlamOptions o;
  o.scan_prediction = true;
  o.steps.psm.min_sigma_theta_rad = 0.005;
  // The step selection's weak odometry prior (nav/slam/scan_odometry.h) for
  // the EKF alone, since its place search closes its loops: ACES better on 9
  // of 11 noise draws (0.056-0.124 -> 0.042-0.091 m on the script's five),
  // Intel on 10 of 12, FR079 up to 2 mm worse, MIT 0.0279 -> 0.0281 m
  // (docs/slam.md). Not under the pose graph: no better there, and ACES's
  // first draw 0.0425 -> 0.0479 m.
  o.steps.select_by_odometry = !for_pose_graph;
  o.psm.min_sigma_xy_m = 0.01;
  o.psm.min_sigma_theta_rad = 0.004;
  o.max_matches_per_scan = 3;
  // Compressed updates (header): on the 4050-scan, 2575-reference log of
  // docs/BENCHMARKS.md the EKF took 250 s without, 28 / 19 / 12 / 15 s with
  // 10 / 20 / 40 / 80 references active.
  o.active_max_references = 40;
  o.place_search = o.skip_step_reference = o.unique_loop_reobservations = !for_pose_graph;
  // The free-space re-match of the steps (scan_odometry.h) only under the pose
  // graph: the EKF alone on MIT went 0.0281 -> 0.0664 m (its chained steps
  // drifted 1.12 -> 1.31 m before the big loop, outside what its place search
  // re-observes), though ACES went 0.566 -> 0.402 m mean over 20 draws.
  o.steps.free_space_filter = for_pose_graph;
  // The trusted odometry as the corridor prior of short steps
  // (scan_odometry.h): under the pose graph only; the EKF alone on MIT went
  // 0.0281 -> 0.0388 m with it.
  o.steps.corridor_prior_odometry_below_m = for_pose_graph ? kGraphCorridorPriorOdometryBelowM : 0.0;
  o.keep_scans = for_pose_graph;
  return o;
}

Result<EkfSlam> EkfSlam::Create(const EkfSlamOptions& options) {
  OM_RETURN_IF_ERROR(options.Validate());
  return EkfSlam(options);
}

EkfSlam::EkfSlam(const EkfSlamOptions& options)
    : options_(options), psm_(options.psm), steps_(options.steps), turn_scale_(options.turn_scale) {
  Reserve(3 + 3 * 64);
  x_.setZero();
  P_.setZero();
  ResetActive();
}

void EkfSlam::ResetActive() {
  active_.block = {0};
  active_.block0 = {0};
  active_.slot.assign(refs_.size(), -1);
  active_.P = P_.topLeftCorner<3, 3>();
  active_.Phi = Eigen::Matrix3d::Identity();
  active_.Psi = Eigen::Matrix3d::Zero();
  active_.theta = Eigen::Vector3d::Zero();
}

Eigen::MatrixXd EkfSlam::P0ToA0(int k) const {
  const int n0 = static_cast<int>(active_.block0.size());
  Eigen::MatrixXd X(3 * n0, 3);
  for (int b = 0; b < n0; ++b) X.middleRows<3>(3 * b) = P_.block<3, 3>(active_.block0[b], k);
  return X;
}

int EkfSlam::Activate(int ref) {
  Active& a = active_;
  if (a.slot[ref] >= 0) return a.slot[ref];
  const int k = 3 + 3 * ref;
  const int na = static_cast<int>(a.P.rows()), n0 = static_cast<int>(a.Phi.cols());
  const Pose2 L = landmark_pose(ref);
  const Eigen::Matrix3d Pjj = landmark_covariance(ref);
  const Eigen::MatrixXd X = P0ToA0(k);                   // P0_{A0,j}
  const Eigen::MatrixXd PAj = a.Phi * X;                 // P_{A,j}
  const Eigen::MatrixXd row = -(X.transpose() * a.Psi);  // its row of Phi, 3 x n0 (then I)
  x_.segment<3>(k) << L.x, L.y, L.theta;
  a.P.conservativeResize(na + 3, na + 3);
  a.P.block(0, na, na, 3) = PAj;
  a.P.block(na, 0, 3, na) = PAj.transpose();
  a.P.block<3, 3>(na, na) = 0.5 * (Pjj + Pjj.transpose());
  a.Phi.conservativeResize(na + 3, n0 + 3);
  a.Phi.block(0, n0, na, 3).setZero();
  a.Phi.block(na, 0, 3, n0) = row;
  a.Phi.block<3, 3>(na, n0).setIdentity();
  a.Psi.conservativeResize(n0 + 3, n0 + 3);
  a.Psi.rightCols<3>().setZero();
  a.Psi.bottomRows<3>().setZero();
  a.theta.conservativeResize(n0 + 3);
  a.theta.tail<3>().setZero();
  a.block.push_back(k);
  a.block0.push_back(k);
  a.slot[ref] = na / 3;
  return na / 3;
}

void EkfSlam::ApplyPendingTo(Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> P) const {
  const Active& a = active_;
  const int n = n_, n0 = static_cast<int>(a.Phi.cols());
  // X = P0_{:,A0} with the rows of A zeroed: the B rows of P0_{B,A0}.
  Eigen::MatrixXd X(n, n0);
  for (int b = 0; b < n0 / 3; ++b) X.middleCols<3>(3 * b) = P.middleCols<3>(a.block0[b]);
  for (const int k : a.block) X.middleRows<3>(k).setZero();
  x += X * a.theta;
  const Eigen::MatrixXd Y = X * a.Phi.transpose();  // P_BA (rows of A zero)
  P.triangularView<Eigen::Lower>() -= X * (a.Psi * X.transpose());
  MirrorLower(P);
  for (int b = 0; b < static_cast<int>(a.block.size()); ++b) {
    P.middleCols<3>(a.block[b]) = Y.middleCols<3>(3 * b);
    P.middleRows<3>(a.block[b]) = Y.middleCols<3>(3 * b).transpose();
  }
  for (int b = 0; b < static_cast<int>(a.block.size()); ++b) {
    for (int c = 0; c < static_cast<int>(a.block.size()); ++c) {
      P.block<3, 3>(a.block[b], a.block[c]) = a.P.block<3, 3>(3 * b, 3 * c);
    }
  }
  for (int i = 0; i < n; ++i) P(i, i) = std::max(P(i, i), 1e-12);
  for (int k = 5; k < n; k += 3) x(k) = NormalizeAngle(x(k));
}

void EkfSlam::Flush() {
  ApplyPendingTo(x_.head(n_), P_.topLeftCorner(n_, n_));
  ResetActive();
}

Eigen::MatrixXd EkfSlam::covariance() const {
  Eigen::MatrixXd P = P_.topLeftCorner(n_, n_);
  Eigen::VectorXd x = x_.head(n_);
  if (compressed()) ApplyPendingTo(x, P);
  return P;
}

Eigen::VectorXd EkfSlam::state() const {
  Eigen::VectorXd x = x_.head(n_);
  for (int i = 0; compressed() && i < landmarks(); ++i) {
    const Pose2 L = landmark_pose(i);
    x.segment<3>(3 + 3 * i) << L.x, L.y, L.theta;
  }
  return x;
}

void EkfSlam::Reserve(int n) {
  if (x_.size() >= n) return;
  int cap = std::max<int>(static_cast<int>(x_.size()), 3);
  while (cap < n) cap = 3 + 2 * (cap - 3) + 3;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(cap);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(cap, cap);
  if (x_.size() > 0) {
    x.head(n_) = x_.head(n_);
    P.topLeftCorner(n_, n_) = P_.topLeftCorner(n_, n_);
  }
  x_.swap(x);
  P_.swap(P);
}

Pose2 EkfSlam::robot_pose() const { return {x_(1), x_(2), NormalizeAngle(x_(0))}; }
Eigen::Matrix3d EkfSlam::robot_covariance() const {
  if (compressed()) return active_.P.topLeftCorner<3, 3>();
  return P_.topLeftCorner<3, 3>();
}
Pose2 EkfSlam::landmark_pose(int i) const {
  OM_CHECK(i >= 0 && i < landmarks());
  const int k = 3 + 3 * i;
  Eigen::Vector3d L = x_.segment<3>(k);
  if (compressed() && active_.slot[i] < 0) L += P0ToA0(k).transpose() * active_.theta;
  return {L(0), L(1), NormalizeAngle(L(2))};
}

Eigen::Matrix3d EkfSlam::landmark_covariance(int i) const {
  OM_CHECK(i >= 0 && i < landmarks());
  const int k = 3 + 3 * i;
  if (!compressed()) return P_.block<3, 3>(k, k);
  const Active& a = active_;
  if (const int b = a.slot[i]; b >= 0) return a.P.block<3, 3>(3 * b, 3 * b);
  const Eigen::MatrixXd X = P0ToA0(k);
  return P_.block<3, 3>(k, k) - X.transpose() * a.Psi * X;
}

Eigen::Matrix3d EkfSlam::robot_landmark_covariance(int i) const {
  OM_CHECK(i >= 0 && i < landmarks());
  const int k = 3 + 3 * i;
  if (!compressed()) return P_.block<3, 3>(0, k);
  const Active& a = active_;
  if (const int b = a.slot[i]; b >= 0) return a.P.block<3, 3>(0, 3 * b);
  return a.Phi.topRows<3>() * P0ToA0(k);
}

void EkfSlam::AddOdometry(const Odometry& odometry) {
  if (mode_ == 0 && !undecided_.empty()) {
    undecided_.emplace_back(odometry);
    return;
  }
  AddOdometryDecided(odometry);
}

void EkfSlam::AddOdometryDecided(const Odometry& odometry) {
  if (UsableOdometry(odometry)) {
    const double b = options_.odometry.wheel_base_m;
    X_OB_arrival_ = X_OB_arrival_ * MidHeadingStep(0.5 * (odometry.left_m + odometry.right_m),
                                        (odometry.right_m - odometry.left_m) / b);
    const double dt = marks_.empty() ? 0 : (odometry.stamp - marks_.back().stamp).seconds();
    // A speed from messages under a millisecond apart is not a measurement
    // (map replay joins two references by three messages a microsecond apart).
    const bool rate = dt >= kMinOdometryDtS && dt <= kOdometryExtrapolationS;
    marks_.push_back({odometry.stamp, X_OB_arrival_, rate ? 0.5 * (odometry.left_m + odometry.right_m) / dt : 0,
                      rate ? (odometry.right_m - odometry.left_m) / (b * dt) : 0, rate ? dt : 0});
    if (marks_.size() > kOdometryMarks) marks_.erase(marks_.begin());
  }
  if (held_primary_ || deferred_) {
    held_odometry_.push_back(odometry);
    if (deferred_ && !marks_.empty() && marks_.back().stamp >= deferred_->end) FlushDeferred();
    return;
  }
  AddOdometryNow(odometry);
}

const EkfSlam::OdometryMark* EkfSlam::MarkAfter(Time t) const {
  const auto it = std::lower_bound(marks_.begin(), marks_.end(), t,
                                   [](const OdometryMark& m, Time u) { return m.stamp < u; });
  return it == marks_.end() ? nullptr : &*it;
}

Pose2 EkfSlam::OdometryPoseAt(Time stamp) const {
  if (marks_.empty()) return X_OB_arrival_;
  // The first mark after the stamp; the one before it, if it has the stamp,
  // is the pose (a log whose stamps are printed too coarsely has many).
  const auto after = std::upper_bound(marks_.begin(), marks_.end(), stamp,
                                      [](Time u, const OdometryMark& m) { return u < m.stamp; });
  if (after != marks_.begin() && std::prev(after)->stamp == stamp) return std::prev(after)->X_OB;
  if (after == marks_.end()) {  // after the newest: moved on at its speed, unless that is stale
    const OdometryMark& n = marks_.back();
    const double dt = (stamp - n.stamp).seconds();
    if (!(dt <= kOdometryExtrapolationS)) return X_OB_arrival_;
    return X_OB_arrival_ * MidHeadingStep(n.speed_mps * dt, n.turn_radps * dt);
  }
  // Inside a message's step: moved back from its end at the rates there.
  const double dt = (after->stamp - stamp).seconds();
  if (!(dt <= kOdometryExtrapolationS)) return after->X_OB;
  return after->X_OB * OdometryRates(stamp, stamp, stamp).X_BBt(dt).Inverse();
}

std::optional<ScanMotion> EkfSlam::RatesFromPoses(Time from, Time to, Time at) const {
  // The marks from the last one at or before half a span before `from` (or
  // the oldest kept, where that is no later than `from`) to the first at or
  // after half a span after `to` (or the newest, where that is no earlier
  // than `to`), every step between with its rates.
  if (marks_.empty() || marks_.front().stamp > from || marks_.back().stamp < to) return std::nullopt;
  const Duration pad = Duration::FromSeconds(0.5 * (to - from).seconds());
  const auto after = std::upper_bound(marks_.begin(), marks_.end(), from - pad,
                                      [](Time u, const OdometryMark& m) { return u < m.stamp; });
  const ptrdiff_t first = after == marks_.begin() ? 0 : (after - marks_.begin()) - 1;
  const OdometryMark* last = MarkAfter(to + pad);
  if (last == nullptr) last = &marks_.back();
  // Points; marks on one stamp (a log printed coarsely) can put `last` before `first`.
  const ptrdiff_t n = (last - marks_.data()) + 1 - first;
  if (n < kMinPoseFitSteps + 1) return std::nullopt;
  // Distance along the path and heading at each mark, from the first, fitted
  // as c0 + c1 tau + c2 tau^2 / 2 in tau = the mark's time after `at`.
  Eigen::MatrixX3d A(n, 3);
  Eigen::MatrixX2d y(n, 2);
  double s = 0, theta = 0;  // m, rad
  for (ptrdiff_t j = 0; j < n; ++j) {
    const OdometryMark& m = marks_[first + j];
    if (j > 0) {
      if (m.step_s <= 0) return std::nullopt;
      s += m.speed_mps * m.step_s;
      theta += m.turn_radps * m.step_s;
    }
    const double tau = (m.stamp - at).seconds();
    A.row(j) << 1, tau, 0.5 * tau * tau;
    y.row(j) << s, theta;
  }
  const Eigen::Matrix<double, 3, 2> c = A.colPivHouseholderQr().solve(y);
  ScanMotion motion{Pose2::Identity(), c(1, 0), c(1, 1), c(2, 0), c(2, 1)};
  if (!motion.Finite()) return std::nullopt;
  return motion;
}

ScanMotion EkfSlam::OdometryRates(Time from, Time to, Time at) const {
  if (auto fit = RatesFromPoses(from, to, at)) return *fit;
  const Time select = from + Duration::FromSeconds(0.5 * (to - from).seconds());
  // The step that holds `select`, else the newest (0 when stale).
  const OdometryMark* m = MarkAfter(select);
  const bool inside = m != nullptr;
  if (!m && !marks_.empty() && (select - marks_.back().stamp).seconds() <= kOdometryExtrapolationS) m = &marks_.back();
  ScanMotion motion{Pose2::Identity(), m ? m->speed_mps : 0, m ? m->turn_radps : 0};
  if (!inside || m->step_s <= 0) return motion;
  // The rates' line: through m's step and its neighbour on the side of
  // `select` where that has arrived, else the other (the header, "Two lasers").
  const auto centre = [](const OdometryMark& k) { return k.stamp - Duration::FromSeconds(0.5 * k.step_s); };
  const size_t i = m - marks_.data();
  const bool has_next = i + 1 < marks_.size(), has_previous = i > 0;
  if (!has_next && !has_previous) return motion;
  const bool next = has_next && (select > centre(*m) || !has_previous);
  const OdometryMark& n = marks_[next ? i + 1 : i - 1];
  const double gap = (centre(n) - centre(*m)).seconds();
  if (n.step_s <= 0 || !(std::abs(gap) >= kMinOdometryDtS)) return motion;
  motion.accel_mps2 = (n.speed_mps - m->speed_mps) / gap;
  motion.turn_accel_radps2 = (n.turn_radps - m->turn_radps) / gap;
  const double back = (centre(*m) - at).seconds();  // from `at` to m's middle
  motion.speed_mps = m->speed_mps - motion.accel_mps2 * back;
  motion.turn_radps = m->turn_radps - motion.turn_accel_radps2 * back;
  return motion;
}

double EkfSlam::TurnScale() const {
  return options_.calibrate_turn_scale && turn_scale_.calibrated() ? turn_scale_.scale() : 1.0;
}

Pose2 EkfSlam::CalibratedTurn(const Pose2& X_B1B2) const {
  return {X_B1B2.x, X_B1B2.y, TurnScale() * X_B1B2.theta};
}

ScanMotion EkfSlam::MotionOf(const LaserScan& scan, const Pose2& X_OB) const {
  // The rates about the sweep's middle, at the stamp.
  const double sweep = scan.ranges.empty() ? 0 : scan.BeamTime(scan.ranges.size() - 1);
  ScanMotion motion = OdometryRates(scan.stamp, scan.stamp + Duration::FromSeconds(sweep), scan.stamp);
  motion.turn_radps *= TurnScale();
  motion.turn_accel_radps2 *= TurnScale();
  // (X_OB_ and the pose at a stamp on the newest message are the same sums:
  // their difference is rounding, which PrepareScan takes as no motion.)
  motion.X_BB0 = CalibratedTurn(X_OB_.Between(X_OB));
  return motion;
}

void EkfSlam::AddOdometryNow(const Odometry& odometry) {
  ++stats_.odometry;
  if (!UsableOdometry(odometry)) {
    ++stats_.scans_ignored;  // a broken odometry message: skipped, never fused
    return;
  }
  if (options_.scan_prediction) {
    TrackOdometry(odometry.left_m, odometry.right_m);
  } else {
    Predict(odometry.left_m, odometry.right_m);
  }
}

void EkfSlam::PredictStep(const Pose2& u, const Eigen::Matrix3d& C) {
  if (!u.IsFinite() || !C.allFinite()) return;
  const double th = x_(0), c = std::cos(th), s = std::sin(th);
  // F = d(theta, x, y)' / d(theta, x, y); G = d(theta, x, y)' / d(u_x, u_y, u_theta).
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(1, 0) = -s * u.x - c * u.y;
  F(2, 0) = c * u.x - s * u.y;
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G(0, 2) = 1;
  G(1, 0) = c;
  G(1, 1) = -s;
  G(2, 0) = s;
  G(2, 1) = c;
  x_(0) = NormalizeAngle(th + u.theta);
  x_(1) += c * u.x - s * u.y;
  x_(2) += s * u.x + c * u.y;
  PropagateRobot(F, G * C * G.transpose());
  travel_since_update_ += std::hypot(u.x, u.y);
  turn_since_update_ += std::abs(u.theta);
}

void EkfSlam::Predict(double dl, double dr) {
  if (!std::isfinite(dl) || !std::isfinite(dr)) return;
  const WheelNoise& w = options_.odometry;
  const double b = w.wheel_base_m;
  const double ds = 0.5 * (dl + dr), dth = (dr - dl) / b;
  const double th = x_(0), thm = th + 0.5 * dth;
  const double cm = std::cos(thm), sm = std::sin(thm);
  // F = d(theta, x, y)' / d(theta, x, y).
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(1, 0) = -ds * sm;
  F(2, 0) = ds * cm;
  // G = d(theta, x, y)' / d(left, right, wheel base).
  const double dth_dl = -1 / b, dth_dr = 1 / b, dth_db = -(dr - dl) / (b * b);
  Eigen::Matrix3d G;
  G(0, 0) = dth_dl;
  G(0, 1) = dth_dr;
  G(0, 2) = dth_db;
  G(1, 0) = 0.5 * cm - ds * sm * 0.5 * dth_dl;
  G(1, 1) = 0.5 * cm - ds * sm * 0.5 * dth_dr;
  G(1, 2) = -ds * sm * 0.5 * dth_db;
  G(2, 0) = 0.5 * sm + ds * cm * 0.5 * dth_dl;
  G(2, 1) = 0.5 * sm + ds * cm * 0.5 * dth_dr;
  G(2, 2) = ds * cm * 0.5 * dth_db;
  const Eigen::Vector3d q(w.left_var_per_m * std::abs(dl) + w.floor_var,
                          w.right_var_per_m * std::abs(dr) + w.floor_var,
                          w.base_var_per_m * std::abs(ds) + w.floor_var);
  x_(0) = NormalizeAngle(th + dth);
  x_(1) += ds * cm;
  x_(2) += ds * sm;
  PropagateRobot(F, G * q.asDiagonal() * G.transpose());
  travel_since_update_ += std::abs(ds);
  turn_since_update_ += std::abs(dth);
  TrackOdometry(dl, dr);
}

Eigen::Ref<Eigen::MatrixXd> EkfSlam::WorkingCovariance(int extra) {
  if (compressed()) return active_.P;
  return P_.topLeftCorner(n_ + extra, n_ + extra);
}

void EkfSlam::PropagateRobot(const Eigen::Matrix3d& F, const Eigen::Matrix3d& Q) {
  // With compressed updates the robot's cross terms with B live in Phi.
  Eigen::Ref<Eigen::MatrixXd> P = WorkingCovariance();
  const int m = static_cast<int>(P.rows()) - 3;
  P.topLeftCorner<3, 3>() = F * P.topLeftCorner<3, 3>() * F.transpose() + Q;
  if (m > 0) {
    P.block(0, 3, 3, m) = F * P.block(0, 3, 3, m);
    P.block(3, 0, m, 3) = P.block(0, 3, 3, m).transpose();
  }
  P.topLeftCorner<3, 3>() = 0.5 * (P.topLeftCorner<3, 3>() + P.topLeftCorner<3, 3>().transpose()).eval();
  if (compressed()) active_.Phi.topRows<3>() = F * active_.Phi.topRows<3>();
}

void EkfSlam::TrackOdometry(double dl, double dr) {
  if (!std::isfinite(dl) || !std::isfinite(dr)) return;
  const WheelNoise& w = options_.odometry;
  const double b = w.wheel_base_m;
  const double ds = 0.5 * (dl + dr), dth = (dr - dl) / b;
  const double dth_dl = -1 / b, dth_dr = 1 / b, dth_db = -(dr - dl) / (b * b);
  const Eigen::Vector3d q(w.left_var_per_m * std::abs(dl) + w.floor_var,
                          w.right_var_per_m * std::abs(dr) + w.floor_var,
                          w.base_var_per_m * std::abs(ds) + w.floor_var);
  // Odometry frame pose and the step covariance since the last node, for the graph.
  const Pose2 step = MidHeadingStep(ds, dth);
  Eigen::Matrix3d Gl;  // d(step x, y, theta) / d(left, right, base)
  {
    const double c = std::cos(0.5 * dth), s = std::sin(0.5 * dth);
    for (int k = 0; k < 3; ++k) {
      const double dds = k < 2 ? 0.5 : 0.0;
      const double ddth = k == 0 ? dth_dl : k == 1 ? dth_dr : dth_db;
      Gl(0, k) = dds * c - ds * s * 0.5 * ddth;
      Gl(1, k) = dds * s + ds * c * 0.5 * ddth;
      Gl(2, k) = ddth;
    }
  }
  const Pose2 rel = X_OB_last_node_.Between(X_OB_);
  const double c = std::cos(rel.theta), s = std::sin(rel.theta);
  Eigen::Matrix3d J1 = Eigen::Matrix3d::Identity();
  J1(0, 2) = -s * step.x - c * step.y;
  J1(1, 2) = c * step.x - s * step.y;
  Eigen::Matrix3d J2;
  J2 << c, -s, 0, s, c, 0, 0, 0, 1;
  odom_cov_since_node_ = J1 * odom_cov_since_node_ * J1.transpose() +
                         J2 * Gl * q.asDiagonal() * Gl.transpose() * J2.transpose();
  X_OB_ = X_OB_ * step;
}

bool EkfSlam::Update(int ref, const Pose2& z, const Eigen::Matrix3d& R, double gate, int iterations,
                     bool trust_measurement) {
  if (ref < 0 || ref >= landmarks() || !z.IsFinite() || !FiniteSymmetricPsd3(R) || iterations < 1) return false;
  if (compressed()) Activate(ref);  // its mean in x_ is current from here on
  const int k = 3 + 3 * ref;
  // With compressed updates on P_AA (header), the reference at offset p there.
  const bool comp = compressed();
  const int p = comp ? 3 * active_.slot[ref] : k;
  Eigen::Ref<Eigen::MatrixXd> P = WorkingCovariance();
  // Linearisation point (robot, reference): the prior, then each iterate.
  Eigen::Matrix<double, 6, 1> x0, xi;
  x0 << x_.head<3>(), x_.segment<3>(k);
  xi = x0;
  Eigen::MatrixXd M;
  Eigen::Matrix3d S, Hv, HL;  // H = [Hv (theta, x, y) | HL (x_L, y_L, phi_L)]
  Eigen::Vector3d nu;
  Eigen::LLT<Eigen::Matrix3d> llt;
  Eigen::Matrix3d Rw = R;
  for (int it = 0; it < iterations; ++it) {
    const double th = xi(0), c = std::cos(th), s = std::sin(th);
    const double dx = xi(3) - xi(1), dy = xi(4) - xi(2);
    const Eigen::Vector3d h(dx * c + dy * s, -dx * s + dy * c, xi(5) - th);
    Hv << -dx * s + dy * c, -c, -s,  //
        -dx * c - dy * s, s, -c,      //
        -1, 0, 0;
    HL << c, s, 0,  //
        -s, c, 0,   //
        0, 0, 1;
    // Iterated EKF: nu = z - h(xi) - H (x0 - xi); the plain EKF at it = 0.
    Eigen::Matrix<double, 6, 1> back = x0 - xi;
    back(0) = NormalizeAngle(back(0));
    back(5) = NormalizeAngle(back(5));
    nu = Eigen::Vector3d(z.x - h(0), z.y - h(1), NormalizeAngle(z.theta - h(2))) -
         Hv * back.head<3>() - HL * back.tail<3>();
    // M = P H^T, from six columns of P.
    M = P.leftCols<3>() * Hv.transpose() + P.middleCols<3>(p) * HL.transpose();
    S = Hv * M.topRows<3>() + HL * M.middleRows<3>(p) + Rw;
    S = 0.5 * (S + S.transpose()).eval();
    llt.compute(S);
    if (llt.info() != Eigen::Success) return false;
    if (it == 0) {
      const double d2 = nu.dot(llt.solve(nu));
      if (!std::isfinite(d2) || d2 > gate) return false;
      if (trust_measurement && d2 > options_.gate_chi2) {
        // The prior disagrees beyond its own confidence (header): the
        // measurement's covariance shrinks so that the update satisfies it.
        Rw = R * (options_.gate_chi2 / d2);
        S += Rw - R;
        llt.compute(S);
        if (llt.info() != Eigen::Success) return false;
      }
    }
    if (it + 1 == iterations) break;
    Eigen::Matrix<double, 6, 3> M6;
    M6 << M.topRows<3>(), M.middleRows<3>(p);
    const Eigen::Matrix<double, 6, 1> next = x0 + M6 * llt.solve(nu);
    if (!next.allFinite()) return false;
    const bool converged = (next - xi).head<5>().norm() < 1e-6 && std::abs(NormalizeAngle(next(5) - xi(5))) < 1e-6;
    xi = next;
    if (converged) iterations = it + 2;  // one more pass relinearises at the converged point
  }
  const Eigen::MatrixXd K = llt.solve(M.transpose()).transpose();  // rows of P x 3
  const Eigen::VectorXd dxs = K * nu;
  if (!dxs.allFinite() || !K.allFinite()) return false;
  if (comp) {
    // The pending terms, with Phi before this update (header).
    Active& a = active_;
    const Eigen::MatrixXd HPhi = Hv * a.Phi.topRows<3>() + HL * a.Phi.middleRows<3>(p);  // 3 x |A0|
    const Eigen::MatrixXd SiHPhi = llt.solve(HPhi);
    a.theta += SiHPhi.transpose() * nu;
    a.Psi += HPhi.transpose() * SiHPhi;
    a.Phi -= K * HPhi;
    for (int b = 0; b < static_cast<int>(a.block.size()); ++b) x_.segment<3>(a.block[b]) += dxs.segment<3>(3 * b);
  } else {
    x_.head(n_) += dxs;
  }
  x_(0) = NormalizeAngle(x_(0));
  for (int i = 0; i < landmarks(); ++i) x_(3 + 3 * i + 2) = NormalizeAngle(x_(3 + 3 * i + 2));
  JosephUpdate(P, K, M, S);
  FlushIfFull();
  return true;
}

int EkfSlam::AppendLandmark(const Pose2& z, const Eigen::Matrix3d& R, ReferenceScan scan) {
  const int i = landmarks();
  const int k = n_;
  Reserve(n_ + 3);
  // L = X_v (+) z; D_L = dL / d(theta, x, y), Dz = dL / dz (nav/merge/state_augmentation.h).
  const Eigen::Vector3d x_v = x_.head<3>(), H(z.x, z.y, z.theta);
  const Eigen::Matrix3d D = InitJacobianRobot(x_v, H), Dz = InitJacobianMeasurement(x_v, H);
  x_.segment<3>(k) = InitLandmark(x_v, H);
  if (compressed()) {  // joins A: its cross terms with B through Phi (header)
    Active& a = active_;
    const int na = static_cast<int>(a.P.rows());
    a.P.conservativeResize(na + 3, na + 3);
    a.Phi.conservativeResize(na + 3, Eigen::NoChange);
    a.Phi.bottomRows<3>() = D * a.Phi.topRows<3>();
    a.block.push_back(k);
    a.slot.push_back(na / 3);
  }
  Eigen::Ref<Eigen::MatrixXd> P = WorkingCovariance(3);
  const int m = static_cast<int>(P.rows()) - 3;  // the new block
  // Eq. (15): cross terms D_L P_xv*, Eq. (17): the new block.
  P.block(m, 0, 3, m) = D * P.topLeftCorner(3, m);
  P.block(0, m, m, 3) = P.block(m, 0, 3, m).transpose();
  const Eigen::Matrix3d Pnew = D * P.topLeftCorner<3, 3>() * D.transpose() + Dz * R * Dz.transpose();
  P.block<3, 3>(m, m) = 0.5 * (Pnew + Pnew.transpose());
  n_ += 3;
  scan.index = i;
  refs_.push_back(std::move(scan));
  FlushIfFull();
  return i;
}

void EkfSlam::FlushIfFull() {
  if (compressed() && static_cast<int>(active_.block.size()) - 1 > options_.active_max_references) Flush();
}

void EkfSlam::AddLoopClosureCandidate(int reference, int current, const Pose2& X_RjRc) {
  pending_loops_.push_back({reference, current, X_RjRc});
}

bool EkfSlam::RefusedAsAlias(int r, const PolarScan& scan, const PsmMatch& m, bool unique) {
  if (!unique) return false;
  ++stats_.matches_checked;
  const auto match_from = [&](const Pose2& start) -> std::optional<ScanStep> {
    const PsmMatch other = psm_.Match(refs_[r].scan, scan, start);
    if (!other.ok()) return std::nullopt;
    return StepFromMatch(other);
  };
  if (PlaceRivals(match_from, StepFromMatch(m), options_.place).empty()) return false;
  ++stats_.matches_ambiguous;
  return true;
}

bool EkfSlam::SeesThrough(int r, const PolarScan& scan, const Pose2& X_RB) {
  const ScanOdometryOptions& so = options_.steps;
  if (SeenThroughFraction(refs_[r].scan, scan, X_RB, so.free_space_margin_m, so.free_space_margin_rel) <=
      options_.max_seen_through) {
    return false;
  }
  ++stats_.matches_seen_through;
  return true;
}

bool EkfSlam::TryObserve(int r, const PolarScan& scan, const Pose2& guess_RB, double gate,
                         std::string* why, int iterations, bool trust_measurement, bool unique) {
  ++stats_.matches_tried;
  const PsmMatch m = psm_.Match(refs_[r].scan, scan, guess_RB);
  if (!m.ok()) {
    ++stats_.match_failures[PsmOutcomeName(m.outcome)];
    if (why) *why = m.why;
    return false;
  }
  if (RefusedAsAlias(r, scan, m, unique)) {
    if (why) *why = "another pose fits about as well (an alias)";
    return false;
  }
  if (SeesThrough(r, scan, m.X_RC)) {
    if (why) *why = "the two scans see through each other";
    return false;
  }
  // z = pose of the reference in the robot frame = X_RB^-1.
  const Pose2 z = m.X_RC.Inverse();
  const Eigen::Matrix3d J = InverseJacobian(m.X_RC);
  const Eigen::Matrix3d R = J * m.covariance * J.transpose();
  if (!Update(r, z, R, gate, iterations, trust_measurement)) {
    ++stats_.matches_gated;
    if (why) *why = "innovation failed the chi-square gate";
    return false;
  }
  ++stats_.matches_ok;
  observations_.push_back({static_cast<int>(nodes_.size()), r, m.X_RC, m.covariance});
  return true;
}

void EkfSlam::PredictRelative(int r, Eigen::Vector2d* h_xy, Eigen::Matrix2d* S_xy,
                              bool upper_bound) const {
  const int k = 3 + 3 * r;
  const double th = x_(0), c = std::cos(th), s = std::sin(th);
  const Pose2 L = landmark_pose(r);
  const double dx = L.x - x_(1), dy = L.y - x_(2);
  *h_xy = Eigen::Vector2d(dx * c + dy * s, -dx * s + dy * c);
  // Rows x, y of Eq. (2)'s H over (theta, x, y) and (x_L, y_L).
  Eigen::Matrix<double, 2, 3> Hv;
  Hv << -dx * s + dy * c, -c, -s,  //
      -dx * c - dy * s, s, -c;
  Eigen::Matrix2d HL;
  HL << c, s, -s, c;
  const Eigen::Matrix3d Pvv = robot_covariance();
  if (upper_bound && compressed() && active_.slot[r] < 0) {
    // Var(a + b) <= 2 Var(a) + 2 Var(b), and P_LL <= P0_LL (header).
    *S_xy = 2 * (Hv * Pvv * Hv.transpose() + HL * P_.block<2, 2>(k, k) * HL.transpose());
    return;
  }
  const Eigen::Matrix<double, 3, 2> Pvl = robot_landmark_covariance(r).leftCols<2>();
  const Eigen::Matrix2d Pll = landmark_covariance(r).topLeftCorner<2, 2>();
  const Eigen::Matrix2d cross = Hv * Pvl * HL.transpose();
  *S_xy = Hv * Pvv * Hv.transpose() + cross + cross.transpose() + HL * Pll * HL.transpose();
}

bool EkfSlam::TryObserveGrid(int r, const PolarScan& scan, const Pose2& guess,
                             const Eigen::Matrix2d& S_R, double gate, bool unique) {
  ++stats_.grid_searches;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (S_R + S_R.transpose()));
  const Eigen::Vector2d sd = es.eigenvalues().cwiseMax(0).cwiseSqrt() * options_.search_gate_sigma;
  int ka = static_cast<int>(std::floor(sd(1) / options_.grid_step_m));
  int kb = static_cast<int>(std::floor(sd(0) / options_.grid_step_m));
  double step = options_.grid_step_m;
  while ((2 * ka + 1) * (2 * kb + 1) > options_.grid_max_starts) {  // thin to fit
    step *= 1.25;
    ka = static_cast<int>(std::floor(sd(1) / step));
    kb = static_cast<int>(std::floor(sd(0) / step));
  }
  std::optional<PsmMatch> best;
  for (int a = -ka; a <= ka; ++a) {
    for (int b = -kb; b <= kb; ++b) {
      const Eigen::Vector2d off = es.eigenvectors().col(1) * (a * step) + es.eigenvectors().col(0) * (b * step);
      const Pose2 g{guess.x + off.x(), guess.y + off.y(), guess.theta};
      ++stats_.matches_tried;
      PsmMatch m = psm_.Match(refs_[r].scan, scan, g);
      if (!m.ok()) {
        ++stats_.match_failures[PsmOutcomeName(m.outcome)];
        continue;
      }
      // From far starts PSM also converges to aliases (a corridor's other
      // end); they overlap the reference less than the true pose does.
      if (m.overlap < options_.grid_min_overlap) continue;
      if (!best || m.overlap > best->overlap + 0.02 ||
          (m.overlap > best->overlap - 0.02 && m.mean_residual_m < best->mean_residual_m)) {
        best = std::move(m);
      }
    }
  }
  if (!best) return false;
  if (RefusedAsAlias(r, scan, *best, unique) || SeesThrough(r, scan, best->X_RC)) return false;
  const Pose2 z = best->X_RC.Inverse();
  const Eigen::Matrix3d J = InverseJacobian(best->X_RC);
  if (!Update(r, z, J * best->covariance * J.transpose(), gate)) {
    ++stats_.matches_gated;
    return false;
  }
  ++stats_.matches_ok;
  observations_.push_back({static_cast<int>(nodes_.size()), r, best->X_RC, best->covariance});
  return true;
}

void EkfSlam::ProcessScan(Time stamp, const PolarScan& scan) {
  ++stats_.scans;
  const int node = static_cast<int>(nodes_.size());
  // Path travelled: the predicted step's length (wheel odometry, or the
  // scan-matched step with scan_prediction: a log without odometry travels too).
  double step_m = TranslationDistance(X_OB_last_node_, X_OB_);
  if (options_.scan_prediction) {
    if (last_scan_) {
      Eigen::Matrix3d oc = odom_cov_since_node_;
      oc.diagonal().array() += 1e-6;
      const ScanStep st = steps_.Step(*last_scan_, scan, X_OB_last_node_.Between(X_OB_), oc);
      if (!st.matched) ++stats_.step_fallbacks;
      if (st.bridged) ++stats_.step_bridges;
      if (st.sparse) ++stats_.step_sparse;
      if (st.matched && !st.bridged && !st.sparse) {
        turn_scale_.Add(X_OB_last_node_.Between(X_OB_).theta, st.X_PC.theta);
      } else {
        turn_scale_.Break();
      }
      stats_.turn_scale = turn_scale_.scale();
      stats_.turn_scale_chunks = turn_scale_.samples();
      PredictStep(st.X_PC, st.covariance);
      step_m = TranslationDistance(st.X_PC, Pose2::Identity());
    }
    last_scan_ = scan;
  }
  path_m_ += step_m;
  // Caller-supplied loop closures first (they may move the robot a lot).
  for (const PendingLoop& p : pending_loops_) {
    LoopClosureAttempt a{p.reference, node, false, ""};
    if (p.reference < 0 || p.reference >= landmarks()) {
      a.why = "no reference " + std::to_string(p.reference);
    } else if (p.current < 0 || p.current >= landmarks()) {
      a.why = "no current reference " + std::to_string(p.current);
    } else if (!p.X_RjRc.IsFinite()) {
      a.why = "the candidate's pose is not finite";
    } else {
      const Pose2 guess = p.X_RjRc * landmark_pose(p.current).Between(robot_pose());
      a.accepted = TryObserve(p.reference, scan, guess, options_.loop_gate_chi2, &a.why);
    }
    loops_.push_back(a);
  }
  pending_loops_.clear();

  const bool update_now = landmarks() == 0 || options_.update_min_travel_m <= 0 ||
                          travel_since_update_ >= options_.update_min_travel_m ||
                          turn_since_update_ >= options_.update_min_rotation_rad;
  double nearest_matched = std::numeric_limits<double>::infinity();
  double nearest_turn = 0;
  int anchor = nodes_.empty() ? -1 : nodes_.back().anchor;
  if (update_now && landmarks() > 0) {
    // References the robot may be within matching range of, given the
    // covariance (header); nearest in sigmas first, the newest always first.
    std::vector<std::tuple<double, int, Eigen::Matrix2d>> cand;
    const int newest = landmarks() - 1;
    for (int i = 0; i < landmarks(); ++i) {
      // Its match would be the step the prediction already used (header).
      if (options_.scan_prediction && options_.skip_step_reference && i == newest && refs_[i].node == node - 1) {
        continue;
      }
      // A passive reference (compressed updates) is first tried against a
      // bound of S, which rules most of them out without their terms.
      const bool bound_first = compressed() && active_.slot[i] < 0 && i != newest;
      for (const bool bound : {true, false}) {
        if (bound && !bound_first) continue;
        Eigen::Vector2d h;
        Eigen::Matrix2d S;
        PredictRelative(i, &h, &S, bound);
        const double d = h.norm();
        const double beyond = std::max(0.0, d - options_.reobserve_radius_m);
        const Eigen::Vector2d u = d > 1e-9 ? Eigen::Vector2d(h / d) : Eigen::Vector2d(1, 0);
        const double sd = std::sqrt(std::max(u.dot(S * u), 1e-12));
        const double k = beyond / sd;
        const bool candidate = i == newest || beyond <= 0 || k <= options_.search_gate_sigma;
        if (!candidate) break;
        if (!bound) cand.emplace_back(i == newest ? -1.0 : k + d * 1e-6, i, S);
      }
    }
    std::sort(cand.begin(), cand.end(),
              [](const auto& a, const auto& b) { return std::get<0>(a) < std::get<0>(b); });
    int tried = 0;
    for (const auto& [key, i, S] : cand) {
      if (tried >= options_.max_matches_per_scan) break;
      ++tried;
      const Pose2 guess = landmark_pose(i).Between(robot_pose());
      // S is of the reference's position in the robot frame; the start grid
      // moves the robot in the reference frame: rotate by the relative heading.
      const double c = std::cos(guess.theta), sn = std::sin(guess.theta);
      Eigen::Matrix2d Rr;
      Rr << c, -sn, sn, c;
      const Eigen::Matrix2d S_R = Rr * S * Rr.transpose();
      const double big = std::sqrt(std::max(S_R.eigenvalues().real().maxCoeff(), 0.0));
      // A loop whose gate admits an alias ambiguity_m away (header).
      const double amb = options_.place.ambiguity_m;
      const bool unique = options_.unique_loop_reobservations &&
                          path_m_ - refs_[i].path_m >= options_.place.min_path_m &&
                          amb * amb < options_.gate_chi2 * big * big;
      bool ok = TryObserve(i, scan, guess, options_.gate_chi2, nullptr, 1, false, unique);
      if (!ok && options_.search_gate_sigma > 0 && big > options_.grid_sigma_threshold_m) {
        ok = TryObserveGrid(i, scan, guess, S_R, options_.gate_chi2, unique);
      }
      if (ok) {
        const Pose2 rel = landmark_pose(i).Between(robot_pose());
        const double dist = std::hypot(rel.x, rel.y);
        if (dist < nearest_matched) {
          nearest_matched = dist;
          anchor = i;
          nearest_turn = std::abs(rel.theta);
        }
      }
    }
    travel_since_update_ = 0;
    turn_since_update_ = 0;
  }
  // A new reference scan when far (or turned) from every matched one; when
  // nothing matched, when far (or turned) from the newest.
  bool create = landmarks() == 0;
  if (!create && update_now) {
    if (std::isfinite(nearest_matched)) {
      create = nearest_matched >= options_.reference_spacing_m ||
               nearest_turn >= options_.reference_rotation_rad;
    } else {
      const Pose2 rel = landmark_pose(landmarks() - 1).Between(robot_pose());
      create = std::hypot(rel.x, rel.y) >= options_.reference_spacing_m ||
               std::abs(rel.theta) >= options_.reference_rotation_rad;
    }
  }
  if (create) {
    ReferenceScan ref;
    ref.stamp = stamp;
    ref.node = node;
    ref.scan = scan;
    ref.path_m = path_m_;
    anchor = AppendLandmark(Pose2::Identity(), Eigen::Matrix3d::Identity() * 1e-10, std::move(ref));
    if (options_.place_search) SearchPlaces(anchor, scan);
  }
  ScanNode sn;
  sn.anchor = anchor;
  if (anchor >= 0) sn.X_RB = landmark_pose(anchor).Between(robot_pose());
  sn.stamp = stamp;
  sn.X_MB = robot_pose();
  sn.X_OB = X_OB_;
  sn.odom_cov = odom_cov_since_node_;
  if (options_.keep_scans) sn.scan = scan;
  nodes_.push_back(std::move(sn));
  X_OB_last_node_ = X_OB_;
  odom_cov_since_node_.setZero();
}

void EkfSlam::SearchPlaces(int q, const PolarScan& scan) {
  const EkfSlamOptions& o = options_;
  while (signatures_.size() < refs_.size()) {
    signatures_.push_back(MakeScanSignature(refs_[signatures_.size()].scan, o.place.signature));
  }
  const Pose2 X_MB = robot_pose();
  // The pending hypotheses first: PSM of this scan against the old reference
  // nearest where each alternative puts the robot; a hit when it lands there.
  std::optional<std::pair<int, Pose2>> accept;  // reference, X_RB
  for (PlaceHypothesis& h : places_pending_) {
    ++h.checks;
    std::vector<std::optional<std::pair<int, Pose2>>> landed(h.X_jq.size());
    for (size_t a = 0; a < h.X_jq.size(); ++a) {
      const Pose2 X_MB_pred = landmark_pose(h.j) * h.X_jq[a] * landmark_pose(h.q).Between(X_MB);
      int k = -1;
      double nearest = o.reobserve_radius_m;
      for (int c = std::max(0, h.j - kPlaceNeighbours); c <= std::min(q - 1, h.j + kPlaceNeighbours); ++c) {
        // Old ground only: a recent reference near the robot proves nothing.
        if (refs_[q].path_m - refs_[c].path_m < o.place.min_path_m) continue;
        const double d = TranslationDistance(landmark_pose(c), X_MB_pred);
        if (d < nearest) nearest = d, k = c;
      }
      if (k < 0) continue;
      const Pose2 predicted = landmark_pose(k).Between(X_MB_pred);
      const std::optional<ScanStep> m = steps_.MatchFrom(refs_[k].scan, scan, predicted);
      if (m && m->overlap >= o.grid_min_overlap && PlacesAgree(m->X_PC, predicted, 0, o.place)) {
        ++h.hits[a];
        landed[a] = {k, m->X_PC};
      }
    }
    const size_t best = std::max_element(h.hits.begin(), h.hits.end()) - h.hits.begin();
    int second = 0;
    for (size_t a = 0; a < h.hits.size(); ++a) {
      if (a != best) second = std::max(second, h.hits[a]);
    }
    const int margin = h.X_jq.size() > 1 ? o.place_margin : 0;
    if (!accept && landed[best] && h.hits[best] >= o.place_min_hits && h.hits[best] >= second + margin) {
      accept = landed[best];
    }
  }
  if (accept) {
    // The state moves: what is still pending was predicted from the old one.
    places_pending_.clear();
    LoopClosureAttempt a{accept->first, static_cast<int>(nodes_.size()), false, ""};
    // PSM once more from the landed pose (it converges at once): the check
    // ran the step matcher, the observation needs the observation floors.
    // Right after an accepted closure, one that moves the robot far again is an alias (header).
    const bool recent = path_m_ - last_place_path_m_ < o.place_recent_path_m;
    const double gate = recent ? std::min(o.place_recent_gate_chi2, o.loop_gate_chi2) : o.loop_gate_chi2;
    a.accepted = TryObserve(accept->first, scan, accept->second, gate, &a.why, o.place_iterations,
                            /*trust_measurement=*/true);
    if (a.accepted) last_place_path_m_ = path_m_;
    loops_.push_back(a);
    ++stats_.place_closures;
    return;
  }
  std::erase_if(places_pending_, [&](const PlaceHypothesis& h) { return h.checks >= o.place_checks; });

  // New hypotheses from this reference's signature.
  const double path_q = refs_[q].path_m;
  std::vector<std::tuple<double, int, double>> cand;  // (signature distance, reference, heading)
  for (int j = 0; j < q; ++j) {
    if (path_q - refs_[j].path_m < o.place.min_path_m) continue;  // NaN (appended): a candidate
    const SignatureMatch m = CompareSignatures(signatures_[j], signatures_[q], o.place.signature);
    cand.emplace_back(m.distance_m, j, m.theta_rad);
  }
  for (const auto& [distance, j, theta] : BestPlaceCandidates(std::move(cand), o.place)) {
    const std::optional<ScanPlaceMatch> m =
        MatchPlace(steps_, refs_[j].scan, scan, theta, o.grid_step_m, o.grid_min_overlap, o.place);
    if (!m) continue;
    // The robot is at reference q: X_jq is the robot in j's frame.
    const double path = std::isfinite(refs_[j].path_m) ? path_q - refs_[j].path_m : 0;
    if (std::isfinite(refs_[j].path_m) &&
        !WithinPlaceCorrection(landmark_pose(j) * m->match.X_PC, X_MB, path, /*base_radius_m=*/1.0, o.place)) {
      continue;
    }
    PlaceHypothesis h{q, j, {m->match.X_PC}, {0}, 0};
    for (const ScanStep& r : m->rivals) {
      h.X_jq.push_back(r.X_PC);
      h.hits.push_back(0);
    }
    places_pending_.push_back(std::move(h));
  }
}

std::vector<TimedPose> EkfSlam::MapTrajectory() const {
  std::vector<TimedPose> out;
  out.reserve(nodes_.size());
  for (const ScanNode& n : nodes_) {
    out.push_back({n.stamp.seconds(), n.anchor < 0 ? n.X_MB : landmark_pose(n.anchor) * n.X_RB});
  }
  return out;
}

void EkfSlam::AddScan(std::string_view id, const LaserScan& scan) {
  const auto& ls = options_.lasers;
  if (std::find(ls.begin(), ls.end(), id) == ls.end()) {
    ++stats_.scans_ignored;
    return;
  }
  if (std::find(seen_lasers_.begin(), seen_lasers_.end(), id) == seen_lasers_.end()) {
    seen_lasers_.emplace_back(id);
  }
  // Decide single or combined from the first scans (see kDecideSingleAfterS);
  // what came meanwhile is replayed in order once decided.
  if (mode_ == 0) {
    if (!first_scan_stamp_) first_scan_stamp_ = scan.stamp;
    const bool long_enough = (scan.stamp - *first_scan_stamp_).seconds() >= kDecideSingleAfterS;
    if (seen_lasers_.size() == 2 || ls.size() == 1) {
      Decide(ls.size() == 1 ? 1 : 2);
    } else if (++scans_before_mode_ >= kDecideSingleAfterScans && (long_enough || scans_before_mode_ >= 100)) {
      Decide(1);
    } else {
      undecided_.emplace_back(std::pair{std::string(id), scan});
      return;
    }
  }
  AddScanDecided(id, scan);
}

void EkfSlam::Decide(int mode) {
  mode_ = mode;
  std::vector<std::variant<std::pair<std::string, LaserScan>, Odometry>> queued;
  queued.swap(undecided_);
  for (const auto& q : queued) {
    if (const auto* sc = std::get_if<0>(&q)) {
      AddScanDecided(sc->first, sc->second);
    } else {
      AddOdometryDecided(std::get<1>(q));
    }
  }
}

void EkfSlam::EndOfInput() {
  if (mode_ == 0 && !undecided_.empty()) Decide(1);
  if (deferred_) FlushDeferred();
  if (held_primary_) ReleaseHeld(nullptr);
  if (deferred_) FlushDeferred();
  if (last_secondary_) {
    ++stats_.scans_ignored;
    last_secondary_.reset();
  }
}

void EkfSlam::AddScanDecided(std::string_view id, const LaserScan& scan) {
  if (deferred_) FlushDeferred();  // no odometry after it came: it is processed with what there is
  if (mode_ == 1) {
    if (id != seen_lasers_.front()) {
      ++stats_.scans_ignored;
      return;
    }
    Submit(scan, nullptr);
    return;
  }
  const bool primary = id == options_.lasers.front();
  if (primary) {
    const double gap = primary_stamp_ ? (scan.stamp - *primary_stamp_).seconds() : 0;
    primary_period_s_ = gap > 0 && gap < 1 ? gap : primary_period_s_;
    primary_stamp_ = scan.stamp;
  }
  const auto near = [&, window = PairWindow()](const LaserScan& a) {
    return std::abs((scan.stamp - a.stamp).seconds()) <= window;
  };
  if (primary) {
    if (held_primary_) ReleaseHeld(nullptr);
    if (deferred_) FlushDeferred();
    if (last_secondary_ && near(*last_secondary_)) {
      const LaserScan secondary = std::move(*last_secondary_);
      last_secondary_.reset();
      Submit(scan, &secondary);
      return;
    }
    if (last_secondary_) {
      ++stats_.scans_ignored;
      last_secondary_.reset();
    }
    held_primary_ = scan;
    return;
  }
  // The other laser: the held primary's partner, or kept for the next primary.
  if (held_primary_) {
    if (near(*held_primary_)) {
      ReleaseHeld(&scan);
      return;
    }
    ReleaseHeld(nullptr);
    if (deferred_) FlushDeferred();
  }
  if (last_secondary_) ++stats_.scans_ignored;
  last_secondary_ = scan;
}

double EkfSlam::PairWindow() const {
  return std::max(options_.pair_max_dt_s, std::min(0.5 * primary_period_s_, kMaxPairWindowS));
}

void EkfSlam::Submit(const LaserScan& primary, const LaserScan* secondary) {
  Deferred d{primary, secondary ? std::optional<LaserScan>(*secondary) : std::nullopt, primary.stamp};
  for (const LaserScan* s : {&primary, secondary}) {
    if (s && !s->ranges.empty()) d.end = std::max(d.end, s->stamp + Duration::FromSeconds(s->BeamTime(s->ranges.size() - 1)));
  }
  // Taken after the newest odometry: wait for the next message, so that the
  // scan's pose and sweep are read inside the odometry's steps, not moved on
  // past the newest. Not for a millisecond (no speed is read from such a
  // step), nor for more than kOdometryExtrapolationS (such a message would
  // not be used).
  const double ahead = marks_.empty() ? 0 : (d.end - marks_.back().stamp).seconds();
  if (options_.wait_for_odometry && ahead >= kMinOdometryDtS && ahead <= kOdometryExtrapolationS) {
    deferred_ = std::move(d);
    return;
  }
  Process(d);
}

void EkfSlam::FlushDeferred() {
  const Deferred d = std::move(*deferred_);
  deferred_.reset();
  Process(d);
  if (!held_primary_) ApplyHeldOdometry();  // else it stays held with that scan
}

void EkfSlam::ApplyHeldOdometry() {
  std::vector<Odometry> odometry;
  odometry.swap(held_odometry_);
  for (const Odometry& o : odometry) AddOdometryNow(o);
}

void EkfSlam::Process(const Deferred& d) {
  if (d.secondary) {
    ProcessPair(d.primary, *d.secondary);
  } else {
    ProcessAlone(d.primary);
  }
}

void EkfSlam::ProcessAlone(const LaserScan& scan) {
  auto p = PrepareScan(scan, options_.prep, MotionOf(scan, OdometryPoseAt(scan.stamp)));
  if (!p.ok()) {
    ++stats_.scans_ignored;
    return;
  }
  ProcessScan(scan.stamp, *p);
}

void EkfSlam::ProcessPair(const LaserScan& primary, const LaserScan& secondary) {
  // Both in the filter's base frame: the primary where it was taken, the
  // secondary moved on by the odometry between the two scans,
  // X_BpBs = X_OBp^-1 X_OBs.
  const Pose2 X_OBp = OdometryPoseAt(primary.stamp), X_OBs = OdometryPoseAt(secondary.stamp);
  const ScanMotion mp = MotionOf(primary, X_OBp);
  ScanMotion ms = MotionOf(secondary, X_OBs);
  ms.X_BB0 = mp.X_BB0 * CalibratedTurn(X_OBp.Between(X_OBs));
  auto c = CombineScans({&primary, &secondary}, options_.prep, 0, {mp, ms});
  if (!c.ok()) {  // one of them is broken (no beams, bad geometry): the primary alone, if it is good
    ++stats_.scans_ignored;
    ++stats_.scans_alone;
    ProcessAlone(primary);
    return;
  }
  ProcessScan(primary.stamp, *c);
}

void EkfSlam::ReleaseHeld(const LaserScan* partner) {
  const LaserScan primary = std::move(*held_primary_);
  held_primary_.reset();
  if (!partner) ++stats_.scans_alone;
  Submit(primary, partner);
  if (!deferred_) ApplyHeldOdometry();  // else it stays held with the deferred scan
}

}  // namespace omnimerge::nav
