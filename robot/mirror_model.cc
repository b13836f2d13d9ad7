#include "robot/mirror_model.h"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace omnimerge {
namespace {

constexpr double kPi = std::numbers::pi;

Status PositiveField(const char* name, double value) {
  if (!(std::isfinite(value) && value > 0)) {
    return InvalidArgument(std::string("mirror calibration: ") + name +
                           " must be a positive finite number, got " + std::to_string(value));
  }
  return Status::Ok();
}

}  // namespace

Status ValidateMirrorCalibration(const MirrorCalibration& c) {
  if (!(std::isfinite(c.alpha) && c.alpha > 0)) {
    return InvalidArgument("mirror calibration: alpha (mirror gain) must be > 0, got " +
                           std::to_string(c.alpha) + " (no equiangular mirror has alpha <= 0)");
  }
  OM_RETURN_IF_ERROR(PositiveField("r0", c.r0_m));
  OM_RETURN_IF_ERROR(PositiveField("focal", c.focal_px));
  for (double v : {c.center_u_px, c.center_v_px, c.heading_offset_rad}) {
    if (!std::isfinite(v)) return InvalidArgument("mirror calibration: centre or heading offset is not finite");
  }
  if (!(std::isfinite(c.radius_min_px) && c.radius_min_px >= 0)) {
    return InvalidArgument("mirror calibration: radius_min must be >= 0, got " +
                           std::to_string(c.radius_min_px));
  }
  if (!(std::isfinite(c.radius_max_px) && c.radius_max_px > c.radius_min_px)) {
    return InvalidArgument("mirror calibration: radius_max (" + std::to_string(c.radius_max_px) +
                           " px) must exceed radius_min (" + std::to_string(c.radius_min_px) + " px)");
  }
  const double theta_max = std::atan(c.radius_max_px / c.focal_px);
  const double k = (1 + c.alpha) / 2;
  if (k * theta_max >= kPi / 2) {
    return InvalidArgument(
        "mirror calibration: the ring's outer radius " + std::to_string(c.radius_max_px) +
        " px (theta " + std::to_string(theta_max * 180 / kPi) + " deg) lies beyond the mirror: r(theta) = r0 cos(k theta)^(-1/k) needs k theta < 90 deg (k = " +
        std::to_string(k) + ")");
  }
  if (c.alpha * theta_max >= kPi) {
    return InvalidArgument("mirror calibration: alpha * theta_max = " +
                           std::to_string(c.alpha * theta_max * 180 / kPi) +
                           " deg turns rays back past the zenith (must be < 180 deg)");
  }
  return Status::Ok();
}

MirrorCalibration DefaultMirrorCalibration(int width_px, int height_px) {
  MirrorCalibration c;
  c.alpha = 5;
  c.r0_m = 0.10;
  const double half = height_px / 2.0;
  c.radius_max_px = 245.0 / 256.0 * half;
  c.radius_min_px = 60.0 / 256.0 * half;
  const double theta_max = (90.0 + 28.0) / c.alpha * kPi / 180;  // 28 deg above the horizon
  c.focal_px = c.radius_max_px / std::tan(theta_max);
  c.center_u_px = (width_px - 1) / 2.0;
  c.center_v_px = (height_px - 1) / 2.0;
  c.heading_offset_rad = 0;
  return c;
}

Result<MirrorModel> MirrorModel::Create(const MirrorCalibration& calibration) {
  OM_RETURN_IF_ERROR(ValidateMirrorCalibration(calibration));
  return MirrorModel(calibration);
}

double MirrorModel::MirrorRange(double theta) const {
  return c_.r0_m * std::pow(std::cos(k_ * theta), -1.0 / k_);
}

double MirrorModel::ThetaFromRadius(double rho_px) const { return std::atan(rho_px / c_.focal_px); }
double MirrorModel::RadiusFromTheta(double theta) const { return c_.focal_px * std::tan(theta); }

double MirrorModel::ElevationFromRadius(double rho_px) const {
  return c_.alpha * ThetaFromRadius(rho_px) - kPi / 2;
}

double MirrorModel::RadiusFromElevation(double elevation) const {
  return RadiusFromTheta((elevation + kPi / 2) / c_.alpha);
}

double MirrorModel::ImageAzimuth(double u, double v) const {
  return std::atan2(v - c_.center_v_px, u - c_.center_u_px);
}

void MirrorModel::PixelFromDirection(double psi_B, double elevation, double* u, double* v) const {
  const double rho = RadiusFromElevation(elevation);
  const double beta = ImageAzimuthFromBase(psi_B);
  *u = c_.center_u_px + rho * std::cos(beta);
  *v = c_.center_v_px + rho * std::sin(beta);
}

