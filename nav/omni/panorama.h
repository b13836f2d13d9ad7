// Unwarping a raw catadioptric image (OmniImage) to a cylindrical panorama,
// through an OpenCV remap table built from the image's MirrorCalibration and
// the exact equiangular mirror model (robot/mirror_model.h), so simulated and
// real images unwarp the same way. nav/ receives raw OmniImages through the
// SensorSink and unwarps them itself.
//
// Panorama convention (docs/camera.md), W x H (default 512 x 128, as the
// seeds' Haar place recognition uses), pixel centres at integers (OpenCV):
//   - column c sees base-frame azimuth psi_B(c) = 2 pi (W/2 - c) / W:
//     column W/2 is the robot's heading (base +x), azimuth runs
//     counter-clockwise (towards the robot's left) with DEcreasing column,
//     column W/4 is the robot's left (+90 deg), 3W/4 its right, column 0 behind;
//     turning the robot counter-clockwise by d shifts the panorama by
//     +d W / (2 pi) columns (wrapping).
//   - rows are linear in elevation: the top edge of row 0 is the elevation of
//     the ring's outer radius, the bottom edge of row H-1 that of the inner
//     radius; elevation(r) = e_max - (r + 0.5) (e_max - e_min) / H, so the
//     horizon (elevation 0) is at row HorizonRow().
#pragma once

#include <opencv2/core.hpp>

#include "robot/measurements.h"
#include "robot/mirror_model.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct PanoramaOptions {
  int width = 512;     // px, columns (one full turn)
  int height = 128;    // px, rows (outer ring radius at the top)
  bool grey = false;   // convert RGB images to one grey channel

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("width", width, "px");
    v("height", height, "px");
    v("grey", grey, "bool");
  }
};

struct Panorama {
  Time stamp;                   // the raw image's exposure time
  int width = 0;                // px
  int height = 0;               // px
  int channels = 0;             // 1 (grey) or 3 (RGB)
  std::vector<uint8_t> pixels;  // row-major, width * height * channels bytes
};

class PanoramaUnwarper {
 public:
  // The remap table for raw images of raw_width x raw_height px.
  static Result<PanoramaUnwarper> Create(const MirrorCalibration& calibration, int raw_width,
                                         int raw_height, const PanoramaOptions& options = {});

  // Fails (naming what) on an image of another size, a pixel buffer of the
  // wrong length, 0 or 2 or >3 channels, or a calibration other than the
  // table's (build a new unwarper for a new calibration).
  Result<Panorama> Unwarp(const OmniImage& image) const;
  // raw: CV_8UC1 or CV_8UC3 of the table's size; out: CV_8UC1 or CV_8UC3.
  Status Unwarp(const cv::Mat& raw, cv::Mat* out) const;

  double BaseAzimuthOfColumn(double column) const;  // rad, wrapped to (-pi, pi]
  double ColumnOfBaseAzimuth(double psi_B) const;   // px, in [0, W)
  double ElevationOfRow(double row) const;          // rad
  double RowOfElevation(double elevation) const;    // px
  double HorizonRow() const { return RowOfElevation(0); }

  const PanoramaOptions& options() const { return options_; }
  const MirrorCalibration& calibration() const { return model_.calibration(); }
  const cv::Mat& map_u() const { return map_u_; }  // CV_32FC1, raw column per panorama pixel
  const cv::Mat& map_v() const { return map_v_; }  // CV_32FC1, raw row per panorama pixel

 private:
  PanoramaUnwarper(const MirrorModel& model, const PanoramaOptions& options, int raw_width,
                   int raw_height);
  MirrorModel model_;
  PanoramaOptions options_;
  int raw_width_, raw_height_;
  double e_max_, e_min_;
  cv::Mat map_u_, map_v_;
};

}  // namespace omnimerge::nav
