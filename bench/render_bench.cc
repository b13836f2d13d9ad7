// Google Benchmark of the catadioptric camera (640 x 512 raw, 512 x 128
// panorama) in the built-in floor world: GL cube-map capture, unwarp, and the
// exact CPU ray tracer as the baseline. `omnimerge bench render --json` is the
// figure recorded in docs/BENCHMARKS.md; this is for profiling the parts.
#include <benchmark/benchmark.h>

#include <memory>
#include <numbers>

#include "nav/omni/panorama.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"

namespace omnimerge {
namespace {

struct Fixture {
  render::NamedScene named;
  std::unique_ptr<render::OmniCamera> cam;
  std::unique_ptr<nav::PanoramaUnwarper> unwarper;
  std::string error;
};

Fixture& Get() {
  static Fixture f = [] {
    Fixture out;
    auto named = render::LoadScene("floor");
    if (!named.ok()) {
      out.error = named.status().message();
      return out;
    }
    out.named = std::move(named).value();
    auto cam = render::OmniCamera::Create(out.named.scene, {});
    if (!cam.ok()) {
      out.error = cam.status().message();
      return out;
    }
    out.cam = std::move(cam).value();
    auto u = nav::PanoramaUnwarper::Create(out.cam->calibration(), 640, 512);
    if (u.ok()) out.unwarper = std::make_unique<nav::PanoramaUnwarper>(std::move(u).value());
    return out;
  }();
  return f;
}

void BM_CaptureGl(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.cam) return state.SkipWithError(f.error.c_str());
  Pose2 X = f.named.start;
  for (auto _ : state) {
    X.theta = NormalizeAngle(X.theta + 0.1);
    auto img = f.cam->Capture(X, Time());
    benchmark::DoNotOptimize(img);
  }
  state.SetLabel(f.cam->renderer());
}
BENCHMARK(BM_CaptureGl)->Unit(benchmark::kMillisecond);

void BM_Unwarp(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.cam || !f.unwarper) return state.SkipWithError(f.error.c_str());
  auto img = f.cam->Capture(f.named.start, Time());
  if (!img.ok()) return state.SkipWithError(img.status().message().c_str());
  for (auto _ : state) {
    auto pano = f.unwarper->Unwarp(*img);
    benchmark::DoNotOptimize(pano);
  }
}
BENCHMARK(BM_Unwarp)->Unit(benchmark::kMillisecond);

void BM_CaptureRayTraceBaseline(benchmark::State& state) {
  Fixture& f = Get();
  if (!f.cam) return state.SkipWithError(f.error.c_str());
  for (auto _ : state) {
    auto img = f.cam->CaptureReference(f.named.start, Time());
    benchmark::DoNotOptimize(img);
  }
}
BENCHMARK(BM_CaptureRayTraceBaseline)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace omnimerge
