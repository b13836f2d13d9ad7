// Fitting the Eq. (1) weights by logistic regression, as seed 001 section
// 4.2.2 describes (after Jacobs et al. 1995):
//   r*_i = v + sum_l w_l q_l,i + u_i,   p_i = Sigmoid(v + sum_l w_l q_l,i)      (10)-(13)
// with q_l,i the features of pair i (PairFeatures: per channel |dDC| and the
// agreeing-sign counts of bins 1-5) and r_i = 1 for a matching pair. v and w
// are the maximum-likelihood estimates, found by Newton's method (iteratively
// reweighted least squares, Eigen LDLT) with a small ridge term so separable
// data still give finite weights. The fitted w are Eq. (1) weights as printed
// in Table 1 (score = -sum w q: bin-0 weights come out negative).
// When every training pair is grey, channels I and Q are all-zero features;
// their weights are left at Table 1.
#pragma once

#include <vector>

#include "nav/place/haar_score.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct TrainingPair {
  HaarSignature query;
  HaarSignature target;
  bool match = false;
};

struct TrainingOptions {
  int max_iterations = 50;
  double ridge = 1e-3;        // L2 penalty on w (not on v), in units of features^-2
  double tolerance = 1e-9;    // stop when the Newton step's max |change| is below

  Status Validate() const;
};

struct TrainingResult {
  HaarWeights weights;
  double intercept = 0;       // v
  int iterations = 0;
  double log_likelihood = 0;  // at the optimum (without the ridge term)
  int pairs = 0, matches = 0;
  double training_accuracy = 0;  // fraction of pairs with (p > 0.5) == match
};

Result<TrainingResult> TrainWeights(const std::vector<TrainingPair>& pairs,
                                    const TrainingOptions& options = {});

}  // namespace omnimerge::nav
