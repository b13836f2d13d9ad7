#include "nav/slam/scan_odometry.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace omnimerge::nav {

Status ScanOdometryOptions::Validate() const {
  OM_RETURN_IF_ERROR(psm.Validate());
  if (!(odometry_rotation_scale > 0) || !std::isfinite(odometry_rotation_scale)) {
    return InvalidArgument("scan odometry: odometry_rotation_scale must be > 0");
  }
  if (!(corridor_prior_sigma_m > 0)) return InvalidArgument("scan odometry: corridor_prior_sigma must be > 0");
  if (!(corridor_prior_odometry_below_m >= 0)) {
    return InvalidArgument("scan odometry: corridor_prior_odometry_below must be >= 0");
  }
  if (!(fallback_inflation >= 1) || !(trusted_fallback_inflation >= 1) || !(fallback_sigma_xy_m > 0) ||
      !(fallback_sigma_theta_rad > 0)) {
    return InvalidArgument("scan odometry: fallback inflations >= 1 and fallback sigmas > 0");
  }
  if (!(odometry_gate_m > 0) || !(odometry_gate_rad > 0) || !(odometry_gate_fraction >= 0) ||
      !std::isfinite(odometry_gate_m + odometry_gate_rad + odometry_gate_fraction)) {
    return InvalidArgument("scan odometry: odometry gates must be > 0 and the fraction >= 0");
  }
  if (!(spread_rotation_rad >= 0) || !(spread_translation_m >= 0) || !(spread_fraction >= 0) ||
      !(spread_min_step_m >= 0) || !(spread_min_turn_rad >= 0) ||
      !std::isfinite(spread_rotation_rad + spread_translation_m + spread_fraction + spread_min_step_m +
                     spread_min_turn_rad)) {
    return InvalidArgument("scan odometry: spread of the guesses must be finite and >= 0");
  }
  if (wide_turns < 0 || !(wide_turn_rad > 0) || !(wide_turn_min_rad >= 0) ||
      !std::isfinite(wide_turn_rad + wide_turn_min_rad)) {
    return InvalidArgument("scan odometry: wide_turns must be >= 0, wide_turn > 0 and wide_turn_min >= 0");
  }
  if (!(select_residual_sigma_m > 0) || !(select_odometry_sigma_m > 0) || !(select_odometry_fraction >= 0) ||
      !std::isfinite(select_residual_sigma_m + select_odometry_sigma_m + select_odometry_fraction)) {
    return InvalidArgument("scan odometry: select sigmas must be > 0 and the fraction >= 0");
  }
  if (sparse_min_points < 0 || !(sparse_min_overlap >= 0 && sparse_min_overlap <= 1) ||
      !(sparse_max_residual_m > 0)) {
    return InvalidArgument(
        "scan odometry: sparse_min_points must be >= 0, sparse_min_overlap in [0, 1] and sparse_max_residual > 0");
  }
  if (!(bridge_residual_m > 0) || !(bridge_ratio > 0 && bridge_ratio <= 1)) {
    return InvalidArgument("scan odometry: bridge_residual must be > 0 and bridge_ratio in (0, 1]");
  }
  if (!(free_space_margin_m >= 0) || !(free_space_margin_rel >= 0) ||
      !std::isfinite(free_space_margin_m + free_space_margin_rel) || free_space_min_bins < 1) {
    return InvalidArgument("scan odometry: free_space margins must be finite and >= 0, free_space_min_bins >= 1");
  }
  return Status::Ok();
}

double StepSelectionScore(const ScanStep& match, const Pose2& odom, const ScanOdometryOptions& o) {
  const double odometry_sigma =
      o.select_odometry_sigma_m + o.select_odometry_fraction * TranslationDistance(odom, Pose2::Identity());
  const double r = match.residual_m / o.select_residual_sigma_m;
  const double q = TranslationDistance(match.X_PC, odom) / odometry_sigma;
  return r * r + q * q;
}

ScanStepMatcher::ScanStepMatcher(const ScanOdometryOptions& options)
    : options_(options), psm_(options.psm), sparse_psm_([&] {
        PsmOptions p = options.psm;
        p.min_points = std::min(p.min_points, std::max(1, options.sparse_min_points));
        p.min_overlap = std::min(p.min_overlap, options.sparse_min_overlap);
        return p;
      }()) {}

