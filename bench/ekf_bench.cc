// Google Benchmark of one EKF update (Eq. 2, Joseph form) and one prediction
// on a state of Arg reference scans (state size 3 + 3 Arg), built as
// `omnimerge bench ekf --landmarks N --json` builds it (the same workload,
// nav/slam/testing/ekf_workload.h; the figure recorded in
// docs/BENCHMARKS.md); for profiling the O(n^2) covariance update. And updates
// of the references around a point moving back along the path, full (Arg 0)
// and compressed (Arg = active references; the pending terms' full updates
// included), as `bench ekf` reports them in `local_update_ms`.
#include <benchmark/benchmark.h>

#include <random>

#include "nav/slam/ekf_slam.h"
#include "nav/slam/testing/ekf_workload.h"

namespace omnimerge::nav {
namespace {

EkfSlam MakeState(int landmarks, int active = 0) { return std::move(*testing::StraightPathFilter(landmarks, active)); }

void BM_EkfUpdate(benchmark::State& state) {
  const int landmarks = static_cast<int>(state.range(0));
  EkfSlam slam = MakeState(landmarks);
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0, 0.01);
  for (auto _ : state) {
    benchmark::DoNotOptimize(testing::NoisyUpdate(slam, static_cast<int>(rng() % landmarks), rng, N));
    state.PauseTiming();
    slam.Predict(0.05, 0.05);  // keeps the covariance from collapsing
    state.ResumeTiming();
  }
  state.counters["state_size"] = slam.state_size();
}
BENCHMARK(BM_EkfUpdate)->Arg(250)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_EkfLocalUpdate(benchmark::State& state) {
  const int landmarks = 1000;
  EkfSlam slam = MakeState(landmarks, static_cast<int>(state.range(0)));
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0, 0.01);
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(testing::NoisyUpdate(slam, testing::LocalReference(landmarks, k++, rng), rng, N));
    slam.Predict(0.05, 0.05);
  }
}
BENCHMARK(BM_EkfLocalUpdate)->Arg(0)->Arg(40)->Unit(benchmark::kMillisecond);

void BM_EkfPredict(benchmark::State& state) {
  EkfSlam slam = MakeState(static_cast<int>(state.range(0)));
  for (auto _ : state) slam.Predict(0.05, 0.0501);
  benchmark::DoNotOptimize(slam.robot_pose());
}
BENCHMARK(BM_EkfPredict)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace omnimerge::nav
