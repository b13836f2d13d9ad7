// omnimerge bench render --json: milliseconds per catadioptric image (raw
// render + panorama unwarp) with one EGL context, against a baseline of the
// exact CPU ray tracer on the same scene, pose and image in the same run.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "app/command.h"
#include "nav/omni/panorama.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"

namespace omnimerge::app {
namespace {

struct Args {
  std::string world = "floor";
  int images = 40;
  int baseline_images = 3;
  int width = 640, height = 512;
  int cube_face = 256;
  std::string egl = "auto";
  bool json = false;
};

double Ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Status Run(const Args& a) {
  if (a.images < 1 || a.baseline_images < 1) return InvalidArgument("--images and --baseline-images must be >= 1");
  using Clock = std::chrono::steady_clock;
  const auto t_setup = Clock::now();
  OM_ASSIGN_OR_RETURN(render::NamedScene named, render::LoadScene(a.world));
  render::OmniCameraOptions o;
  o.width_px = a.width;
  o.height_px = a.height;
  o.cube_face_px = a.cube_face;
  o.egl.kind = a.egl;
  OM_ASSIGN_OR_RETURN(std::unique_ptr<render::OmniCamera> cam, render::OmniCamera::Create(named.scene, o));
  OM_ASSIGN_OR_RETURN(nav::PanoramaUnwarper unwarper,
                      nav::PanoramaUnwarper::Create(cam->calibration(), a.width, a.height));
  const double setup_ms = Ms(t_setup, Clock::now());

  // The robot turns on the spot in steps of 7 degrees: every image differs.
  std::vector<double> total, raw_ms, pano_ms;
  Pose2 X = named.start;
  OM_RETURN_IF_ERROR(cam->Capture(X, Time()).status());  // warm-up (shader JIT, first upload)
  for (int i = 0; i < a.images; ++i) {
    X.theta = NormalizeAngle(X.theta + 7 * std::numbers::pi / 180);
    const auto t0 = Clock::now();
    OM_ASSIGN_OR_RETURN(OmniImage img, cam->Capture(X, Time()));
    const auto t1 = Clock::now();
    OM_ASSIGN_OR_RETURN(nav::Panorama pano, unwarper.Unwarp(img));
    const auto t2 = Clock::now();
    raw_ms.push_back(Ms(t0, t1));
    pano_ms.push_back(Ms(t1, t2));
    total.push_back(Ms(t0, t2));
  }
  std::vector<double> base;
  for (int i = 0; i < a.baseline_images; ++i) {
    const auto t0 = Clock::now();
    OM_ASSIGN_OR_RETURN(OmniImage img, cam->CaptureReference(X, Time()));
    OM_ASSIGN_OR_RETURN(nav::Panorama pano, unwarper.Unwarp(img));
    base.push_back(Ms(t0, Clock::now()));
  }
  const double med = Median(total), base_med = Median(base);
  const nlohmann::json j = {
      {"benchmark", "render"},
      {"world", a.world},
      {"triangles", named.scene.mesh.triangles.size()},
      {"width", a.width},
      {"height", a.height},
      {"panorama", {512, 128}},
      {"cube_face_px", a.cube_face},
      {"faces_rendered", cam->faces_rendered()},
      {"renderer", cam->renderer()},
      {"egl_platform", cam->context() ? cam->context()->platform() : "none"},
      {"images", a.images},
      {"ms_per_image", med},
      {"ms_per_image_min", *std::min_element(total.begin(), total.end())},
      {"ms_raw_median", Median(raw_ms)},
      {"ms_panorama_median", Median(pano_ms)},
      {"setup_ms", setup_ms},
      {"baseline", "exact CPU ray tracer (CaptureReference, cv::parallel_for_) + same unwarp"},
      {"baseline_ms_per_image", base_med},
      {"speedup_vs_baseline", base_med / med},
  };
  std::cout << (a.json ? j.dump(2) : j.dump()) << "\n";
  return Status::Ok();
}

void Add(CommandContext& ctx) {
  auto a = std::make_shared<Args>();
  CLI::App* cmd = ctx.Group("bench", kBenchDescription)
                      ->add_subcommand("render", "Catadioptric camera: ms per raw image + panorama (EGL)");
  cmd->add_option("--world", a->world, "world name or file")->capture_default_str();
  cmd->add_option("--images", a->images, "images to time")->capture_default_str();
  cmd->add_option("--baseline-images", a->baseline_images, "CPU ray-traced images to time")->capture_default_str();
  cmd->add_option("--width", a->width, "raw image width (px)")->capture_default_str();
  cmd->add_option("--height", a->height, "raw image height (px)")->capture_default_str();
  cmd->add_option("--cube-face", a->cube_face, "cube map face (px)")->capture_default_str();
  cmd->add_option("--egl", a->egl, "auto | gpu | surfaceless | software")->capture_default_str();
  cmd->add_flag("--json", a->json, "pretty-print the JSON");
  ctx.OnRun(cmd, [a] { return Run(*a); });
}

OMNIMERGE_COMMAND(bench_render, Add);

}  // namespace
}  // namespace omnimerge::app