ScanStep StepFromMatch(const PsmMatch& m) {
  ScanStep s;
  s.X_PC = m.X_RC;
  s.covariance = m.covariance;
  s.matched = true;
  s.residual_m = m.mean_residual_m;
  s.corridor = m.corridor;
  s.overlap = m.overlap;
  return s;
}

namespace {

// Covariance of (x, y, theta) of X = P^-1 * M for independent P and M:
// X.t = R_P^T (M.t - P.t), X.theta = M.theta - P.theta.
Eigen::Matrix3d BetweenCovariance(const Pose2& P, const Eigen::Matrix3d& cov_P, const Pose2& M,
                                  const Eigen::Matrix3d& cov_M) {
  const double c = std::cos(P.theta), s = std::sin(P.theta);
  const double dx = M.x - P.x, dy = M.y - P.y;
  Eigen::Matrix3d JP, JM;
  JM << c, s, 0, -s, c, 0, 0, 0, 1;
  JP << -c, -s, -s * dx + c * dy, s, -c, -c * dx - s * dy, 0, 0, -1;
  const Eigen::Matrix3d cov = JP * cov_P * JP.transpose() + JM * cov_M * JM.transpose();
  return 0.5 * (cov + cov.transpose());
}

}  // namespace

std::optional<ScanStep> ScanStepMatcher::Bridge(const PolarScan& cur, const ScanStep& step,
                                                const Pose2& odom, bool trusted) const {
  const Pose2& P = *last_step_;  // the scan before ref -> ref
  const Pose2 starts[] = {P * step.X_PC, P * P, last_odom_ * odom, Pose2::Identity()};
  std::optional<ScanStep> best;
  for (const Pose2& g : starts) {
    std::optional<ScanStep> m = MatchFrom(*last_ref_, cur, g);
    if (m && !m->corridor && (!best || m->residual_m < best->residual_m)) best = m;
  }
  if (!best || !(best->residual_m < options_.bridge_ratio * step.residual_m)) return std::nullopt;
  // The gate applies to the match itself, against the odometry over both
  // steps (the bridged step also undoes the previous step's error).
  if (trusted && !WithinOdometryGate(last_odom_ * odom, best->X_PC)) return std::nullopt;
  ScanStep b = *best;
  b.X_PC = P.Inverse() * best->X_PC;
  b.covariance = BetweenCovariance(P, last_step_cov_, best->X_PC, best->covariance);
  b.bridged = true;
  b.guess = step.guess;
  return b;
}

void ScanStepMatcher::RematchInFreeSpace(const PolarScan& ref, const PolarScan& cur, bool trusted,
                                         const Pose2& odom, ScanStep* step) const {
  const MutualSeenThrough drop = SeenThroughEachOther(ref, cur, step->X_PC, options_.free_space_margin_m,
                                                      options_.free_space_margin_rel);
  if (drop.count < options_.free_space_min_bins) return;
  const PsmMatch r = (step->sparse ? sparse_psm_ : psm_).Match(WithoutBins(ref, drop.ref),
                                                               WithoutBins(cur, drop.cur), step->X_PC);
  if (!r.ok() || (trusted && !WithinOdometryGate(odom, r.X_RC))) return;
  ScanStep s = StepFromMatch(r);
  s.guess = step->guess;
  s.sparse = step->sparse;
  s.seen_through = drop.count;
  *step = s;
}

std::optional<ScanStep> ScanStepMatcher::MatchFrom(const PolarScan& ref, const PolarScan& cur,
                                                   const Pose2& guess) const {
  const PsmMatch m = psm_.Match(ref, cur, guess);
  if (!m.ok()) return std::nullopt;
  return StepFromMatch(m);
}

bool ScanStepMatcher::WithinOdometryGate(const Pose2& odom, const Pose2& X_PC) const {
  const double f = options_.odometry_gate_fraction;
  return TranslationDistance(odom, X_PC) <=
             options_.odometry_gate_m + f * TranslationDistance(odom, Pose2::Identity()) &&
         std::abs(NormalizeAngle(odom.theta - X_PC.theta)) <=
             options_.odometry_gate_rad + f * std::abs(odom.theta);
}

