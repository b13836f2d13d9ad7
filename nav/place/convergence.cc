#include "nav/place/convergence.h"

#include <cmath>

namespace omnimerge::nav {

Status ConvergenceOptions::Validate() const {
  OM_RETURN_IF_ERROR(filter.Validate());
  if (!std::isfinite(good_score) || !std::isfinite(other_score)) {
    return InvalidArgument("convergence scores must be finite");
  }
  if (nodes_min < 1 || nodes_max < nodes_min) {
    return InvalidArgument("convergence node range " + std::to_string(nodes_min) + ":" +
                           std::to_string(nodes_max) + " is empty or below 1");
  }
  if (max_iterations < 1) return InvalidArgument("convergence max_iterations must be >= 1");
  if (!(initial_new_place >= 0 && initial_new_place < 1)) {
    return InvalidArgument("convergence initial_new_place must be in [0, 1)");
  }
  return Status::Ok();
}

Result<std::optional<int>> IterationsToConverge(const ConvergenceOptions& o, int nodes) {
  OM_RETURN_IF_ERROR(o.Validate());
  PlaceGraph graph;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i + 1 < nodes; ++i) edges.push_back({i, i + 1});
  OM_RETURN_IF_ERROR(graph.AddMap(nodes, edges).status());
  PlaceFilterOptions fo = o.filter;
  fo.exclude_recent = 0;
  PlaceFilter filter(fo, &graph);
  std::vector<double> prior(nodes + 1, (1.0 - o.initial_new_place) / nodes);
  prior[0] = o.initial_new_place;
  OM_RETURN_IF_ERROR(filter.SetPosterior(prior));
  std::vector<double> scores(nodes, o.other_score);
  scores[nodes - 1] = o.good_score;
  for (int it = 1; it <= o.max_iterations; ++it) {
    OM_ASSIGN_OR_RETURN(PlaceDecision d, filter.Update(scores));
    if (d.node == nodes - 1) return std::optional<int>(it);
  }
  return std::optional<int>();
}

Result<std::vector<ConvergencePoint>> RunConvergenceExperiment(const ConvergenceOptions& o) {
  OM_RETURN_IF_ERROR(o.Validate());
  std::vector<ConvergencePoint> out;
  for (int n = o.nodes_min; n <= o.nodes_max; ++n) {
    OM_ASSIGN_OR_RETURN(std::optional<int> k, IterationsToConverge(o, n));
    out.push_back({n, k});
  }
  return out;
}

}  // namespace omnimerge::nav
