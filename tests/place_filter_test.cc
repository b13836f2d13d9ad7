// The rank-based and probabilistic frameworks and the section 4.2.3
// convergence experiment of Lui & Jarvis 2012.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "nav/place/convergence.h"
#include "nav/place/place_filter.h"
#include "nav/place/rank_framework.h"

namespace omnimerge::nav {
namespace {

PlaceGraph Chain(int n) {
  PlaceGraph g;
  std::vector<std::pair<int, int>> e;
  for (int i = 0; i + 1 < n; ++i) e.push_back({i, i + 1});
  EXPECT_TRUE(g.AddMap(n, e).ok());
  return g;
}

TEST(PlaceFilter, TransitionFromANodeFollowsEq6To9) {
  const PlaceGraph g = Chain(5);
  PlaceFilterOptions o;
  o.exclude_recent = 0;
  PlaceFilter f(o, &g);
  ASSERT_TRUE(f.SetPosterior(std::vector<double>{0, 0, 0, 1, 0, 0}).ok());  // all on node 2
  const std::vector<double> flat(5, -190.0);  // sigma = 0: likelihood 1, posterior = prediction
  auto d = f.Update(flat);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->selected_prior, 2);
  const auto& p = f.posterior();
  EXPECT_NEAR(p[0], 0.2, 1e-12);          // p(-1|k) = 0.2 when SI > -1
  EXPECT_NEAR(p[3], 1.6 / (2 + 2.0), 1e-12);  // Eq. (6), N_k = 2
  EXPECT_NEAR(p[2], (0.8 - 0.4) / 2, 1e-12);  // Eq. (8)
  EXPECT_NEAR(p[4], (0.8 - 0.4) / 2, 1e-12);
  EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-12);
}

TEST(PlaceFilter, TransitionFromNewPlaceFollowsEq19And20) {
  const PlaceGraph g = Chain(9);
  PlaceFilterOptions o;
  o.exclude_recent = 1;  // M = 8 candidates
  PlaceFilter f(o, &g);
  const std::vector<double> flat(9, -180.0);
  auto d = f.Update(flat);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->eligible, 8);
  EXPECT_EQ(d->node, -1);
  const auto& p = f.posterior();
  ASSERT_EQ(p.size(), 9u);
  EXPECT_NEAR(p[0], 2.0 / (7 + 2.0), 1e-12);
  for (int j = 1; j <= 8; ++j) EXPECT_NEAR(p[j], (1 - 2.0 / 9.0) / 8, 1e-12);
  EXPECT_NEAR(f.TransitionNewToNew(8, 3), 1.5 / 8.5, 1e-12);  // A = 1.5 when SI > -1
}

TEST(PlaceFilter, LikelihoodIsEq14WithMagnitudes) {
  const PlaceGraph g = Chain(4);
  PlaceFilterOptions o;  // F 5, G 15
  PlaceFilter f(o, &g);
  const std::vector<double> s = {-190, -190, -190, -210};
  const auto st = PlaceFilter::Stats(s);
  EXPECT_NEAR(st.mu_a, -195, 1e-12);
  EXPECT_NEAR(st.sigma, std::sqrt(75.0), 1e-12);
  EXPECT_NEAR(st.mu_in, -190, 1e-12);
  const double pj = 0.01;
  const double b = std::log(15 / pj) / std::log(5.0);
  EXPECT_NEAR(f.LogLikelihood(-210, st, pj, false, -1), std::log(1 + std::pow(20.0, b) / 190), 1e-9);
  EXPECT_EQ(f.LogLikelihood(-190, st, pj, false, -1), 0.0);  // above mu_a - sigma: L = 1
  // Eq. (17): the virtual node's power drops by 0.3 after a loop closure.
  EXPECT_NEAR(f.LogLikelihood(-205, st, pj, true, 2), std::log(1 + std::pow(15.0, b - 0.3) / 190), 1e-9);
  EXPECT_NEAR(f.LogLikelihood(-205, st, pj, true, -1), std::log(1 + std::pow(15.0, b) / 190), 1e-9);
}

