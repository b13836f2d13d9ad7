#include "nav/omni/panorama.h"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace omnimerge::nav {
namespace {
constexpr double kTwoPi = 2 * std::numbers::pi;
}  // namespace

Status PanoramaOptions::Validate() const {
  if (width < 4 || width > 8192 || height < 2 || height > 4096) {
    return InvalidArgument("panorama size " + std::to_string(width) + " x " +
                           std::to_string(height) + " px is not in 4..8192 x 2..4096");
  }
  return Status::Ok();
}

PanoramaUnwarper::PanoramaUnwarper(const MirrorModel& model, const PanoramaOptions& options,
                                   int raw_width, int raw_height)
    : model_(model),
      options_(options),
      raw_width_(raw_width),
      raw_height_(raw_height),
      e_max_(model.MaxElevation()),
      e_min_(model.MinElevation()) {
  map_u_.create(options.height, options.width, CV_32FC1);
  map_v_.create(options.height, options.width, CV_32FC1);
  for (int r = 0; r < options.height; ++r) {
    const double el = ElevationOfRow(r);
    for (int c = 0; c < options.width; ++c) {
      double u, v;
      model_.PixelFromDirection(BaseAzimuthOfColumn(c), el, &u, &v);
      map_u_.at<float>(r, c) = static_cast<float>(u);
      map_v_.at<float>(r, c) = static_cast<float>(v);
    }
  }
}

Result<PanoramaUnwarper> PanoramaUnwarper::Create(const MirrorCalibration& calibration,
                                                  int raw_width, int raw_height,
                                                  const PanoramaOptions& options) {
  OM_RETURN_IF_ERROR(options.Validate());
  if (raw_width <= 0 || raw_height <= 0) {
    return InvalidArgument("raw image size " + std::to_string(raw_width) + " x " +
                           std::to_string(raw_height) + " px is empty");
  }
  OM_ASSIGN_OR_RETURN(MirrorModel model, MirrorModel::Create(calibration));
  return PanoramaUnwarper(model, options, raw_width, raw_height);
}

double PanoramaUnwarper::BaseAzimuthOfColumn(double column) const {
  const double w = options_.width;
  return NormalizeAngle(kTwoPi * (w / 2 - column) / w);
}

double PanoramaUnwarper::ColumnOfBaseAzimuth(double psi_B) const {
  const double w = options_.width;
  double c = w / 2 - NormalizeAngle(psi_B) * w / kTwoPi;
  c = std::fmod(c, w);
  return c < 0 ? c + w : c;
}

double PanoramaUnwarper::ElevationOfRow(double row) const {
  return e_max_ - (row + 0.5) * (e_max_ - e_min_) / options_.height;
}

double PanoramaUnwarper::RowOfElevation(double elevation) const {
  return (e_max_ - elevation) * options_.height / (e_max_ - e_min_) - 0.5;
}

Status PanoramaUnwarper::Unwarp(const cv::Mat& raw, cv::Mat* out) const {
  if (raw.cols != raw_width_ || raw.rows != raw_height_) {
    return InvalidArgument("raw image is " + std::to_string(raw.cols) + " x " +
                           std::to_string(raw.rows) + " px; the unwarp table is for " +
                           std::to_string(raw_width_) + " x " + std::to_string(raw_height_));
  }
  if (raw.type() != CV_8UC1 && raw.type() != CV_8UC3) {
    return InvalidArgument("raw image must be 8-bit grey or RGB");
  }
  cv::Mat pano;
  cv::remap(raw, pano, map_u_, map_v_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  if (options_.grey && pano.channels() == 3) {
    cv::cvtColor(pano, *out, cv::COLOR_RGB2GRAY);
  } else {
    *out = pano;
  }
  return Status::Ok();
}

Result<Panorama> PanoramaUnwarper::Unwarp(const OmniImage& image) const {
  if (image.channels != 1 && image.channels != 3) {
    return InvalidArgument("omni image has " + std::to_string(image.channels) +
                           " channels; expected 1 (grey) or 3 (RGB)");
  }
  const size_t expected = static_cast<size_t>(std::max(image.width, 0)) *
                          static_cast<size_t>(std::max(image.height, 0)) * image.channels;
  if (image.width <= 0 || image.height <= 0 || image.pixels.size() != expected) {
    return InvalidArgument("omni image " + std::to_string(image.width) + " x " +
                           std::to_string(image.height) + " x " + std::to_string(image.channels) +
                           " holds " + std::to_string(image.pixels.size()) + " bytes, expected " +
                           std::to_string(expected));
  }
  if (!(image.calibration == model_.calibration())) {
    return InvalidArgument(
        "omni image calibration differs from the unwarper's; build an unwarper from this image's "
        "calibration");
  }
  const cv::Mat raw(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                    const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat pano;
  OM_RETURN_IF_ERROR(Unwarp(raw, &pano));
  Panorama p;
  p.stamp = image.stamp;
  p.width = pano.cols;
  p.height = pano.rows;
  p.channels = pano.channels();
  p.pixels.assign(pano.data, pano.data + pano.total() * pano.elemSize());
  return p;
}

}  // namespace omnimerge::nav