ScanStep ScanStepMatcher::Step(const PolarScan& ref, const PolarScan& cur, const Pose2& odom,
                               const Eigen::Matrix3d& odom_cov) {
  constexpr int kBaseGuesses = 3;  // odometry, constant velocity, no motion
  std::vector<Pose2> guesses = {odom, last_step_.value_or(odom), Pose2::Identity()};
  guesses[0].theta = NormalizeAngle(odom.theta * options_.odometry_rotation_scale);
  // Stale odometry reports no motion at all; the increment after a stale run
  // holds the whole run (a jump). Neither says what this step did.
  const bool stale = TranslationDistance(odom, Pose2::Identity()) < 1e-5;
  const bool trusted = !stale && !last_odometry_stale_;
  last_odometry_stale_ = stale;
  std::optional<ScanStep> best, best_in_gate;
  bool odometry_guess_in_gate = false;  // PSM from the odometry ended near it, accepted or not
  const auto score = [&](const ScanStep& s) { return StepSelectionScore(s, guesses[0], options_); };
  // `gate_only`: matches outside the odometry gate do not count (wide starts,
  // the retry); `sparse`: the retry with fewer points required (sparse_psm_),
  // fitting to sparse_max_residual_m.
  const auto try_guesses = [&](int from, bool gate_only = false, bool sparse = false) {
    for (int g = from; g < static_cast<int>(guesses.size()); ++g) {
      if (g == 1 && !last_step_) continue;
      bool dup = false;  // the same guess twice gives the same answer
      for (int h = 0; h < g; ++h) {
        dup = dup || (TranslationDistance(guesses[g], guesses[h]) < 0.01 &&
                      RotationDistance(guesses[g], guesses[h]) < 0.01);
      }
      if (dup) continue;
      const PsmMatch m = (sparse ? sparse_psm_ : psm_).Match(ref, cur, guesses[g]);
      const bool in_gate = trusted && WithinOdometryGate(guesses[0], m.X_RC);
      if (g == 0 && !gate_only) odometry_guess_in_gate = in_gate;
      // A spread start's match outside the gate says nothing against the
      // odometry, but it competes when the odometry's own start went astray
      // (the `best` slot below is used only then).
      if (!m.ok() || (gate_only && !in_gate)) continue;
      if (sparse && m.mean_residual_m > options_.sparse_max_residual_m) continue;
      ScanStep s = StepFromMatch(m);
      s.guess = g;
      s.sparse = sparse;
      std::optional<ScanStep>& slot = in_gate ? best_in_gate : best;
      const bool by_score = in_gate && options_.select_by_odometry;
      if (!slot || (by_score ? score(s) < score(*slot) - 1e-9 : s.residual_m < slot->residual_m - 1e-6)) slot = s;
    }
  };
  try_guesses(0);
  // Trusted odometry over a long step or turn (or no match inside its gate):
  // more starts around it, for basins the three guesses miss.
  const Pose2 o = guesses[0];
  const double step_m = TranslationDistance(o, Pose2::Identity());
  const bool long_step = step_m >= options_.spread_min_step_m || std::abs(o.theta) >= options_.spread_min_turn_rad;
  if (trusted && options_.spread_guesses && (long_step || !best_in_gate)) {
    const double dtheta = options_.spread_rotation_rad + options_.spread_fraction * std::abs(o.theta);
    const double dxy = options_.spread_translation_m + options_.spread_fraction * step_m;
    guesses.push_back({o.x, o.y, NormalizeAngle(o.theta - dtheta)});
    guesses.push_back({o.x, o.y, NormalizeAngle(o.theta + dtheta)});
    guesses.push_back({o.x + dxy, o.y, o.theta});
    guesses.push_back({o.x - dxy, o.y, o.theta});
    guesses.push_back({o.x, o.y + dxy, o.theta});
    guesses.push_back({o.x, o.y - dxy, o.theta});
    try_guesses(kBaseGuesses);
  }
  // A big trusted turn with no match in the gate yet: starts turned further,
  // whose matches count only inside the gate.
  if (trusted && !best_in_gate && options_.wide_turns > 0 && std::abs(o.theta) >= options_.wide_turn_min_rad) {
    const int first = static_cast<int>(guesses.size());
    for (int k = 1; k <= options_.wide_turns; ++k) {
      guesses.push_back({o.x, o.y, NormalizeAngle(o.theta - k * options_.wide_turn_rad)});
      guesses.push_back({o.x, o.y, NormalizeAngle(o.theta + k * options_.wide_turn_rad)});
    }
    try_guesses(first, /*gate_only=*/true);
  }
  // A match the odometry allows wins; a match it does not is used only when
  // the odometry's own guess went astray too (then the odometry was wrong).
  if (best_in_gate) {
    best = best_in_gate;
  } else if (odometry_guess_in_gate) {
    best.reset();
  }
  // Still nothing: a trusted step may have too little in common for PSM's
  // thresholds (long steps in a narrow corridor); the same starts again with
  // fewer points required.
  if (!best && trusted && options_.sparse_min_points > 0) {
    try_guesses(0, /*gate_only=*/true, /*sparse=*/true);
    best = best_in_gate;
  }
  if (best && options_.free_space_filter) RematchInFreeSpace(ref, cur, trusted, guesses[0], &*best);
  if (best && best->corridor) {
    Pose2 prior = last_step_.value_or(odom);
    // Constant velocity fails where the robot changed speed (after turning on
    // the spot, say): trusted odometry that disagrees with it wins, and with
    // a short step trusted odometry always does (header).
    const bool short_step = TranslationDistance(odom, Pose2::Identity()) < options_.corridor_prior_odometry_below_m;
    if (trusted && (short_step || !WithinOdometryGate(guesses[0], prior))) {
      prior = guesses[0];
    }
    Eigen::Matrix3d info_s;
    const Eigen::Matrix3d C = 0.5 * (best->covariance + best->covariance.transpose());
    info_s = C.inverse();
    if (info_s.allFinite()) {
      const double ip = 1.0 / (options_.corridor_prior_sigma_m * options_.corridor_prior_sigma_m);
      Eigen::Matrix3d info = info_s;
      info(0, 0) += ip;
      info(1, 1) += ip;
      const Eigen::Vector3d zs(best->X_PC.x, best->X_PC.y, best->X_PC.theta);
      const Eigen::Vector3d zp(prior.x, prior.y, 0);
      Eigen::Vector3d rhs = info_s * zs;
      rhs(0) += ip * zp(0);
      rhs(1) += ip * zp(1);
      const Eigen::Matrix3d cov = info.inverse();
      const Eigen::Vector3d z = cov * rhs;
      if (z.allFinite() && cov.allFinite()) {
        best->X_PC = {z(0), z(1), NormalizeAngle(z(2))};
        best->covariance = 0.5 * (cov + cov.transpose());
      }
    }
  }
  // Bridge ref when it fits neither neighbour (this step and the previous one
  // both fit poorly); only on a chain of consecutive calls.
  const bool chained = last_ref_ && last_cur_ && last_cur_->range == ref.range && last_step_;
  const double poor = options_.bridge_residual_m;
  if (best && options_.bridge_outliers && chained && best->residual_m > poor &&
      last_residual_m_ > poor) {
    if (std::optional<ScanStep> b = Bridge(cur, *best, guesses[0], trusted)) best = b;
  }
  last_ref_ = ref;
  last_cur_ = cur;
  last_odom_ = guesses[0];
  if (best) {
    best->odometry_trusted = trusted;
    last_step_ = best->X_PC;
    last_step_cov_ = best->covariance;
    last_residual_m_ = best->residual_m;
    return *best;
  }
  last_step_.reset();
  ScanStep f;
  f.X_PC = guesses[0];
  f.covariance = (trusted ? options_.trusted_fallback_inflation : options_.fallback_inflation) * odom_cov;
  f.covariance(0, 0) += options_.fallback_sigma_xy_m * options_.fallback_sigma_xy_m;
  f.covariance(1, 1) += options_.fallback_sigma_xy_m * options_.fallback_sigma_xy_m;
  f.covariance(2, 2) += options_.fallback_sigma_theta_rad * options_.fallback_sigma_theta_rad;
  f.matched = false;
  f.guess = 0;
  f.odometry_trusted = trusted;
  return f;
}

}  // namespace omnimerge::nav
