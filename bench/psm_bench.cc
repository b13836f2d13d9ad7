// Google Benchmark of Polar Scan Matching on seeded simulated pairs (polygon
// rooms, true offsets up to 0.5 m and 20 degrees, identity initial guess), the
// same pairs as `omnimerge bench psm --json` (the figure recorded in
// docs/BENCHMARKS.md); this one is for profiling the parts: one whole match,
// one projection of the current scan into the reference's polar grid, and the
// preparation of one URG-04LX scan as it came (Arg 0) or with a sweep's
// motion put right (Arg 1: 0.5 m/s, 1 rad/s).
// Arg = 0 for the front URG-04LX alone (682 beams), 1 for front + rear
// combined (1364 bins).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "nav/scan/psm.h"
#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

std::vector<testing::ScanPair> Pairs(bool combined) {
  std::mt19937 rng(1);
  std::vector<testing::ScanPair> out;
  for (int k = 0; k < 32; ++k) out.push_back(testing::RandomScanPair(rng, combined));
  return out;
}

void BM_PsmMatch(benchmark::State& state) {
  const std::vector<testing::ScanPair> pairs = Pairs(state.range(0) != 0);
  const PolarScanMatcher psm;
  size_t k = 0;
  int iterations = 0;
  for (auto _ : state) {
    const PsmMatch m = psm.Match(pairs[k].ref, pairs[k].cur);
    iterations += m.iterations;
    benchmark::DoNotOptimize(m);
    k = (k + 1) % pairs.size();
  }
  state.counters["psm_iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PsmMatch)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ProjectScan(benchmark::State& state) {
  const std::vector<testing::ScanPair> pairs = Pairs(state.range(0) != 0);
  std::vector<float> range;
  size_t k = 0;
  for (auto _ : state) {
    ProjectScan(pairs[k].cur, Pose2{0.1, -0.05, 0.1}, pairs[k].ref, &range, nullptr);
    benchmark::DoNotOptimize(range.data());
    k = (k + 1) % pairs.size();
  }
}
BENCHMARK(BM_ProjectScan)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_PrepareScan(benchmark::State& state) {
  std::mt19937 rng(1);
  const testing::PolygonRoom room = testing::RandomRoom(rng);
  testing::LaserModel laser = testing::UrgFront();
  laser.time_increment = 0.1 / 1024;
  // 0: the scan as it came; 1: put on an arc; 2: put along a ramp of its rates.
  const ScanMotion arc{Pose2::Identity(), 0.5, 1.0}, ramp{Pose2::Identity(), 0.4, 0.8, 3.0, 6.0};
  const ScanMotion& motion = state.range(0) == 2 ? ramp : arc;
  const LaserScan scan = testing::CastScan(room, {0.1, -0.2, 0.4}, laser, rng, motion);
  const ScanMotion used = state.range(0) != 0 ? motion : ScanMotion{};
  for (auto _ : state) benchmark::DoNotOptimize(PrepareScan(scan, {}, used));
}
BENCHMARK(BM_PrepareScan)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace omnimerge::nav
