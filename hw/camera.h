// Catadioptric camera sources: a V4L2 device or a video file through OpenCV
// VideoCapture, or a folder of stored images (PNG/JPEG/BMP/PPM/TIFF, sorted by
// name). Each frame becomes an OmniImage (RGB, or grey) carrying the mounting
// pose and the MirrorCalibration read from a calibration file, so the
// consumer unwarps it exactly as it would a rendered image.
//
// Calibration file (YAML, version 1), the MirrorCalibration fields of
// robot/measurements.h:
//   version: 1
//   alpha: 5.0            # mirror gain
//   r0: 0.04              # m, pinhole to mirror apex
//   focal: 300            # px
//   center_u: 320         # px
//   center_v: 240         # px
//   radius_min: 40        # px
//   radius_max: 230       # px
//   heading_offset: 0     # rad, image azimuth of the base's +x axis
//
// Time stamps: a device frame is stamped with the host time it was grabbed;
// a file or folder plays at `fps` from the moment it was opened (frame i at
// t_open + i / fps), so it can stand in for a live camera.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hw/serial_port.h"
#include "robot/measurements.h"
#include "robot/status.h"

namespace cv {
class VideoCapture;
}

namespace omnimerge::hw {

struct MirrorCalibrationFile {
  int version = 1;
  MirrorCalibration c;
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("version", version, "format version (1)");
    v("alpha", c.alpha, "mirror gain");
    v("r0", c.r0_m, "m");
    v("focal", c.focal_px, "px");
    v("center_u", c.center_u_px, "px");
    v("center_v", c.center_v_px, "px");
    v("radius_min", c.radius_min_px, "px");
    v("radius_max", c.radius_max_px, "px");
    v("heading_offset", c.heading_offset_rad, "rad");
  }
};
Result<MirrorCalibration> LoadMirrorCalibration(const std::string& path);

struct CameraOptions {
  std::string source;        // "/dev/videoN", a video file, or a folder of images
  std::string calibration;   // calibration YAML (relative paths: to the config file)
  double fps = 10;           // Hz, pacing of file and folder sources; requested from devices
  bool grey = false;         // deliver one channel instead of RGB
  bool loop = false;         // restart a file or folder at its end

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("source", source, "/dev/videoN | video file | image folder");
    v("calibration", calibration, "calibration YAML");
    v("fps", fps, "Hz");
    v("grey", grey, "bool");
    v("loop", loop, "bool");
  }
};

class CameraSource {
 public:
  static Result<std::unique_ptr<CameraSource>> Open(const CameraOptions& options, const Pose2& X_BC,
                                                    double mirror_height_m,
                                                    std::function<Time()> clock = WallTime);
  ~CameraSource();
  // The next frame; for files and folders waits until its time. nullopt at
  // the end of a file or folder; Unavailable when a device fails; DataLoss for
  // an unreadable image (the next call moves on).
  Result<std::optional<OmniImage>> Grab();
  bool live() const { return live_; }
  size_t frames() const { return frames_; }

 private:
  CameraSource() = default;
  Result<std::optional<OmniImage>> Convert(const void* mat, Time stamp);

  CameraOptions options_;
  Pose2 X_BC_;
  double mirror_height_m_ = 0;
  MirrorCalibration calibration_;
  std::function<Time()> clock_;
  std::unique_ptr<cv::VideoCapture> capture_;
  std::vector<std::string> files_;  // folder source
  bool live_ = false;
  size_t frames_ = 0;
  size_t next_ = 0;
  size_t attempted_ = 0;  // frames due so far (files and folders)
  size_t frames_attempted() const { return attempted_; }
  Time start_;
};

// A camera on its own thread; frames go to `on_image`.
class CameraDevice {
 public:
  CameraDevice(std::unique_ptr<CameraSource> source, std::function<void(const OmniImage&)> on_image);
  ~CameraDevice();
  void Start();
  void Shutdown();
  bool finished() const { return finished_; }
  int64_t errors() const { return errors_; }
  std::string last_error() const;

 private:
  std::unique_ptr<CameraSource> source_;
  std::function<void(const OmniImage&)> on_image_;
  std::atomic<bool> stop_{false}, finished_{false};
  std::atomic<int64_t> errors_{0};
  mutable std::mutex mu_;
  std::string last_error_;
  std::thread thread_;
};

}  // namespace omnimerge::hw