TEST(PlaceFilter, FindsARevisitedNodeAcrossTwoLoadedMaps) {
  PlaceGraph g;
  ASSERT_TRUE(g.AddMap(30, {{0, 1}, {1, 2}, {2, 3}}).ok());
  ASSERT_TRUE(g.AddMap(30, {{0, 1}, {1, 2}}).ok());
  EXPECT_FALSE(g.AddMap(3, {{0, 5}}).ok());
  PlaceFilter f(PlaceFilterOptions{}, &g);
  std::vector<double> s(60, -185.0);
  for (int i = 0; i < 60; ++i) s[i] += (i * 37 % 11) * 0.5;  // unremarkable spread
  s[31] = -215;
  Result<PlaceDecision> d = f.Update(s);
  for (int k = 0; k < 3 && d.ok() && d->node != 31; ++k) d = f.Update(s);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->node, 31);
  EXPECT_FALSE(f.Update(std::vector<double>(10, -190)).ok());  // too few scores
  s[5] = std::nan("");
  EXPECT_FALSE(f.Update(s).ok());
}

ConvergenceOptions Seed(double f, double good = -200) {
  ConvergenceOptions o;
  o.filter.f = f;
  o.filter.g = 15;
  o.filter.h = 1.5;
  o.good_score = good;
  o.other_score = -190;
  return o;
}

TEST(PlaceConvergence, Section423ConclusionsHold) {
  // F = 5, G = 15, H = 1.5, D_t = -200: two or three iterations for all but tiny maps.
  auto f5 = RunConvergenceExperiment(Seed(5));
  ASSERT_TRUE(f5.ok());
  ASSERT_EQ(f5->size(), 98u);
  for (const ConvergencePoint& p : *f5) {
    if (p.nodes >= 10) {
      ASSERT_TRUE(p.iterations.has_value()) << p.nodes;
      EXPECT_LE(*p.iterations, 3) << p.nodes;
    }
  }
  // Higher F needs more nodes before it converges at all.
  auto first_converging = [](const std::vector<ConvergencePoint>& v) {
    for (const ConvergencePoint& p : v)
      if (p.iterations) return p.nodes;
    return 1000;
  };
  auto f10 = RunConvergenceExperiment(Seed(10));
  auto f15 = RunConvergenceExperiment(Seed(15));
  ASSERT_TRUE(f10.ok() && f15.ok());
  const int n5 = first_converging(*f5), n10 = first_converging(*f10), n15 = first_converging(*f15);
  EXPECT_LT(n5, n10);
  EXPECT_LT(n10, n15);
  EXPECT_LE(n15, 100);  // F = 15 does converge in large maps (seed: from 86 nodes)
  // Faster as the map grows: once converging, iterations never increase with nodes.
  for (const auto* v : {&*f5, &*f10, &*f15}) {
    int last = 1 << 30;
    for (const ConvergencePoint& p : *v) {
      if (!p.iterations) continue;
      EXPECT_LE(*p.iterations, last) << p.nodes;
      last = *p.iterations;
    }
  }
  // Faster as D_t - mu_in grows (fixed map of 40 nodes, F = 10).
  int prev = 1 << 30;
  for (double good : {-198.0, -200.0, -203.0, -207.0}) {
    auto k = IterationsToConverge(Seed(10, good), 40);
    ASSERT_TRUE(k.ok());
    const int it = k->value_or(1 << 29);
    EXPECT_LE(it, prev) << good;
    prev = it;
  }
  EXPECT_LE(prev, 2);
}

TEST(PlaceRank, TopSUnderThresholdThenGates) {
  std::vector<PlaceMatch> m;
  const float scores[] = {-180, -230, -205, -199, -240, -210, -201};
  for (int i = 0; i < 7; ++i) m.push_back({i, i, scores[i], 0});
  RankOptions o;
  o.top_s = 3;
  auto c = RankCandidates(m, o);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].index, 4);
  EXPECT_EQ(c[1].index, 1);
  EXPECT_EQ(c[2].index, 5);
  o.top_s = 10;
  EXPECT_EQ(RankCandidates(m, o).size(), 5u);  // -240 -230 -210 -205 -201 < -200
  RankGates gates;
  gates.in_uncertainty_circle = [](const PlaceMatch& x) { return x.index != 1; };
  gates.feature_matches = [](const PlaceMatch& x) { return x.index == 5 ? 19 : 40; };  // TS = 19: needs > 19
  c = RankCandidates(m, o, gates);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].index, 4);
  EXPECT_EQ(c[1].index, 2);
  EXPECT_EQ(c[2].index, 6);
  EXPECT_FALSE(RankOptions{.top_s = 0}.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::nav
