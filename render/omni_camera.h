// The simulated catadioptric camera: a pinhole looking up into an equiangular
// mirror (robot/mirror_model.h), rendered headless.
//
// GL path (backend "gl"): per capture, a cube map is rendered at one point on
// the mirror axis (the mean height where the reflected rays cross the axis,
// MirrorModel::AxisCrossingHeight), only the faces the mirror sees, and every
// raw pixel samples it through a direction table computed once from the exact
// mirror geometry. The table holds the exact reflected direction; what the
// single viewpoint leaves out is the mirror's own parallax (the rays leave
// the mirror within a few centimetres of that point).
// Reference path (CaptureReference, or backend "raytrace"): each pixel's
// exact ray, from its point on the mirror surface, traced on the CPU.
//
// Geometry: the pinhole is at height mirror_height_m - r0 above the floor on
// the camera axis at X_WB * X_BC (x, y); the raw image's azimuth beta shows
// base-frame azimuth beta - heading_offset_rad (X_BC.theta is carried in the
// OmniImage but the calibration's heading offset alone orients the image).
// Pixels outside the ring radius_min..radius_max are black (0).
//
// One OmniCamera owns (or shares) one EGL context and keeps its GL objects, so
// many captures cost only the rendering. Not thread-safe; Capture makes the
// context current on the calling thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "render/egl_context.h"
#include "render/lighting.h"
#include "render/scene.h"
#include "robot/measurements.h"
#include "robot/mirror_model.h"

namespace omnimerge::render {

struct OmniCameraOptions {
  int width_px = 640;            // px, raw image (seed 000: 640 x 512)
  int height_px = 512;           // px
  double alpha = 5.0;            // mirror gain
  double r0_m = 0.10;            // m, pinhole to mirror apex
  double focal_px = 0;           // px; 0 = 28 deg above the horizon at radius_max
  double center_u_px = -1;       // px; < 0 = image centre ((width - 1) / 2)
  double center_v_px = -1;       // px; < 0 = image centre ((height - 1) / 2)
  double radius_min_px = 0;      // px; 0 = 60/256 of half the height
  double radius_max_px = 0;      // px; 0 = 245/256 of half the height
  double heading_offset_rad = 0; // rad, image azimuth of the base's +x axis
  double mirror_height_m = 0.75; // m, mirror apex above the floor
  Pose2 X_BC;                    // camera axis in the base frame (x, y used)
  std::string backend = "gl";    // gl | raytrace
  int cube_face_px = 256;        // px, cube map face size (GL)
  bool mipmaps = true;           // mipmapped scene textures (GL)
  EglOptions egl;
  LightingOptions lighting;
  double noise_sigma = 0;        // DN (of 255), Gaussian sensor noise per channel, after blur
  uint64_t noise_seed = 1;       // seed of the noise generator (same seed, same images)
  double blur_sigma_px = 0;      // px, Gaussian optical blur; 0 = none

  // The MirrorCalibration these options describe (auto fields resolved).
  Result<MirrorCalibration> Calibration() const;
  // Sets the mirror fields from a calibration (e.g. a calibration file).
  void SetCalibration(const MirrorCalibration& c);
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("width", width_px, "px");
    v("height", height_px, "px");
    v("alpha", alpha, "mirror gain");
    v("r0", r0_m, "m");
    v("focal", focal_px, "px");
    v("center_u", center_u_px, "px");
    v("center_v", center_v_px, "px");
    v("radius_min", radius_min_px, "px");
    v("radius_max", radius_max_px, "px");
    v("heading_offset", heading_offset_rad, "rad");
    v("mirror_height", mirror_height_m, "m");
    v("pose", X_BC, "[x m, y m, theta rad] in base frame");
    v("backend", backend, "gl | raytrace");
    v("cube_face", cube_face_px, "px");
    v("mipmaps", mipmaps, "bool");
    v("egl", egl, "EGL options");
    v("lighting", lighting, "lighting options");
    v("noise_sigma", noise_sigma, "DN");
    v("noise_seed", noise_seed, "seed");
    v("blur_sigma", blur_sigma_px, "px");
  }
};

class GlOmniRenderer;  // render/gl_omni_renderer.h
class RayTracer;       // render/ray_tracer.h

class OmniCamera {
 public:
  // Fails with a clear Status on an invalid scene (missing texture, mesh
  // without normals or UVs, ...), an impossible mirror (alpha <= 0, ...), or
  // when no EGL context can be made for backend "gl". `context` may be shared
  // by several cameras; null = make one.
  static Result<std::unique_ptr<OmniCamera>> Create(const Scene& scene,
                                                    const OmniCameraOptions& options,
                                                    std::shared_ptr<EglContext> context = nullptr);
  ~OmniCamera();

  // The raw image the camera sees with the base at X_WB (pose in W).
  Result<OmniImage> Capture(const Pose2& X_WB, Time stamp);
  // The exact per-pixel CPU ray-traced image (same geometry, no cube map).
  Result<OmniImage> CaptureReference(const Pose2& X_WB, Time stamp);

  const MirrorCalibration& calibration() const { return model_.calibration(); }
  const MirrorModel& model() const { return model_; }
  const OmniCameraOptions& options() const { return options_; }
  // GL_RENDERER of the context, or "cpu ray tracer".
  std::string renderer() const;
  std::shared_ptr<EglContext> context() const { return context_; }
  // Height of the cube map viewpoint above the pinhole (m) and the largest
  // distance of a reflected ray's axis crossing from it (m): the parallax the
  // GL path ignores.
  double viewpoint_height_K_m() const { return viewpoint_z_K_; }
  double viewpoint_spread_m() const { return viewpoint_spread_; }
  // Number of cube faces rendered per capture (faces the mirror sees).
  int faces_rendered() const;

 private:
  OmniCamera(const OmniCameraOptions& options, const MirrorModel& model);
  OmniImage Blank(const Pose2& X_WB, Time stamp) const;
  void PostProcess(OmniImage* image);
  // Pinhole position (m) in W and the yaw of frame K in W (rad).
  void PinholeInWorld(const Pose2& X_WB, Vec3f* p_W, double* yaw_WK) const;

  OmniCameraOptions options_;
  MirrorModel model_;
  Scene scene_;
  std::shared_ptr<EglContext> context_;
  std::unique_ptr<GlOmniRenderer> gl_;
  std::unique_ptr<RayTracer> tracer_;
  double viewpoint_z_K_ = 0, viewpoint_spread_ = 0;
  uint64_t captures_ = 0;  // noise stream index
};

}  // namespace omnimerge::render
