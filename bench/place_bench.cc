// Google Benchmark of the Haar place query (see also `omnimerge bench place`,
// which prints the figures recorded in docs/BENCHMARKS.md).
#include <benchmark/benchmark.h>

#include <random>

#include "nav/place/signature_database.h"

namespace omnimerge::nav {
namespace {

void BM_PlaceQuery(benchmark::State& state, ScorerKind kind) {
  std::mt19937_64 rng(1);
  SignatureDatabase db;
  for (int64_t i = 0; i < state.range(0); ++i) db.Add(RandomSignature(rng));
  ShiftedSignatures q;
  for (int s = 0; s < kNumShifts; ++s) q.shifted.push_back(RandomSignature(rng));
  const HaarWeights w = HaarWeights::Table1();
  for (auto _ : state) benchmark::DoNotOptimize(db.Query(q, w, kind));
  state.SetItemsProcessed(state.iterations() * state.range(0) * kNumShifts);
}

BENCHMARK_CAPTURE(BM_PlaceQuery, auto, ScorerKind::kAuto)->Arg(57)->Arg(10000)->Arg(150000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlaceQuery, popcount, ScorerKind::kPopcount)->Arg(57)->Arg(10000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlaceQuery, naive, ScorerKind::kNaive)->Arg(57)->Arg(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace omnimerge::nav
