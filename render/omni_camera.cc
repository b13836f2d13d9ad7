#include "render/omni_camera.h"

#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "render/gl_omni_renderer.h"
#include "render/ray_tracer.h"

namespace omnimerge::render {

Result<MirrorCalibration> OmniCameraOptions::Calibration() const {
  if (width_px <= 0 || height_px <= 0 || width_px > 8192 || height_px > 8192) {
    return InvalidArgument("camera image size " + std::to_string(width_px) + " x " +
                           std::to_string(height_px) + " px is not in 1..8192");
  }
  MirrorCalibration c = DefaultMirrorCalibration(width_px, height_px);
  c.alpha = alpha;
  c.r0_m = r0_m;
  if (radius_min_px > 0) c.radius_min_px = radius_min_px;
  if (radius_max_px > 0) c.radius_max_px = radius_max_px;
  if (center_u_px >= 0) c.center_u_px = center_u_px;
  if (center_v_px >= 0) c.center_v_px = center_v_px;
  c.heading_offset_rad = heading_offset_rad;
  if (focal_px > 0) {
    c.focal_px = focal_px;
  } else if (alpha > 0) {
    c.focal_px = c.radius_max_px / std::tan((std::numbers::pi / 2 + 28 * std::numbers::pi / 180) / alpha);
  }
  OM_RETURN_IF_ERROR(ValidateMirrorCalibration(c));
  return c;
}

void OmniCameraOptions::SetCalibration(const MirrorCalibration& c) {
  alpha = c.alpha;
  r0_m = c.r0_m;
  focal_px = c.focal_px;
  center_u_px = c.center_u_px;
  center_v_px = c.center_v_px;
  radius_min_px = c.radius_min_px;
  radius_max_px = c.radius_max_px;
  heading_offset_rad = c.heading_offset_rad;
}

Status OmniCameraOptions::Validate() const {
  OM_ASSIGN_OR_RETURN(MirrorCalibration c, Calibration());
  if (!(std::isfinite(mirror_height_m) && mirror_height_m > r0_m)) {
    return InvalidArgument("camera mirror_height (" + std::to_string(mirror_height_m) +
                           " m) must exceed r0 (" + std::to_string(r0_m) + " m)");
  }
  if (!X_BC.IsFinite()) return InvalidArgument("camera pose is not finite");
  if (backend != "gl" && backend != "raytrace") {
    return InvalidArgument("camera backend must be 'gl' or 'raytrace', got '" + backend + "'");
  }
  if (cube_face_px < 16 || cube_face_px > 4096) {
    return InvalidArgument("camera cube_face must be in 16..4096 px, got " + std::to_string(cube_face_px));
  }
  if (!(std::isfinite(noise_sigma) && noise_sigma >= 0)) return InvalidArgument("camera noise_sigma must be >= 0");
  if (!(std::isfinite(blur_sigma_px) && blur_sigma_px >= 0)) return InvalidArgument("camera blur_sigma must be >= 0");
  OM_RETURN_IF_ERROR(egl.Validate());
  return lighting.Validate();
}

OmniCamera::OmniCamera(const OmniCameraOptions& options, const MirrorModel& model)
    : options_(options), model_(model) {}

OmniCamera::~OmniCamera() {
  if (gl_ && context_ && context_->MakeCurrent().ok()) gl_.reset();
}

Result<std::unique_ptr<OmniCamera>> OmniCamera::Create(const Scene& scene,
                                                       const OmniCameraOptions& options,
                                                       std::shared_ptr<EglContext> context) {
  OM_RETURN_IF_ERROR(options.Validate());
  OM_RETURN_IF_ERROR(scene.Validate());
  OM_ASSIGN_OR_RETURN(MirrorCalibration calibration, options.Calibration());
  OM_ASSIGN_OR_RETURN(MirrorModel model, MirrorModel::Create(calibration));
  std::unique_ptr<OmniCamera> cam(new OmniCamera(options, model));
  cam->scene_ = scene;
  OM_ASSIGN_OR_RETURN(RayTracer tracer, RayTracer::Create(scene, options.lighting));
  cam->tracer_ = std::make_unique<RayTracer>(std::move(tracer));

  // Direction table in the base-aligned cube frame Q, and the viewpoint.
  const int w = options.width_px, h = options.height_px;
  std::vector<float> table(static_cast<size_t>(w) * h * 4, 0.0f);
  const double ch = std::cos(-calibration.heading_offset_rad), sh = std::sin(-calibration.heading_offset_rad);
  double z_sum = 0, z_min = 1e9, z_max = -1e9;
  int64_t count = 0;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (!model.InRing(i, j)) continue;
      const MirrorRay ray = model.PixelRay(i, j);
      const MirrorVec3& d = ray.direction_K;
      float* t = &table[(static_cast<size_t>(j) * w + i) * 4];
      t[0] = static_cast<float>(ch * d.x - sh * d.y);
      t[1] = static_cast<float>(sh * d.x + ch * d.y);
      t[2] = static_cast<float>(d.z);
      t[3] = 1;
      const double z = model.AxisCrossingHeight(ray.theta);
      z_sum += z;
      z_min = std::min(z_min, z);
      z_max = std::max(z_max, z);
      ++count;
    }
  }
  if (count == 0) return InvalidArgument("camera: the mirror ring holds no pixel of the image");
  cam->viewpoint_z_K_ = z_sum / count;
  cam->viewpoint_spread_ = std::max(z_max - cam->viewpoint_z_K_, cam->viewpoint_z_K_ - z_min);

  if (options.backend == "gl") {
    if (!context) {
      OM_ASSIGN_OR_RETURN(std::unique_ptr<EglContext> made, EglContext::Create(options.egl));
      context = std::move(made);
    }
    OM_RETURN_IF_ERROR(context->MakeCurrent());
    cam->context_ = context;
    GlOmniRenderer::Config config{w, h, options.cube_face_px, options.mipmaps};
    OM_ASSIGN_OR_RETURN(cam->gl_, GlOmniRenderer::Create(scene, MakeShadingLights(scene, options.lighting),
                                                         table, config));
  }
  return cam;
}

