#include "hw/camera.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "config/yaml_loader.h"

namespace omnimerge::hw {
namespace fs = std::filesystem;

Status MirrorCalibrationFile::Validate() const {
  if (version != 1) return InvalidArgument("calibration version " + std::to_string(version) + " is not supported (1)");
  if (!(c.alpha > 0)) return InvalidArgument("calibration alpha must be positive");
  if (!(c.r0_m > 0) || !(c.focal_px > 0)) return InvalidArgument("calibration r0 and focal must be positive");
  if (!(c.radius_min_px >= 0) || !(c.radius_max_px > c.radius_min_px)) {
    return InvalidArgument("calibration needs 0 <= radius_min < radius_max");
  }
  return Status::Ok();
}

Result<MirrorCalibration> LoadMirrorCalibration(const std::string& path) {
  OM_ASSIGN_OR_RETURN(const MirrorCalibrationFile f, config::LoadYamlFile<MirrorCalibrationFile>(path));
  return f.c;
}

Status CameraOptions::Validate() const {
  if (source.empty()) return InvalidArgument("camera source is empty");
  if (calibration.empty()) return InvalidArgument("camera calibration file is not given");
  if (!(fps > 0 && fps <= 1000)) return InvalidArgument("camera fps must be in (0, 1000]");
  return Status::Ok();
}

CameraSource::~CameraSource() = default;

Result<std::unique_ptr<CameraSource>> CameraSource::Open(const CameraOptions& options, const Pose2& X_BC,
                                                         double mirror_height_m, std::function<Time()> clock) {
  OM_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<CameraSource> s(new CameraSource());
  s->options_ = options;
  s->X_BC_ = X_BC;
  s->mirror_height_m_ = mirror_height_m;
  s->clock_ = std::move(clock);
  OM_ASSIGN_OR_RETURN(s->calibration_, LoadMirrorCalibration(options.calibration));
  std::error_code ec;
  if (fs::is_directory(options.source, ec)) {
    static const std::vector<std::string> kExt = {".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff"};
    for (const auto& e : fs::directory_iterator(options.source, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (e.is_regular_file() && std::find(kExt.begin(), kExt.end(), ext) != kExt.end()) {
        s->files_.push_back(e.path().string());
      }
    }
    std::sort(s->files_.begin(), s->files_.end());
    if (s->files_.empty()) return NotFound("camera folder '" + options.source + "' holds no images");
  } else {
    s->live_ = options.source.rfind("/dev/", 0) == 0;
    s->capture_ = std::make_unique<cv::VideoCapture>();
    const bool ok = s->live_ ? s->capture_->open(options.source, cv::CAP_V4L2) : s->capture_->open(options.source);
    if (!ok || !s->capture_->isOpened()) {
      return Unavailable("cannot open camera source '" + options.source + "' (device, video file or image folder)");
    }
    if (s->live_) s->capture_->set(cv::CAP_PROP_FPS, options.fps);
  }
  s->start_ = s->clock_();
  return s;
}

Result<std::optional<OmniImage>> CameraSource::Convert(const void* mat_ptr, Time stamp) {
  const cv::Mat& mat = *static_cast<const cv::Mat*>(mat_ptr);
  cv::Mat out;
  if (mat.depth() != CV_8U) {
    mat.convertTo(out, CV_8U, mat.depth() == CV_16U ? 1.0 / 256 : 1.0);
  } else {
    out = mat;
  }
  const int ch = out.channels();
  if (options_.grey) {
    if (ch == 3) cv::cvtColor(out, out, cv::COLOR_BGR2GRAY);
    if (ch == 4) cv::cvtColor(out, out, cv::COLOR_BGRA2GRAY);
  } else {
    if (ch == 1) cv::cvtColor(out, out, cv::COLOR_GRAY2RGB);
    if (ch == 3) cv::cvtColor(out, out, cv::COLOR_BGR2RGB);  // OpenCV is BGR, OmniImage is RGB
    if (ch == 4) cv::cvtColor(out, out, cv::COLOR_BGRA2RGB);
  }
  if (!out.isContinuous()) out = out.clone();
  OmniImage img;
  img.stamp = stamp;
  img.X_BC = X_BC_;
  img.mirror_height_m = mirror_height_m_;
  img.calibration = calibration_;
  img.width = out.cols;
  img.height = out.rows;
  img.channels = out.channels();
  img.pixels.assign(out.data, out.data + out.total() * out.elemSize());
  ++frames_;
  return std::optional<OmniImage>(std::move(img));
}

Result<std::optional<OmniImage>> CameraSource::Grab() {
  if (!live_) {  // pace files and folders at fps
    if (!files_.empty() && next_ >= files_.size()) {
      if (!options_.loop) return std::optional<OmniImage>();
      next_ = 0;
    }
    const Time due = start_ + Duration::FromSeconds(static_cast<double>(frames_attempted()) / options_.fps);
    const Duration wait = due - clock_();
    if (wait > Duration()) std::this_thread::sleep_for(std::chrono::nanoseconds(wait.nanoseconds()));
    ++attempted_;
    cv::Mat mat;
    if (!files_.empty()) {
      const std::string& f = files_[next_++];
      mat = cv::imread(f, options_.grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (mat.empty()) return DataLoss("camera: cannot read image '" + f + "'");
    } else if (!capture_->read(mat) || mat.empty()) {
      if (!options_.loop) return std::optional<OmniImage>();
      capture_->set(cv::CAP_PROP_POS_FRAMES, 0);
      if (!capture_->read(mat) || mat.empty()) return std::optional<OmniImage>();
    }
    return Convert(&mat, due);
  }
  cv::Mat mat;
  if (!capture_->read(mat) || mat.empty()) {
    return Unavailable("camera '" + options_.source + "' delivered no frame (unplugged?)");
  }
  return Convert(&mat, clock_());
}

CameraDevice::CameraDevice(std::unique_ptr<CameraSource> source, std::function<void(const OmniImage&)> on_image)
    : source_(std::move(source)), on_image_(std::move(on_image)) {}

CameraDevice::~CameraDevice() { Shutdown(); }

void CameraDevice::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] {
    while (!stop_) {
      Result<std::optional<OmniImage>> r = source_->Grab();
      if (!r.ok()) {
        ++errors_;
        {
          std::lock_guard<std::mutex> l(mu_);
          last_error_ = r.status().message();
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      if (!*r) {
        finished_ = true;
        return;
      }
      on_image_(**r);
    }
  });
}

void CameraDevice::Shutdown() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::string CameraDevice::last_error() const {
  std::lock_guard<std::mutex> l(mu_);
  return last_error_;
}

}  // namespace omnimerge::hw
