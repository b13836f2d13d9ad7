// The probabilistic framework of Lui & Jarvis 2012 (seed 001, section 4.2;
// seed 000 section IV.B-D): a discrete Bayes filter over "new place" (-1) and
// every node of one or more topological maps.
//
//   p(S_t | I^t) = eta L*(S_t | I_t) sum_k p(S_t | S_{t-1} = k) p(S_{t-1} = k | I^{t-1})   (4), (5)
//
// Nodes. PlaceGraph holds every node of the loaded maps and of the current
// run (global indices 0..N-1, in the order added; loaded maps first) with the
// bidirectional edges of the topological maps. The newest `exclude_recent`
// (e) nodes are not candidates (Eq. (5): k = -1 .. t-e); e is ignored while
// there are fewer nodes than e. M = N - e eligible nodes; entries that become
// eligible start with probability 0.
//
// State transition, Appendix A of seed 001 (Eq. (19)-(28)), with t - e + 1 = M:
//   p(-1 | -1) = A / (M - 1 + A),  A = 2.0 if SI = -1, 1.5 if SI > -1     (19), (23)
//   p(j | -1)  = (1 - p(-1 | -1)) / M                                   (20), (24)
//   p(-1 | k)  = 1 - P_nc(k)                                            (21), (26)
//   P_nc(k)    = (N_k + 1) / (N_k + 2) if SI = -1, 0.8 if SI > -1       (25)
//   p(k | k)   = P_nc(k) C / (N_k + C), C = 2                            (22), (27)
//   p(j | k)   = (P_nc(k) - p(k | k)) / N_k for j a neighbour of k       (22), (28)
// Reading of (25): the appendix prints 0.2 for SI > -1, but section 4.2.1
// gives p(-1 | k) = 0.2 and Eq. (6), (8) (1.6 / (N_k + 2) = 0.8 C / (N_k + C))
// need P_nc = 0.8; the 0.2 of (25) is P_c. N_k counts eligible neighbours, so
// every row sums to 1. SI is the argmax of the prior posterior p(S_{t-1}|I^{t-1}).
//
// Likelihood-like function, Eq. (14)-(18), read as follows. Scores D_i are
// Eq. (1) scores (negative; smaller is better). mu_a and sigma are the mean
// and (population) standard deviation of the M node scores; H_t = nodes with
// D_i <= mu_a - sigma; mu_in is the mean of the other ("inlier", i.e.
// unremarkable) scores. Because the scores are negative the differences are
// taken as magnitudes:
//   L*(S_t = i | I_t) = (|D_i - mu_in|^B + |mu_in|) / |mu_in|  if D_i <= mu_a - sigma     (14)
//                     = 1                                     otherwise
//   G = F^B p(S_t = j | S_{t-1} = -1)  =>                                                  (15)
//   B = log(G / p(S_t = j | S_{t-1} = -1)) / log(F) - offset                               (16)
//   offset = 0.3 for i = -1 when SI > -1, else 0                                           (17)
//   D_{-1} = mu_a - H sigma  (the virtual "new place" image's score)                     (18)
// and D_{-1} goes through Eq. (14) like any other score (it qualifies
// whenever H >= 1). p(S_t = j | S_{t-1} = -1) is Eq. (20) for this step.
// When all scores are equal (sigma = 0) or no inlier is left, every L* is 1.
// Products are formed in log space, so no overflow for any B.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "robot/status.h"

namespace omnimerge::nav {

class PlaceGraph {
 public:
  int AddNode();  // returns the node's global index
  Status Connect(int a, int b);  // undirected edge; a != b, both exist
  // Appends a whole map: `nodes` nodes with edges among them (local indices);
  // returns the global index of its first node.
  Result<int> AddMap(int nodes, const std::vector<std::pair<int, int>>& edges);
  int size() const { return static_cast<int>(adjacency_.size()); }
  const std::vector<int>& neighbours(int node) const { return adjacency_.at(node); }

 private:
  std::vector<std::vector<int>> adjacency_;
};

struct PlaceFilterOptions {
  double f = 5;              // F: what |D_i - mu_in| counts as discriminative (score units)
  double g = 15;             // G: Eq. (15)
  double h = 1.5;            // H: virtual node score mu_a - H sigma, Eq. (18)
  double offset = 0.3;       // Eq. (17)
  double c = 2.0;            // C of Eq. (27)
  int exclude_recent = 1;    // e: newest nodes that cannot be matched
  // Before the first update the posterior is all "new place": p(S = -1) = 1.

  Status Validate() const;
  template <class V>
  void Fields(V& v) {
    v("f", f, "F: discriminative score difference (score units)");
    v("g", g, "G: Eq. (15) gain");
    v("h", h, "H: virtual node score = mean - H sigma");
    v("offset", offset, "power-factor offset after a loop closure, Eq. (17)");
    v("c", c, "C of Eq. (27)");
    v("exclude_recent", exclude_recent, "e: newest nodes excluded");
  }
};

struct PlaceDecision {
  int node = -1;             // argmax of the posterior: -1 = new place
  double probability = 0;    // its posterior probability
  int selected_prior = -1;   // SI used for this step
  int eligible = 0;          // M
};

class PlaceFilter {
 public:
  PlaceFilter(const PlaceFilterOptions& options, const PlaceGraph* graph);

  // One step of Eq. (4)-(5). `scores[i]` is node i's score (best over
  // shifts) for i < graph->size(); entries beyond M = N - e are ignored.
  // Errors: fewer scores than eligible nodes, or a non-finite score.
  Result<PlaceDecision> Update(std::span<const double> scores);

  // Replaces the prior posterior (index 0 = new place, then nodes 0..M-1);
  // normalised here. For experiments such as section 4.2.3.
  Status SetPosterior(std::span<const double> p);
  // Posterior after the last update: [0] = new place, [1 + i] = node i.
  const std::vector<double>& posterior() const { return posterior_; }

  // Pieces of the model, exposed for tests.
  double TransitionNewToNew(int eligible, int si) const;   // p(-1|-1)
  double TransitionNewToNode(int eligible, int si) const;  // p(j|-1)
  // log L* of Eq. (14) for score d (virtual: is_virtual applies Eq. (17)).
  struct ScoreStats {
    double mu_a = 0, sigma = 0, mu_in = 0;
    bool informative = false;
  };
  static ScoreStats Stats(std::span<const double> scores);
  double LogLikelihood(double d, const ScoreStats& st, double p_node_from_new, bool is_virtual,
                       int si) const;

 private:
  int Eligible() const;
  PlaceFilterOptions o_;
  const PlaceGraph* graph_;
  std::vector<double> posterior_;  // size 1 + M
};

}  // namespace omnimerge::nav
