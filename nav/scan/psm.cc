#include "nav/scan/psm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace omnimerge::nav {
namespace {

std::string Fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}

// Jacobian of the (x, y, theta) of A * T * C with respect to those of T.
Eigen::Matrix3d ChainJacobian(const Pose2& A, const Pose2& T, const Pose2& C) {
  Eigen::Matrix3d J;
  const double eps = 1e-6;
  const Pose2 base = A * T * C;
  for (int k = 0; k < 3; ++k) {
    Pose2 t = T;
    (k == 0 ? t.x : k == 1 ? t.y : t.theta) += eps;
    const Pose2 q = A * t * C;
    J(0, k) = (q.x - base.x) / eps;
    J(1, k) = (q.y - base.y) / eps;
    J(2, k) = NormalizeAngle(q.theta - base.theta) / eps;
  }
  return J;
}

}  // namespace

const char* PsmOutcomeName(PsmOutcome o) {
  switch (o) {
    case PsmOutcome::kOk: return "ok";
    case PsmOutcome::kBadInput: return "bad_input";
    case PsmOutcome::kTooFewPoints: return "too_few_points";
    case PsmOutcome::kNotConverged: return "not_converged";
    case PsmOutcome::kPoorResidual: return "poor_residual";
    case PsmOutcome::kTooLargeCorrection: return "too_large_correction";
  }
  return "unknown";
}

Status PsmOptions::Validate() const {
  if (max_iterations < 2) return InvalidArgument("psm: max_iterations must be >= 2");
  if (!(orientation_window_rad >= 0) || orientation_window_rad > 3.2) {
    return InvalidArgument("psm: orientation_window must be in [0, pi] rad");
  }
  if (!(final_cutoff_m > 0) || !(initial_cutoff_m >= final_cutoff_m)) {
    return InvalidArgument("psm: need 0 < final_cutoff <= initial_cutoff");
  }
  if (!(stop_translation_m > 0) || !(stop_rotation_rad > 0)) {
    return InvalidArgument("psm: stop_translation and stop_rotation must be > 0");
  }
  if (settle_steps < 0 || !(settle_translation_m >= 0) || !(settle_rotation_rad >= 0) ||
      !std::isfinite(settle_translation_m + settle_rotation_rad)) {
    return InvalidArgument("psm: settle_steps must be >= 0 and the settle bounds finite and >= 0");
  }
  if (min_points < 3) return InvalidArgument("psm: min_points must be >= 3");
  if (orientation_hypotheses < 1 || orientation_hypotheses > 16 ||
      !(retry_below_overlap >= 0 && retry_below_overlap <= 1)) {
    return InvalidArgument("psm: orientation_hypotheses in [1, 16] and retry_below_overlap in [0, 1]");
  }
  if (!(min_overlap >= 0 && min_overlap <= 1)) return InvalidArgument("psm: min_overlap in [0, 1]");
  if (!(max_mean_residual_m > 0)) return InvalidArgument("psm: max_mean_residual must be > 0");
  if (!(max_correction_m > 0) || !(max_correction_rad > 0)) {
    return InvalidArgument("psm: max_correction values must be > 0");
  }
  if (!(covariance_scale > 0) || !(min_sigma_xy_m > 0) || !(min_sigma_theta_rad > 0) ||
      !(corridor_ratio >= 0 && corridor_ratio < 1) || !(corridor_sigma_m > 0)) {
    return InvalidArgument("psm: covariance options must be positive (corridor_ratio in [0, 1))");
  }
  return Status::Ok();
}

PolarScanMatcher::PolarScanMatcher(const PsmOptions& options)
    : options_(options), options_status_(options.Validate()) {}