bool MirrorModel::InRing(double u, double v) const {
  const double rho = std::hypot(u - c_.center_u_px, v - c_.center_v_px);
  return rho >= c_.radius_min_px && rho <= c_.radius_max_px;
}

MirrorRay MirrorModel::PixelRay(double u, double v) const {
  MirrorRay ray;
  const double du = u - c_.center_u_px, dv = v - c_.center_v_px;
  const double rho = std::hypot(du, dv);
  ray.theta = ThetaFromRadius(rho);
  ray.image_azimuth = rho > 0 ? std::atan2(dv, du) : 0.0;
  ray.phi = c_.alpha * ray.theta;
  const double cb = std::cos(ray.image_azimuth), sb = std::sin(ray.image_azimuth);
  const double r = MirrorRange(ray.theta);
  const double st = std::sin(ray.theta), ct = std::cos(ray.theta);
  ray.origin_K = {r * st * cb, r * st * sb, r * ct};
  const double sp = std::sin(ray.phi), cp = std::cos(ray.phi);
  ray.direction_K = {sp * cb, sp * sb, -cp};
  return ray;
}

double MirrorModel::AxisCrossingHeight(double theta) const {
  // P + t d reaches the axis at t = -r sin(theta) / sin(phi).
  const double r = MirrorRange(theta);
  const double phi = c_.alpha * theta;
  if (std::sin(phi) <= 0) return r * std::cos(theta);
  return r * (std::cos(theta) + std::sin(theta) * std::cos(phi) / std::sin(phi));
}

MirrorCalibration MirrorCalibrationFile::ToCalibration() const {
  MirrorCalibration c;
  c.alpha = alpha;
  c.r0_m = r0_m;
  c.focal_px = focal_px;
  c.center_u_px = center_u_px;
  c.center_v_px = center_v_px;
  c.radius_min_px = radius_min_px;
  c.radius_max_px = radius_max_px;
  c.heading_offset_rad = heading_offset_rad;
  return c;
}

MirrorCalibrationFile MirrorCalibrationFile::From(const MirrorCalibration& c, int width_px,
                                                  int height_px, double mirror_height_m) {
  MirrorCalibrationFile f;
  f.width_px = width_px;
  f.height_px = height_px;
  f.alpha = c.alpha;
  f.r0_m = c.r0_m;
  f.focal_px = c.focal_px;
  f.center_u_px = c.center_u_px;
  f.center_v_px = c.center_v_px;
  f.radius_min_px = c.radius_min_px;
  f.radius_max_px = c.radius_max_px;
  f.heading_offset_rad = c.heading_offset_rad;
  f.mirror_height_m = mirror_height_m;
  return f;
}

Status MirrorCalibrationFile::Validate() const {
  if (version != kMirrorCalibrationFormatVersion) {
    return InvalidArgument("calibration file version " + std::to_string(version) +
                           " is not supported (this build reads version " +
                           std::to_string(kMirrorCalibrationFormatVersion) + ")");
  }
  if (width_px <= 0 || height_px <= 0 || width_px > 16384 || height_px > 16384) {
    return InvalidArgument("calibration: image size " + std::to_string(width_px) + " x " +
                           std::to_string(height_px) + " px is not in 1..16384");
  }
  if (!(std::isfinite(mirror_height_m) && mirror_height_m > r0_m)) {
    return InvalidArgument("calibration: mirror_height (" + std::to_string(mirror_height_m) +
                           " m) must exceed r0 (the pinhole would be below the floor)");
  }
  return ValidateMirrorCalibration(ToCalibration());
}

std::string MirrorCalibrationToYaml(const MirrorCalibrationFile& f) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "# omnimerge catadioptric camera calibration (docs/camera.md)\n"
                "version: %d\nwidth: %d      # px\nheight: %d     # px\n"
                "alpha: %.17g   # mirror gain\nr0: %.17g      # m, pinhole to mirror apex\n"
                "focal: %.17g   # px\ncenter_u: %.17g  # px\ncenter_v: %.17g  # px\n"
                "radius_min: %.17g  # px\nradius_max: %.17g  # px\n"
                "heading_offset: %.17g  # rad, image azimuth of the base +x axis\n"
                "mirror_height: %.17g   # m, mirror apex above the floor\n",
                f.version, f.width_px, f.height_px, f.alpha, f.r0_m, f.focal_px, f.center_u_px,
                f.center_v_px, f.radius_min_px, f.radius_max_px, f.heading_offset_rad,
                f.mirror_height_m);
  return buf;
}

}  // namespace omnimerge
