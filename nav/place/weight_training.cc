#include "nav/place/weight_training.h"

#include <Eigen/Dense>
#include <cmath>

namespace omnimerge::nav {

Status TrainingOptions::Validate() const {
  if (max_iterations < 1) return InvalidArgument("training max_iterations must be >= 1");
  if (!(ridge >= 0)) return InvalidArgument("training ridge must be >= 0");
  if (!(tolerance > 0)) return InvalidArgument("training tolerance must be > 0");
  return Status::Ok();
}

Result<TrainingResult> TrainWeights(const std::vector<TrainingPair>& pairs,
                                    const TrainingOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  const int n = static_cast<int>(pairs.size());
  int positives = 0;
  bool any_colour = false;
  for (const TrainingPair& p : pairs) {
    positives += p.match ? 1 : 0;
    any_colour = any_colour || (p.query.colour && p.target.colour);
  }
  if (positives == 0 || positives == n) {
    return InvalidArgument("training needs matching and non-matching pairs (got " +
                           std::to_string(positives) + " matches of " + std::to_string(n) + ")");
  }
  const int channels = any_colour ? kChannels : 1;
  const int k = channels * kNumBins;  // features used
  // Columns: intercept, then features; features scaled to unit spread.
  Eigen::MatrixXd x(n, k + 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    const auto f = PairFeatures(pairs[i].query, pairs[i].target);
    x(i, 0) = 1.0;
    for (int j = 0; j < k; ++j) x(i, 1 + j) = f[j];
    y(i) = pairs[i].match ? 1.0 : 0.0;
  }
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(k + 1);
  for (int j = 1; j <= k; ++j) {
    const double mean = x.col(j).mean();
    const double sd = std::sqrt((x.col(j).array() - mean).square().mean());
    scale(j) = sd > 1e-12 ? sd : 1.0;
    x.col(j) /= scale(j);
  }
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(k + 1);
  beta(0) = std::log(static_cast<double>(positives) / (n - positives));
  Eigen::MatrixXd penalty = Eigen::MatrixXd::Identity(k + 1, k + 1) * o.ridge * n;
  penalty(0, 0) = 0;
  TrainingResult r;
  for (r.iterations = 1; r.iterations <= o.max_iterations; ++r.iterations) {
    const Eigen::VectorXd eta = x * beta;
    const Eigen::VectorXd p = (1.0 / (1.0 + (-eta.array()).exp())).matrix();
    const Eigen::VectorXd w = (p.array() * (1.0 - p.array())).max(1e-12).matrix();
    const Eigen::VectorXd grad = x.transpose() * (y - p) - penalty * beta;
    const Eigen::MatrixXd hess = x.transpose() * w.asDiagonal() * x + penalty;
    const Eigen::VectorXd step = hess.ldlt().solve(grad);
    if (!step.allFinite()) return Internal("logistic regression step is not finite");
    beta += step;
    if (step.cwiseAbs().maxCoeff() < o.tolerance) break;
  }
  r.iterations = std::min(r.iterations, o.max_iterations);
  const Eigen::VectorXd eta = x * beta;
  int correct = 0;
  for (int i = 0; i < n; ++i) {
    const double p = 1.0 / (1.0 + std::exp(-eta(i)));
    r.log_likelihood += y(i) > 0.5 ? std::log(std::max(p, 1e-300)) : std::log(std::max(1 - p, 1e-300));
    correct += ((p > 0.5) == (y(i) > 0.5)) ? 1 : 0;
  }
  r.training_accuracy = static_cast<double>(correct) / n;
  r.weights = HaarWeights::Table1();
  for (int c = 0; c < channels; ++c) {
    for (int b = 0; b < kNumBins; ++b) {
      const int j = 1 + c * kNumBins + b;
      r.weights.w[c][b] = beta(j) / scale(j);
    }
  }
  r.intercept = beta(0);
  r.pairs = n;
  r.matches = positives;
  OM_RETURN_IF_ERROR(r.weights.Validate());
  return r;
}

}  // namespace omnimerge::nav
