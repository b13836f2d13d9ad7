// A SensorSink that summarises a run (counts, time span, distance driven) and
// draws it: the odometry trajectory and every scan projected from the pose
// at which it was taken. Used by `omnimerge demo` and `omnimerge log info`.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "robot/sensor_sink.h"

namespace omnimerge::app {

class RunSummary : public SensorSink {
 public:
  void AddScan(std::string_view sensor_id, const LaserScan& scan) override;
  void AddImage(std::string_view sensor_id, const OmniImage& image) override;
  void AddOdometry(const Odometry& odometry) override;

  nlohmann::json ToJson() const;
  // Top-down picture, `resolution_m` metres per pixel, north up.
  cv::Mat Draw(double resolution_m = 0.05) const;

 private:
  struct SensorStats {
    int64_t messages = 0;
    int64_t beams = 0;
    int64_t no_return = 0;
  };
  void See(Time t);

  std::map<std::string, SensorStats, std::less<>> sensors_;
  int64_t odometry_ = 0;
  double distance_m_ = 0;   // m, sum of |left + right| / 2
  double rotation_rad_ = 0; // rad, sum of |heading change|
  std::optional<Time> first_, last_;
  std::optional<Pose2> X_OB_;
  std::vector<Pose2> trajectory_;       // X_OB at each odometry message
  std::vector<Point2> points_O_;        // scan endpoints in O (subsampled)
};

}  // namespace omnimerge::app
