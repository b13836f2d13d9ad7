#include "nav/place/place_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omnimerge::nav {

int PlaceGraph::AddNode() {
  adjacency_.emplace_back();
  return size() - 1;
}

Status PlaceGraph::Connect(int a, int b) {
  if (a < 0 || b < 0 || a >= size() || b >= size()) {
    return InvalidArgument("place graph edge " + std::to_string(a) + "-" + std::to_string(b) +
                           " names a node outside 0.." + std::to_string(size() - 1));
  }
  if (a == b) return InvalidArgument("place graph edge from node " + std::to_string(a) + " to itself");
  auto& na = adjacency_[a];
  if (std::find(na.begin(), na.end(), b) != na.end()) return Status::Ok();
  na.push_back(b);
  adjacency_[b].push_back(a);
  return Status::Ok();
}

Result<int> PlaceGraph::AddMap(int nodes, const std::vector<std::pair<int, int>>& edges) {
  if (nodes < 0) return InvalidArgument("map with a negative node count");
  const int first = size();
  for (const auto& [a, b] : edges) {
    if (a < 0 || b < 0 || a >= nodes || b >= nodes) {
      return InvalidArgument("map edge " + std::to_string(a) + "-" + std::to_string(b) +
                             " names a node outside 0.." + std::to_string(nodes - 1));
    }
  }
  for (int i = 0; i < nodes; ++i) AddNode();
  for (const auto& [a, b] : edges) OM_RETURN_IF_ERROR(Connect(first + a, first + b));
  return first;
}

Status PlaceFilterOptions::Validate() const {
  if (!(f > 1)) return InvalidArgument("place filter F must be > 1 (log F divides), got " + std::to_string(f));
  if (!(g > 0)) return InvalidArgument("place filter G must be > 0, got " + std::to_string(g));
  if (!(h >= 0) || !std::isfinite(h)) return InvalidArgument("place filter H must be >= 0");
  if (!std::isfinite(offset)) return InvalidArgument("place filter offset must be finite");
  if (!(c > 0)) return InvalidArgument("place filter C must be > 0");
  if (exclude_recent < 0) return InvalidArgument("place filter exclude_recent must be >= 0");
  return Status::Ok();
}

PlaceFilter::PlaceFilter(const PlaceFilterOptions& options, const PlaceGraph* graph)
    : o_(options), graph_(graph), posterior_{1.0} {
  OM_CHECK(graph_ != nullptr);
  OM_CHECK(o_.Validate().ok());
}

int PlaceFilter::Eligible() const {
  const int n = graph_->size();
  return n >= o_.exclude_recent ? n - o_.exclude_recent : n;  // e ignored until t >= e
}

double PlaceFilter::TransitionNewToNew(int m, int si) const {
  const double a = si < 0 ? 2.0 : 1.5;
  return a / (m - 1 + a);
}

double PlaceFilter::TransitionNewToNode(int m, int si) const {
  return m > 0 ? (1.0 - TransitionNewToNew(m, si)) / m : 0.0;
}

PlaceFilter::ScoreStats PlaceFilter::Stats(std::span<const double> s) {
  ScoreStats st;
  if (s.empty()) return st;
  double sum = 0;
  for (double d : s) sum += d;
  st.mu_a = sum / s.size();
  double var = 0;
  for (double d : s) var += (d - st.mu_a) * (d - st.mu_a);
  st.sigma = std::sqrt(var / s.size());
  const double thr = st.mu_a - st.sigma;
  double in_sum = 0;
  int in_n = 0;
  for (double d : s) {
    if (d > thr) {
      in_sum += d;
      ++in_n;
    }
  }
  st.informative = st.sigma > 0 && in_n > 0;
  st.mu_in = in_n > 0 ? in_sum / in_n : st.mu_a;
  if (std::abs(st.mu_in) < 1e-12) st.informative = false;
  return st;
}

double PlaceFilter::LogLikelihood(double d, const ScoreStats& st, double p_new_to_node,
                                  bool is_virtual, int si) const {
  if (!st.informative || !(d <= st.mu_a - st.sigma) || p_new_to_node <= 0) return 0.0;
  const double offset = (is_virtual && si >= 0) ? o_.offset : 0.0;
  const double b = std::log(o_.g / p_new_to_node) / std::log(o_.f) - offset;  // Eq. (16)
  const double diff = std::abs(d - st.mu_in);
  if (diff <= 0) return 0.0;
  // log(1 + diff^B / |mu_in|), stable for large arguments.
  const double z = b * std::log(diff) - std::log(std::abs(st.mu_in));
  return z > 30 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
}

