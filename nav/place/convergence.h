// The synthetic convergence test of Lui & Jarvis 2012, section 4.2.3:
//  1. t nodes in a chain (node t-2 - node t-1 - node t);
//  2. prior p(S = -1) = 0.75, the rest spread equally over the nodes;
//  3. the last node scores `good_score`, every other node `other_score`
//     (the robot stands still at a mapped place, taking the same image);
//  4. the same scores are fed to the filter until it converges (the good
//     node holds the largest posterior) or `max_iterations` pass;
//  5. repeated for t = nodes_min .. nodes_max.
// All nodes are candidates (e = 0): the robot is revisiting, not extending.
#pragma once

#include <optional>
#include <vector>

#include "nav/place/place_filter.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct ConvergenceOptions {
  PlaceFilterOptions filter;   // F, G, H (exclude_recent is forced to 0)
  double good_score = -200;    // D_t (Eq. (1) units)
  double other_score = -190;   // every other node
  int nodes_min = 3;
  int nodes_max = 100;
  int max_iterations = 500;
  double initial_new_place = 0.75;

  Status Validate() const;
};

struct ConvergencePoint {
  int nodes = 0;
  std::optional<int> iterations;  // empty: no convergence within max_iterations
};

Result<std::vector<ConvergencePoint>> RunConvergenceExperiment(const ConvergenceOptions& options);
// One map size.
Result<std::optional<int>> IterationsToConverge(const ConvergenceOptions& options, int nodes);

}  // namespace omnimerge::nav
