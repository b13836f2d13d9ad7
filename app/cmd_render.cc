// omnimerge render --world NAME_OR_FILE --pose X,Y,THETA --raw raw.png --panorama pano.png
//   The simulated catadioptric camera's raw image and its panorama, with a
//   sidecar JSON (pose, calibration, conventions) next to each PNG.
// omnimerge unwarp --calibration FILE --raw IN.png --panorama OUT.png
//   The same unwarping for any raw image (a real camera's), from a
//   calibration file (docs/camera.md).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>

#include "app/command.h"
#include "app/output.h"
#include "config/yaml_loader.h"
#include "nav/omni/panorama.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"
#include "robot/file_io.h"
#include "robot/mirror_model.h"

namespace omnimerge::app {
namespace {

constexpr int kSidecarVersion = 1;

struct RenderArgs {
  std::string world = "floor";
  std::string pose;             // "x,y,theta" (m, m, rad); empty = the world's start pose
  std::string raw, panorama;
  std::string camera_yaml;      // OmniCameraOptions
  std::string calibration;      // calibration file: overrides the mirror fields
  std::string write_calibration;
  std::string backend;          // "" = the camera options'
  double exposure = 0, intensity = -1, noise = -1, blur = -1;
  bool lamps_off = false;
  int64_t seed = -1;
  int width = 0, height = 0;
  int pano_width = 512, pano_height = 128;
  bool json = false;
};

Result<Pose2> ParsePose(const std::string& text) {
  double v[3];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3) {
    return InvalidArgument("--pose: expected X,Y,THETA (m, m, rad), got '" + text + "'");
  }
  const Pose2 p{v[0], v[1], NormalizeAngle(v[2])};
  if (!p.IsFinite()) return InvalidArgument("--pose: not finite: '" + text + "'");
  return p;
}

nlohmann::json CalibrationJson(const MirrorCalibration& c) {
  return {{"alpha", c.alpha},           {"r0_m", c.r0_m},
          {"focal_px", c.focal_px},     {"center_u_px", c.center_u_px},
          {"center_v_px", c.center_v_px}, {"radius_min_px", c.radius_min_px},
          {"radius_max_px", c.radius_max_px}, {"heading_offset_rad", c.heading_offset_rad}};
}

nlohmann::json PanoramaJson(const nav::PanoramaUnwarper& u) {
  return {{"width", u.options().width},
          {"height", u.options().height},
          {"heading_column", u.ColumnOfBaseAzimuth(0)},
          {"azimuth", "base-frame azimuth psi_B(c) = 2 pi (W/2 - c) / W: counter-clockwise = decreasing column"},
          {"horizon_row", u.HorizonRow()},
          {"elevation_top_rad", u.ElevationOfRow(-0.5)},
          {"elevation_bottom_rad", u.ElevationOfRow(u.options().height - 0.5)}};
}

// "dir/raw.png" -> "dir/raw.json".
std::string SidecarPath(const std::string& png) {
  return std::filesystem::path(png).replace_extension(".json").string();
}

Status WriteRgbPng(const std::string& path, int w, int h, int channels, const std::vector<uint8_t>& px) {
  cv::Mat m(h, w, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<uint8_t*>(px.data()));
  if (channels != 3) return WritePngFile(path, m);
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return WritePngFile(path, bgr);
}

Status RunRender(const RenderArgs& a) {
  if (a.raw.empty() && a.panorama.empty()) return InvalidArgument("give --raw and/or --panorama");
  render::OmniCameraOptions options;
  if (!a.camera_yaml.empty()) {
    OM_ASSIGN_OR_RETURN(options, config::LoadYamlFile<render::OmniCameraOptions>(a.camera_yaml));
  }
  if (!a.calibration.empty()) {
    OM_ASSIGN_OR_RETURN(MirrorCalibrationFile f, config::LoadYamlFile<MirrorCalibrationFile>(a.calibration));
    options.width_px = f.width_px;
    options.height_px = f.height_px;
    options.mirror_height_m = f.mirror_height_m;
    options.SetCalibration(f.ToCalibration());
  }
  if (a.width > 0) options.width_px = a.width;
  if (a.height > 0) options.height_px = a.height;
  if (!a.backend.empty()) options.backend = a.backend;
  if (a.exposure > 0) options.lighting.exposure = a.exposure;
  if (a.intensity >= 0) options.lighting.intensity = a.intensity;
  if (a.lamps_off) options.lighting.lamps_off = true;
  if (a.noise >= 0) options.noise_sigma = a.noise;
  if (a.blur >= 0) options.blur_sigma_px = a.blur;
  if (a.seed >= 0) options.noise_seed = static_cast<uint64_t>(a.seed);
  OM_RETURN_IF_ERROR(options.Validate());

  OM_ASSIGN_OR_RETURN(render::NamedScene named, render::LoadScene(a.world));
  Pose2 X_WB = named.start;
  if (!a.pose.empty()) {
    OM_ASSIGN_OR_RETURN(X_WB, ParsePose(a.pose));
  }
  OM_ASSIGN_OR_RETURN(std::unique_ptr<render::OmniCamera> cam, render::OmniCamera::Create(named.scene, options));
  OM_ASSIGN_OR_RETURN(OmniImage img, cam->Capture(X_WB, Time()));
  OM_ASSIGN_OR_RETURN(nav::PanoramaUnwarper unwarper,
                      nav::PanoramaUnwarper::Create(img.calibration, img.width, img.height,
                                                    {.width = a.pano_width, .height = a.pano_height}));
  nlohmann::json side = {
      {"format", "omnimerge-omni-image"},
      {"version", kSidecarVersion},
      {"world", a.world},
      {"pose_W", {X_WB.x, X_WB.y, X_WB.theta}},
      {"camera_X_BC", {img.X_BC.x, img.X_BC.y, img.X_BC.theta}},
      {"mirror_height_m", img.mirror_height_m},
      {"stamp_ns", img.stamp.nanoseconds()},
      {"renderer", cam->renderer()},
      {"calibration", CalibrationJson(img.calibration)},
      {"raw", {{"file", a.raw.empty() ? "" : std::filesystem::path(a.raw).filename().string()},
               {"width", img.width}, {"height", img.height}}},
      {"panorama", PanoramaJson(unwarper)},
      {"lighting", {{"intensity", options.lighting.intensity}, {"lamps_off", options.lighting.lamps_off},
                    {"exposure", options.lighting.exposure}}},
      {"noise_sigma", options.noise_sigma}, {"noise_seed", options.noise_seed},
      {"blur_sigma_px", options.blur_sigma_px}};
  if (!a.raw.empty()) {
    OM_RETURN_IF_ERROR(WriteRgbPng(a.raw, img.width, img.height, img.channels, img.pixels));
    OM_RETURN_IF_ERROR(WriteJsonFile(SidecarPath(a.raw), side));
  }
  if (!a.panorama.empty()) {
    OM_ASSIGN_OR_RETURN(nav::Panorama pano, unwarper.Unwarp(img));
    OM_RETURN_IF_ERROR(WriteRgbPng(a.panorama, pano.width, pano.height, pano.channels, pano.pixels));
    side["panorama"]["file"] = std::filesystem::path(a.panorama).filename().string();
    if (SidecarPath(a.panorama) != SidecarPath(a.raw)) {
      OM_RETURN_IF_ERROR(WriteJsonFile(SidecarPath(a.panorama), side));
    }
  }
  if (!a.write_calibration.empty()) {
    OM_RETURN_IF_ERROR(WriteFileAtomically(
        a.write_calibration, MirrorCalibrationToYaml(MirrorCalibrationFile::From(
                                 img.calibration, img.width, img.height, img.mirror_height_m))));
  }
  std::cout << (a.json ? side.dump(2) : side.dump()) << "\n";
  return Status::Ok();
}

struct UnwarpArgs {
  std::string calibration, raw, panorama;
  int width = 512, height = 128;
  bool grey = false;
};

Status RunUnwarp(const UnwarpArgs& a) {
  OM_ASSIGN_OR_RETURN(MirrorCalibrationFile f, config::LoadYamlFile<MirrorCalibrationFile>(a.calibration));
  const cv::Mat raw = cv::imread(a.raw, cv::IMREAD_COLOR);
  if (raw.empty()) return NotFound("cannot read image '" + a.raw + "'");
  if (raw.cols != f.width_px || raw.rows != f.height_px) {
    return InvalidArgument("'" + a.raw + "' is " + std::to_string(raw.cols) + " x " +
                           std::to_string(raw.rows) + " px; the calibration '" + a.calibration +
                           "' is for " + std::to_string(f.width_px) + " x " + std::to_string(f.height_px));
  }
  OM_ASSIGN_OR_RETURN(nav::PanoramaUnwarper u,
                      nav::PanoramaUnwarper::Create(f.ToCalibration(), f.width_px, f.height_px,
                                                    {.width = a.width, .height = a.height, .grey = a.grey}));
  cv::Mat pano;  // BGR in, BGR out: the remap does not mix channels
  OM_RETURN_IF_ERROR(u.Unwarp(raw, &pano));
  OM_RETURN_IF_ERROR(WritePngFile(a.panorama, pano));
  std::cout << nlohmann::json{{"panorama", PanoramaJson(u)}}.dump() << "\n";
  return Status::Ok();
}

void AddRender(CommandContext& ctx) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = ctx.root.add_subcommand(
      "render", "Render the catadioptric camera's raw image and panorama at a pose (docs/camera.md)");
  cmd->add_option("--world", a->world, "built-in world, world file, or coloured_box_room / textured_box_room")
      ->capture_default_str();
  cmd->add_option("--pose", a->pose, "base pose X,Y,THETA in W (m, m, rad); default: the world's start pose");
  cmd->add_option("--raw", a->raw, "raw image PNG to write (+ sidecar .json)");
  cmd->add_option("--panorama", a->panorama, "panorama PNG to write (+ sidecar .json)");
  cmd->add_option("--camera", a->camera_yaml, "camera options YAML (render::OmniCameraOptions)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibration", a->calibration, "calibration file to render with")->check(CLI::ExistingFile);
  cmd->add_option("--write-calibration", a->write_calibration, "write the calibration file used");
  cmd->add_option("--backend", a->backend, "gl (cube map, EGL) or raytrace (exact, CPU)");
  cmd->add_option("--width", a->width, "raw image width (px)");
  cmd->add_option("--height", a->height, "raw image height (px)");
  cmd->add_option("--pano-width", a->pano_width, "panorama width (px)")->capture_default_str();
  cmd->add_option("--pano-height", a->pano_height, "panorama height (px)")->capture_default_str();
  cmd->add_option("--exposure", a->exposure, "camera gain");
  cmd->add_option("--intensity", a->intensity, "scale of every light");
  cmd->add_flag("--lamps-off", a->lamps_off, "switch point and directional lights off");
  cmd->add_option("--noise", a->noise, "sensor noise sigma (DN)");
  cmd->add_option("--seed", a->seed, "noise seed");
  cmd->add_option("--blur", a->blur, "Gaussian blur sigma (px)");
  cmd->add_flag("--json", a->json, "pretty-print the sidecar JSON");
  ctx.OnRun(cmd, [a] { return RunRender(*a); });
}

void AddUnwarp(CommandContext& ctx) {
  auto a = std::make_shared<UnwarpArgs>();
  CLI::App* cmd = ctx.root.add_subcommand(
      "unwarp", "Unwarp a raw catadioptric image (simulated or real) to a panorama from a calibration file");
  cmd->add_option("--calibration", a->calibration, "calibration YAML (docs/camera.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--raw", a->raw, "raw image (PNG, JPEG, ...)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--panorama", a->panorama, "panorama PNG to write")->required();
  cmd->add_option("--width", a->width, "panorama width (px)")->capture_default_str();
  cmd->add_option("--height", a->height, "panorama height (px)")->capture_default_str();
  cmd->add_flag("--grey", a->grey, "one grey channel");
  ctx.OnRun(cmd, [a] { return RunUnwarp(*a); });
}

OMNIMERGE_COMMAND(render, AddRender);
OMNIMERGE_COMMAND(unwarp, AddUnwarp);

}  // namespace
}  // namespace omnimerge::app