Status PlaceFilter::SetPosterior(std::span<const double> p) {
  if (p.size() != static_cast<size_t>(Eligible()) + 1) {
    return InvalidArgument("posterior needs " + std::to_string(Eligible() + 1) + " entries, got " +
                           std::to_string(p.size()));
  }
  double sum = 0;
  for (double v : p) {
    if (!(v >= 0) || !std::isfinite(v)) return InvalidArgument("posterior entries must be >= 0");
    sum += v;
  }
  if (!(sum > 0)) return InvalidArgument("posterior sums to 0");
  posterior_.assign(p.begin(), p.end());
  for (double& v : posterior_) v /= sum;
  return Status::Ok();
}

Result<PlaceDecision> PlaceFilter::Update(std::span<const double> scores) {
  const int m = Eligible();
  if (scores.size() < static_cast<size_t>(m)) {
    return InvalidArgument("place filter needs a score for each of the " + std::to_string(m) +
                           " eligible nodes, got " + std::to_string(scores.size()));
  }
  for (int i = 0; i < m; ++i) {
    if (!std::isfinite(scores[i])) {
      return InvalidArgument("place filter: score of node " + std::to_string(i) + " is not finite");
    }
  }
  if (posterior_.size() < static_cast<size_t>(m) + 1) posterior_.resize(m + 1, 0.0);
  if (posterior_.size() > static_cast<size_t>(m) + 1) posterior_.resize(m + 1);  // graph shrank: never
  const int si = static_cast<int>(std::max_element(posterior_.begin(), posterior_.end()) -
                                  posterior_.begin()) - 1;
  // Prediction, Eq. (5) with Appendix A.
  std::vector<double> pred(m + 1, 0.0);
  const double p_nn = m > 0 ? TransitionNewToNew(m, si) : 1.0;
  const double p_nj = TransitionNewToNode(m, si);
  pred[0] += posterior_[0] * p_nn;
  for (int j = 0; j < m; ++j) pred[1 + j] += posterior_[0] * p_nj;
  for (int k = 0; k < m; ++k) {
    const double pk = posterior_[1 + k];
    if (pk == 0) continue;
    int nk = 0;
    for (int j : graph_->neighbours(k)) nk += j < m ? 1 : 0;
    const double p_nc = si < 0 ? (nk + 1.0) / (nk + 2.0) : 0.8;
    const double stay = p_nc * o_.c / (nk + o_.c);
    pred[0] += pk * (1.0 - p_nc);
    pred[1 + k] += pk * stay;
    if (nk > 0) {
      const double move = (p_nc - stay) / nk;
      for (int j : graph_->neighbours(k)) {
        if (j < m) pred[1 + j] += pk * move;
      }
    }
  }
  // Likelihood, Eq. (14)-(18), in log space.
  const ScoreStats st = Stats(scores.subspan(0, m));
  std::vector<double> logp(m + 1);
  const double virtual_score = st.mu_a - o_.h * st.sigma;
  const double kNegInf = -std::numeric_limits<double>::infinity();
  auto log_or_neg_inf = [&](double v) { return v > 0 ? std::log(v) : kNegInf; };
  logp[0] = log_or_neg_inf(pred[0]) + LogLikelihood(virtual_score, st, p_nj, true, si);
  for (int j = 0; j < m; ++j) {
    logp[1 + j] = log_or_neg_inf(pred[1 + j]) + LogLikelihood(scores[j], st, p_nj, false, si);
  }
  const double mx = *std::max_element(logp.begin(), logp.end());
  double sum = 0;
  for (int i = 0; i <= m; ++i) {
    posterior_[i] = std::exp(logp[i] - mx);
    sum += posterior_[i];
  }
  for (double& v : posterior_) v /= sum;
  PlaceDecision d;
  const int best = static_cast<int>(std::max_element(posterior_.begin(), posterior_.end()) -
                                    posterior_.begin());
  d.node = best - 1;
  d.probability = posterior_[best];
  d.selected_prior = si;
  d.eligible = m;
  return d;
}

}  // namespace omnimerge::nav
