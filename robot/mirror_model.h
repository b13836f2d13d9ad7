// Exact geometry of a camera looking up into an equiangular mirror
// (Chahl & Srinivasan 1997, "Reflective surfaces for panoramic imaging").
//
// Shared by render/ (simulated images), hw/ (real images) and nav/ (unwarping),
// so all three use the same maths. Pure C++, no dependencies.
//
// Frame K (pinhole frame): origin at the camera pinhole, z up along the mirror
// axis (towards the mirror), x towards image azimuth 0 (the +u direction of the
// raw image), y towards image azimuth +90 deg (the +v direction).
//
// Pixel coordinates (u, v) are continuous with OpenCV's convention: the centre
// of pixel column i, row j is (u, v) = (i, j). The mirror axis is at
// (center_u_px, center_v_px). Image azimuth beta = atan2(v - cv, u - cu).
//
// Mirror profile, in polar coordinates about the pinhole (r = distance from
// the pinhole, theta = angle off the axis):
//     r(theta) = r0 * cos(k theta)^(-1/k),   k = (1 + alpha) / 2.
// Read as: (1/r) dr/dtheta = tan(k theta), so the surface normal makes the angle
// gamma = k theta with the incoming ray; the reflection law then turns the
// ray by pi - 2 gamma and the reflected ray leaves at phi = 2 gamma - theta =
// alpha * theta from the nadir (-z), in the vertical plane of the pixel,
// outwards. mirror_model_test checks this against a numerical normal.
//
// A pixel at radius rho from the axis sees theta = atan(rho / focal_px)
// (ideal pinhole, no lens distortion) and world elevation
//     elevation = alpha * theta - pi/2   (rad above the horizontal).
// The world azimuth in the base frame B is psi_B = beta - heading_offset_rad.
// Lens distortion, a tilted mirror and an off-axis pinhole are not modelled.
#pragma once

#include <string>

#include "robot/measurements.h"
#include "robot/status.h"

namespace omnimerge {

struct MirrorVec3 {
  double x = 0, y = 0, z = 0;
};

// One pixel's exact ray after reflection, in frame K.
struct MirrorRay {
  MirrorVec3 origin_K;      // m, the point on the mirror surface
  MirrorVec3 direction_K;   // unit, reflected ray direction
  double theta = 0;         // rad, camera ray angle off the axis
  double phi = 0;           // rad, reflected ray angle from the nadir (= alpha * theta)
  double image_azimuth = 0; // rad, beta
};

// Checks a calibration: alpha > 0, r0 > 0, focal > 0, 0 <= radius_min <
// radius_max, the ring inside the mirror profile's domain (k theta_max < pi/2)
// and rays that do not turn back up past the zenith (alpha theta_max < pi).
Status ValidateMirrorCalibration(const MirrorCalibration& c);

// The calibration of omnimerge's simulated camera for a width x height raw
// image (default 640 x 512, as in seed 000): alpha = 5, r0 = 0.10 m, the axis
// at the image centre, the ring from 60/256 to 245/256 of half the height and
// a focal length that puts 28 deg above the horizon at the outer radius.
MirrorCalibration DefaultMirrorCalibration(int width_px = 640, int height_px = 512);

class MirrorModel {
 public:
  // Fails (InvalidArgument naming the field) when ValidateMirrorCalibration does.
  static Result<MirrorModel> Create(const MirrorCalibration& calibration);

  const MirrorCalibration& calibration() const { return c_; }
  double k() const { return k_; }  // (1 + alpha) / 2

  // Mirror profile r(theta), m. theta in [0, pi / (2k)).
  double MirrorRange(double theta) const;
  // Pixel radius (px) <-> camera ray angle theta (rad).
  double ThetaFromRadius(double rho_px) const;
  double RadiusFromTheta(double theta) const;
  // Pixel radius (px) <-> world elevation above the horizontal (rad).
  double ElevationFromRadius(double rho_px) const;
  double RadiusFromElevation(double elevation) const;
  // Elevation range of the usable ring (rad): at radius_min and radius_max.
  double MinElevation() const { return ElevationFromRadius(c_.radius_min_px); }
  double MaxElevation() const { return ElevationFromRadius(c_.radius_max_px); }

  // Image azimuth beta of pixel (u, v) (rad) and base-frame azimuth psi_B.
  double ImageAzimuth(double u, double v) const;
  double BaseAzimuthFromImage(double beta) const { return beta - c_.heading_offset_rad; }
  double ImageAzimuthFromBase(double psi_B) const { return psi_B + c_.heading_offset_rad; }

  // Raw pixel (u, v) that sees base-frame azimuth psi_B (rad) at the given
  // elevation (rad): the exact inverse of PixelRay's direction.
  void PixelFromDirection(double psi_B, double elevation, double* u, double* v) const;

  // True when (u, v) lies in the usable ring radius_min <= rho <= radius_max.
  bool InRing(double u, double v) const;

  // The exact reflected ray of pixel (u, v), in frame K. Meaningful for pixels
  // in the ring (and any rho with k * theta < pi / 2).
  MirrorRay PixelRay(double u, double v) const;

  // Height (m, in K) where the reflected ray's line crosses the mirror axis:
  // every reflected ray lies in a vertical plane through the axis, so a
  // single viewpoint on the axis at this height sees the exact direction.
  // Its spread over the ring is the mirror's departure from a single viewpoint.
  double AxisCrossingHeight(double theta) const;

 private:
  explicit MirrorModel(const MirrorCalibration& c) : c_(c), k_((1 + c.alpha) / 2) {}
  MirrorCalibration c_;
  double k_;
};

// The calibration file (YAML, docs/camera.md): the MirrorCalibration fields
// plus the raw image size and a format version. Read it with the one YAML
// loader (config::LoadYamlFile<MirrorCalibrationFile>), write it with
// MirrorCalibrationToYaml, so simulated and real cameras unwarp the same way.
inline constexpr int kMirrorCalibrationFormatVersion = 1;

struct MirrorCalibrationFile {
  int version = kMirrorCalibrationFormatVersion;  // format version
  int width_px = 640;                 // px, raw image width
  int height_px = 512;                // px, raw image height
  double alpha = 0;                   // mirror gain (> 0)
  double r0_m = 0;                    // m, pinhole to mirror apex
  double focal_px = 0;                // px
  double center_u_px = 0;             // px, column of the axis (pixel centres at integers)
  double center_v_px = 0;             // px, row of the axis
  double radius_min_px = 0;           // px
  double radius_max_px = 0;           // px
  double heading_offset_rad = 0;      // rad, image azimuth of the base's +x axis
  double mirror_height_m = 0.75;      // m, mirror apex above the floor

  MirrorCalibration ToCalibration() const;
  static MirrorCalibrationFile From(const MirrorCalibration& c, int width_px, int height_px,
                                    double mirror_height_m);
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("version", version, "format version");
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
  }
};

// YAML text of a calibration file (every field, full precision).
std::string MirrorCalibrationToYaml(const MirrorCalibrationFile& file);

}  // namespace omnimerge