std::string OmniCamera::renderer() const {
  return context_ ? context_->renderer() : std::string("cpu ray tracer");
}

int OmniCamera::faces_rendered() const { return gl_ ? gl_->faces_rendered() : 0; }

void OmniCamera::PinholeInWorld(const Pose2& X_WB, Vec3f* p_W, double* yaw_WK) const {
  const Point2 axis_W = X_WB * Point2{options_.X_BC.x, options_.X_BC.y};
  *p_W = {static_cast<float>(axis_W.x), static_cast<float>(axis_W.y),
          static_cast<float>(options_.mirror_height_m - options_.r0_m)};
  *yaw_WK = X_WB.theta - model_.calibration().heading_offset_rad;
}

OmniImage OmniCamera::Blank(const Pose2& X_WB, Time stamp) const {
  OmniImage img;
  img.stamp = stamp;
  img.X_BC = options_.X_BC;
  img.mirror_height_m = options_.mirror_height_m;
  img.calibration = model_.calibration();
  img.width = options_.width_px;
  img.height = options_.height_px;
  img.channels = 3;
  img.pixels.assign(static_cast<size_t>(img.width) * img.height * 3, 0);
  return img;
}

Result<OmniImage> OmniCamera::Capture(const Pose2& X_WB, Time stamp) {
  if (!X_WB.IsFinite()) return InvalidArgument("camera capture: pose " + X_WB.ToString() + " is not finite");
  if (!gl_) return CaptureReference(X_WB, stamp);
  OM_RETURN_IF_ERROR(context_->MakeCurrent());
  OmniImage img = Blank(X_WB, stamp);
  Vec3f p_W;
  double yaw_WK;
  PinholeInWorld(X_WB, &p_W, &yaw_WK);
  const Vec3f centre{p_W[0], p_W[1], p_W[2] + static_cast<float>(viewpoint_z_K_)};
  OM_RETURN_IF_ERROR(gl_->Render(centre, X_WB.theta, img.pixels.data()));
  PostProcess(&img);
  return img;
}

Result<OmniImage> OmniCamera::CaptureReference(const Pose2& X_WB, Time stamp) {
  if (!X_WB.IsFinite()) return InvalidArgument("camera capture: pose " + X_WB.ToString() + " is not finite");
  OmniImage img = Blank(X_WB, stamp);
  Vec3f p_W;
  double yaw_WK;
  PinholeInWorld(X_WB, &p_W, &yaw_WK);
  const double c = std::cos(yaw_WK), s = std::sin(yaw_WK);
  const int w = img.width;
  cv::parallel_for_(cv::Range(0, img.height), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < w; ++i) {
        if (!model_.InRing(i, j)) continue;
        const MirrorRay ray = model_.PixelRay(i, j);
        const MirrorVec3& o = ray.origin_K;
        const MirrorVec3& d = ray.direction_K;
        const Vec3f origin{static_cast<float>(p_W[0] + c * o.x - s * o.y),
                           static_cast<float>(p_W[1] + s * o.x + c * o.y),
                           static_cast<float>(p_W[2] + o.z)};
        const Vec3f dir{static_cast<float>(c * d.x - s * d.y), static_cast<float>(s * d.x + c * d.y),
                        static_cast<float>(d.z)};
        const Vec3f col = tracer_->Trace(origin, dir);
        uint8_t* p = &img.pixels[(static_cast<size_t>(j) * w + i) * 3];
        for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround(col[k] * 255.0f));
      }
    }
  });
  PostProcess(&img);
  return img;
}

void OmniCamera::PostProcess(OmniImage* img) {
  const uint64_t index = captures_++;
  if (options_.blur_sigma_px <= 0 && options_.noise_sigma <= 0) return;
  cv::Mat m(img->height, img->width, CV_8UC3, img->pixels.data());
  if (options_.blur_sigma_px > 0) {
    cv::GaussianBlur(m, m, cv::Size(0, 0), options_.blur_sigma_px);
  }
  if (options_.noise_sigma > 0) {
    // One deterministic stream per capture: splitmix64 of (seed, index).
    uint64_t z = options_.noise_seed + 0x9e3779b97f4a7c15ULL * (index + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    cv::RNG rng(z);
    cv::Mat noise(m.size(), CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
    cv::Mat f;
    m.convertTo(f, CV_32FC3);
    f += noise;
    f.convertTo(m, CV_8UC3);  // saturating, rounds to nearest
  }
}

}  // namespace omnimerge::render