PsmMatch PolarScanMatcher::Match(const PolarScan& ref, const PolarScan& cur,
                                 const Pose2& X_RC_guess) const {
  const PsmOptions& o = options_;
  PsmMatch m;
  m.X_RC = X_RC_guess;
  if (!options_status_.ok()) {
    m.why = options_status_.message();
    return m;
  }
  if (!X_RC_guess.IsFinite()) {
    m.why = "initial guess is not finite";
    return m;
  }
  if (ref.size() == 0 || cur.size() == 0 || ref.cos_b.size() != ref.range.size() ||
      cur.cos_b.size() != cur.range.size()) {
    m.why = "empty or unprepared scan";
    return m;
  }
  if (ref.full_circle != cur.full_circle) {
    m.why = "cannot match a 360-degree scan against a partial one";
    return m;
  }
  if (ref.valid < o.min_points || cur.valid < o.min_points) {
    m.outcome = PsmOutcome::kTooFewPoints;
    m.why = Fmt("too few valid points (reference %.0f, current %.0f, need %.0f)", ref.valid,
                cur.valid, o.min_points);
    return m;
  }
  const int n = ref.size();
  const bool wrap = ref.full_circle;
  const Pose2 A = ref.X_BS, C = cur.X_BS.Inverse();
  const Pose2 guess_S = A.Inverse() * X_RC_guess * cur.X_BS;  // X_SrSc
  std::vector<float> proj;
  const int w0 = static_cast<int>(std::ceil(o.orientation_window_rad / ref.angle_increment));
  // Polar Jacobian of the range at each reference bearing, from the bearing
  // slope r' of the reference surface (least-squares slope over +-4 bins of
  // the same segment): d r / d t = u - (r'/r) u_perp, d r / d rot = -r'.
  // Bins without a usable slope (segment ends, grazing beams) get none.
  // Reference ranges and a 1/0 validity mask, dense, for the vectorised
  // correlation sums of the orientation search.
  Eigen::ArrayXf ref_r(n), ref_mask(n);
  for (int j = 0; j < n; ++j) {
    ref_r[j] = ref.Valid(j) ? ref.range[j] : 0.0f;
    ref_mask[j] = ref.Valid(j) ? 1.0f : 0.0f;
  }
  std::vector<float> padded;
  std::vector<Eigen::Vector3f> jac(n, Eigen::Vector3f::Zero());
  std::vector<uint8_t> has_jac(n, 0);
  for (int j = 0; j < n; ++j) {
    if (!ref.Valid(j)) continue;
    double sk = 0, skk = 0, sr = 0, skr = 0;
    int cnt = 0;
    for (int k = -4; k <= 4; ++k) {
      int q = j + k;
      if (wrap) q = (q + n) % n;
      if (q < 0 || q >= n || ref.segment[q] != ref.segment[j]) continue;
      sk += k;
      skk += k * k;
      sr += ref.range[q];
      skr += k * ref.range[q];
      ++cnt;
    }
    const double den = cnt * skk - sk * sk;
    if (cnt < 3 || den <= 0) continue;
    const double rp = (cnt * skr - sk * sr) / den / ref.angle_increment;  // m/rad
    const double q = rp / ref.range[j];
    if (std::abs(q) > 4.0) continue;  // grazing: slope too uncertain
    jac[j] = Eigen::Vector3f(static_cast<float>(ref.cos_b[j] + q * ref.sin_b[j]),
                             static_cast<float>(ref.sin_b[j] - q * ref.cos_b[j]),
                             static_cast<float>(-rp));
    has_jac[j] = 1;
  }
  // One descent from T_start; the first orientation search is skipped when
  // `search_first` is false (a start whose heading is already chosen). With
  // `alternatives`, the first search also returns the other headings it found
  // (local minima of its correlation, best first) as rotations of T_start.
  const PsmMatch base = m;
  auto attempt = [&](const Pose2& T_start, bool search_first, std::vector<double>* alternatives) -> PsmMatch {
    PsmMatch m = base;
    Pose2 T = T_start;
    std::vector<double> err;
    double last_dt = std::numeric_limits<double>::infinity();
    double last_dth = std::numeric_limits<double>::infinity();
    int small_rounds = 0;
    int settled = 0;  // translation steps in a row within the settle bounds
    bool converged = false;
    int iter = 0;
    auto cutoff_at = [&](int it) {
      return o.final_cutoff_m + (o.initial_cutoff_m - o.final_cutoff_m) * std::exp(-it / 4.0);
    };
    for (; iter < o.max_iterations; ++iter) {
      const double cutoff = cutoff_at(iter);
      ProjectScan(cur, T, ref, &proj, nullptr);
      if (iter % 2 == 0 && iter < o.joint_from_iteration && (iter > 0 || search_first)) {
        // Orientation: correlation over bearing shifts k (proj rotated by +k
        // bins); the projected ranges are laid out padded by w on both sides
        // (wrapped for 360-degree scans, a far sentinel otherwise) so each sum
        // is one branch-free, vectorised pass over the reference bins.
        const int w = iter == 0 ? w0 : std::max(3, std::min(w0, w0 >> (iter / 2)));
        const float cut = static_cast<float>(cutoff);
        padded.assign(n + 2 * w, 1e6f);
        for (int q = -w; q < n + w; ++q) {
          int src = q;
          if (wrap) src = ((q % n) + n) % n;
          if (src < 0 || src >= n) continue;
          if (proj[src] > 0) padded[q + w] = proj[src];
        }
        err.assign(2 * w + 1, std::numeric_limits<double>::infinity());
        auto eval = [&](int k) {
          double& e = err[k + w];
          if (std::isfinite(e)) return e;
          const Eigen::Map<const Eigen::ArrayXf> pp(padded.data() + w - k, n);
          e = (ref_mask * (ref_r - pp).abs().min(cut)).sum();
          return e;
        };
        // Coarse (every second shift) then fine around the best.
        int coarse_best = 0;
        double coarse_err = std::numeric_limits<double>::infinity();
        const int stride = w > 8 ? 2 : 1;
        for (int k = -w; k <= w; k += stride) {
          const double e = eval(k);
          if (e < coarse_err) { coarse_err = e; coarse_best = k; }
        }
        for (int k = std::max(-w, coarse_best - 2); k <= std::min(w, coarse_best + 2); ++k) eval(k);
        const int best = static_cast<int>(std::min_element(err.begin(), err.end()) - err.begin());
        if (iter == 0 && alternatives) {
          // The other local minima of the coarse correlation, more than 3
          // bins from the best, lowest first.
          std::vector<std::pair<double, int>> minima;
          for (int k = -w; k <= w; k += stride) {
            const double e = err[k + w];
            const bool left = k - stride < -w || e <= err[k - stride + w];
            const bool right = k + stride > w || e <= err[k + stride + w];
            if (left && right && std::abs(k + w - best) > 3) minima.emplace_back(e, k);
          }
          std::sort(minima.begin(), minima.end());
          for (const auto& [e, k] : minima) alternatives->push_back(k * ref.angle_increment);
        }
        double off = 0;
        if (best > 0 && best < 2 * w && std::isfinite(err[best - 1]) &&
            std::isfinite(err[best + 1])) {
          const double a = err[best - 1], b = err[best], c = err[best + 1];
          const double den = a - 2 * b + c;
          if (den > 1e-12) off = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
        }
        const double dth = (best - w + off) * ref.angle_increment;
        T = Pose2{0, 0, dth} * T;
        last_dth = std::abs(dth);
      } else {
        // Translation: weighted least squares on range residuals. Read as in
        // Diosi & Kleeman, with the exact polar Jacobian; from iteration
        // `joint_from_iteration` on, the same least squares also refines the
        // rotation (about the reference origin), which removes the slow
        // zig-zag of alternating steps when rotation and translation couple.
        const bool joint = iter >= o.joint_from_iteration;
        const double c2 = 0.25 * cutoff * cutoff;
        // Normal equations summed by hand (the six distinct terms of J^T W J):
        // this loop runs over every bin in every iteration.
        double s00 = 0, s01 = 0, s02 = 0, s11 = 0, s12 = 0, s22 = 0;
        Eigen::Vector3d b3 = Eigen::Vector3d::Zero();
        int used = 0;
        for (int j = 0; j < n; ++j) {
          if (!has_jac[j] || proj[j] <= 0) continue;
          const double dr = ref.range[j] - proj[j];
          if (std::abs(dr) > cutoff) continue;
          const double w = c2 / (c2 + dr * dr);
          const Eigen::Vector3d J = jac[j].cast<double>();
          const Eigen::Vector3d wJ = w * J;
          s00 += wJ.x() * J.x();
          s01 += wJ.x() * J.y();
          s02 += wJ.x() * J.z();
          s11 += wJ.y() * J.y();
          s12 += wJ.y() * J.z();
          s22 += wJ.z() * J.z();
          b3 += dr * wJ;
          ++used;
        }
        Eigen::Matrix3d a3;
        a3 << s00, s01, s02, s01, s11, s12, s02, s12, s22;
        if (!joint) {
          a3.row(2).setZero();
          a3.col(2).setZero();
          b3(2) = 0;
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(a3);
        const double lmax = es.eigenvalues()(2);
        if (used < o.min_points || !(lmax > 0)) {
          m.outcome = PsmOutcome::kTooFewPoints;
          m.iterations = iter + 1;
          m.why = Fmt("translation step has %.0f usable points", used);
          m.X_RC = A * T * C;
          return m;
        }
        // Pseudo-inverse: a corridor leaves a direction unobserved; do not
        // slide along it.
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) {
          const double l = es.eigenvalues()(k);
          if (l > o.corridor_ratio * lmax) {
            step += (es.eigenvectors().col(k).dot(b3) / l) * es.eigenvectors().col(k);
          }
        }
        double dx = step.x(), dy = step.y();
        const double norm = std::hypot(dx, dy);
        if (norm > cutoff) {  // never step further than the residuals can tell
          dx *= cutoff / norm;
          dy *= cutoff / norm;
        }
        const double dth = std::clamp(step.z(), -0.1, 0.1);
        T = Pose2{dx, dy, 0} * (Pose2{0, 0, dth} * T);
        last_dt = std::hypot(dx, dy);
        if (joint) last_dth = std::abs(dth);
        settled = last_dt < o.settle_translation_m && last_dth < o.settle_rotation_rad ? settled + 1 : 0;
        if (last_dt < o.stop_translation_m && last_dth < o.stop_rotation_rad) {
          if (++small_rounds >= 2) {
            converged = true;
            ++iter;
            break;
          }
        } else {
          small_rounds = 0;
        }
      }
      if (!T.IsFinite()) {
        m.outcome = PsmOutcome::kBadInput;
        m.why = "estimate became non-finite";
        return m;
      }
    }
    m.iterations = iter;
    // Still cycling at max_iterations, but within millimetres (header).
    if (!converged && o.settle_steps > 0 && settled >= o.settle_steps) converged = true;

    // Final fit quality and covariance at the final estimate.
    const double cutoff = o.final_cutoff_m;
    const double c2 = 0.25 * cutoff * cutoff;
    ProjectScan(cur, T, ref, &proj, nullptr);
    Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
    double sw = 0, swr2 = 0, sum_abs = 0;
    int matched = 0;
    for (int j = 0; j < n; ++j) {
      if (!ref.Valid(j) || proj[j] <= 0) continue;
      const double dr = ref.range[j] - proj[j];
      if (std::abs(dr) > cutoff) continue;
      ++matched;
      sum_abs += std::abs(dr);
      const double w = c2 / (c2 + dr * dr);
      sw += w;
      swr2 += w * dr * dr;
      if (!has_jac[j]) continue;
      const Eigen::Vector3d J = jac[j].cast<double>();
      info += w * J * J.transpose();
    }
    m.matched = matched;
    m.overlap = static_cast<double>(matched) / std::min(ref.valid, cur.valid);
    m.mean_residual_m = matched > 0 ? sum_abs / matched : 0;
    m.X_RC = A * T * C;

    // Covariance in the PSM frames: parameters (tx, ty, d) with d a rotation
    // about the reference origin, mapped to the pose parameters of T.
    const double s2 = std::max(swr2 / std::max(sw, 1e-12), 1e-4 /* (1 cm)^2 floor */);
    Eigen::Matrix3d cov_p = Eigen::Matrix3d::Identity() * 1e6;
    bool info_ok = false;
    if (matched >= o.min_points) {
      Eigen::LDLT<Eigen::Matrix3d> ldlt(info);
      if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 1e-9) {
        cov_p = o.covariance_scale * s2 * ldlt.solve(Eigen::Matrix3d::Identity());
        info_ok = cov_p.allFinite();
      }
      // Corridor heuristic on the translational information (theta marginalised).
      if (info(2, 2) > 1e-12) {
        const Eigen::Matrix2d itt = info.topLeftCorner<2, 2>() -
                                    info.topRightCorner<2, 1>() * info.bottomLeftCorner<1, 2>() /
                                        info(2, 2);
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(itt);
        const double lmax = es.eigenvalues()(1), lmin = std::max(es.eigenvalues()(0), 0.0);
        if (lmax > 0 && lmin / lmax < o.corridor_ratio) {
          m.corridor = true;
          const Eigen::Vector2d v = es.eigenvectors().col(0);  // weak direction, in Sr
          const Eigen::Vector2d vp(-v.y(), v.x());
          if (!info_ok) {  // rank-deficient: build across-corridor terms by hand
            cov_p.setZero();
            const double across_info = vp.dot(itt * vp);
            cov_p(2, 2) = o.covariance_scale * s2 / std::max(info(2, 2), 1e-12);
            cov_p.topLeftCorner<2, 2>() = o.covariance_scale * s2 / std::max(across_info, 1e-12) *
                                          vp * vp.transpose();
          }
          const double a = vp.dot(cov_p.topLeftCorner<2, 2>() * vp);
          const double c = vp.dot(cov_p.topRightCorner<2, 1>());
          Eigen::Matrix3d cc = Eigen::Matrix3d::Zero();
          cc.topLeftCorner<2, 2>() = o.corridor_sigma_m * o.corridor_sigma_m * v * v.transpose() +
                                     a * vp * vp.transpose();
          cc.topRightCorner<2, 1>() = c * vp;
          cc.bottomLeftCorner<1, 2>() = c * vp.transpose();
          cc(2, 2) = cov_p(2, 2);
          cov_p = cc;
          info_ok = true;
          // Axis in the reference base frame.
          const double ca = std::cos(A.theta), sa = std::sin(A.theta);
          m.corridor_axis = Eigen::Vector2d(ca * v.x() - sa * v.y(), sa * v.x() + ca * v.y());
        }
      }
    }
    Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
    G(0, 2) = -T.y;
    G(1, 2) = T.x;
    Eigen::Matrix3d cov_s = G * cov_p * G.transpose();
    cov_s.diagonal() += Eigen::Vector3d(o.min_sigma_xy_m * o.min_sigma_xy_m,
                                        o.min_sigma_xy_m * o.min_sigma_xy_m,
                                        o.min_sigma_theta_rad * o.min_sigma_theta_rad);
    const Eigen::Matrix3d Jc = ChainJacobian(A, T, C);
    m.covariance = Jc * cov_s * Jc.transpose();
    m.covariance = 0.5 * (m.covariance + m.covariance.transpose()).eval();

    const double moved = TranslationDistance(T, guess_S);
    const double turned = RotationDistance(T, guess_S);
    if (!m.X_RC.IsFinite() || !m.covariance.allFinite()) {
      m.outcome = PsmOutcome::kBadInput;
      m.why = "estimate or covariance is not finite";
    } else if (matched < o.min_points || !info_ok) {
      m.outcome = PsmOutcome::kTooFewPoints;
      m.why = Fmt("%.0f bins matched within %.2f m (need %.0f) or degenerate geometry", matched,
                  cutoff, o.min_points);
    } else if (!converged) {
      m.outcome = PsmOutcome::kNotConverged;
      m.why = Fmt("no convergence in %.0f iterations (last steps %.4f m, %.4f rad)", iter, last_dt,
                  last_dth);
    } else if (m.overlap < o.min_overlap) {
      m.outcome = PsmOutcome::kPoorResidual;
      m.why = Fmt("only %.0f%% of points overlap (need %.0f%%)", 100 * m.overlap,
                  100 * o.min_overlap);
    } else if (m.mean_residual_m > o.max_mean_residual_m) {
      m.outcome = PsmOutcome::kPoorResidual;
      m.why = Fmt("mean residual %.3f m over %.3f m", m.mean_residual_m, o.max_mean_residual_m);
    } else if (moved > o.max_correction_m || turned > o.max_correction_rad) {
      m.outcome = PsmOutcome::kTooLargeCorrection;
      m.why = Fmt("moved %.2f m, %.2f rad from the initial guess", moved, turned);
    } else {
      m.outcome = PsmOutcome::kOk;
    }
    return m;
  };

  std::vector<double> alternatives;
  PsmMatch best = attempt(guess_S, true, o.orientation_hypotheses > 1 ? &alternatives : nullptr);
  // A doubtful answer is tried again from the other headings of the first
  // orientation search (header, "Orientation hypotheses").
  if (!best.ok() || best.overlap < o.retry_below_overlap) {
    for (size_t h = 0; h + 1 < static_cast<size_t>(o.orientation_hypotheses) && h < alternatives.size(); ++h) {
      PsmMatch again = attempt(Pose2{0, 0, alternatives[h]} * guess_S, false, nullptr);
      if (again.ok() && (!best.ok() || again.matched > best.matched)) best = std::move(again);
    }
  }
  return best;
}

}  // namespace omnimerge::nav
