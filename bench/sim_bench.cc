// Google Benchmark of the simulator in the built-in floor world: one
// simulated second of the P3-DX with both URG-04LX at 10 Hz and physics at
// 100 Hz, and one 682-beam laser sweep. `omnimerge bench sim --json` is the
// figure recorded in docs/BENCHMARKS.md; this is for profiling the parts.
#include <benchmark/benchmark.h>

#include <memory>

#include "sim/sim_robot.h"
#include "worlds/world_loader.h"

namespace omnimerge {
namespace {

struct NullSink : SensorSink {
  void AddScan(std::string_view, const LaserScan&) override {}
  void AddImage(std::string_view, const OmniImage&) override {}
  void AddOdometry(const Odometry&) override {}
};

std::shared_ptr<const sim::SimModel> Model() {
  static std::shared_ptr<const sim::SimModel> model = [] {
    static worlds::World world = *worlds::LoadWorld("floor");  // outlives the model (slice capture)
    return *sim::SimModel::FromWorld(world, RobotDescription{}, {.seed = 1});
  }();
  return model;
}

void BM_SimulatedSecond(benchmark::State& state) {
  sim::SimulatedRobot robot(Model(), Pose2{6, 5.8, 0});
  NullSink sink;
  Time t;
  for (auto _ : state) {
    (void)robot.base().Send({t, 0.3, 0.1});
    t += Duration::FromSeconds(1.0);
    if (!robot.SpinUntil(t, sink).ok()) state.SkipWithError("SpinUntil failed");
  }
  state.counters["real_time_factor"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                          benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatedSecond)->Unit(benchmark::kMillisecond);

void BM_LaserSweep682(benchmark::State& state) {
  sim::SimulatedRobot robot(Model(), Pose2{6, 5.8, 0});
  for (auto _ : state) benchmark::DoNotOptimize(robot.SimulateScan(0));
  state.counters["rays_per_second"] =
      benchmark::Counter(682.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LaserSweep682)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace omnimerge
