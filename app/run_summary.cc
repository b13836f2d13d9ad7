#include "app/run_summary.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace omnimerge::app {

void RunSummary::See(Time t) {
  if (!first_ || t < *first_) first_ = t;
  if (!last_ || t > *last_) last_ = t;
}

void RunSummary::AddScan(std::string_view sensor_id, const LaserScan& scan) {
  See(scan.stamp);
  auto it = sensors_.find(sensor_id);
  if (it == sensors_.end()) it = sensors_.emplace(std::string(sensor_id), SensorStats{}).first;
  SensorStats& s = it->second;
  ++s.messages;
  s.beams += static_cast<int64_t>(scan.ranges.size());
  const Pose2 X_OL = X_OB_.value_or(Pose2()) * scan.X_BL;
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const float r = scan.ranges[i];
    if (!std::isfinite(r)) {
      ++s.no_return;
      continue;
    }
    // Half the beams, out to 30 m, are plenty for a picture.
    if (i % 2 != 0 || !X_OB_ || r > 30.0f) continue;
    const double a = scan.BeamAngle(i);
    points_O_.push_back(X_OL * Point2{r * std::cos(a), r * std::sin(a)});
  }
}

void RunSummary::AddImage(std::string_view sensor_id, const OmniImage& image) {
  See(image.stamp);
  auto it = sensors_.find(sensor_id);
  if (it == sensors_.end()) it = sensors_.emplace(std::string(sensor_id), SensorStats{}).first;
  ++it->second.messages;
}

void RunSummary::AddOdometry(const Odometry& odometry) {
  See(odometry.stamp);
  ++odometry_;
  distance_m_ += std::abs(odometry.left_m + odometry.right_m) / 2;
  if (X_OB_) rotation_rad_ += RotationDistance(*X_OB_, odometry.X_OB);
  X_OB_ = odometry.X_OB;
  trajectory_.push_back(odometry.X_OB);
}

nlohmann::json RunSummary::ToJson() const {
  nlohmann::json sensors = nlohmann::json::object();
  for (const auto& [id, s] : sensors_) {
    sensors[id] = {{"messages", s.messages}, {"beams", s.beams}, {"no_return", s.no_return}};
  }
  const double span = first_ ? (*last_ - *first_).seconds() : 0.0;
  return {{"sensors", sensors},
          {"odometry_messages", odometry_},
          {"duration_s", span},
          {"distance_m", distance_m_},
          {"rotation_deg", rotation_rad_ * 180 / M_PI}};
}

cv::Mat RunSummary::Draw(double resolution_m) const {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  bool any = false;
  auto grow = [&](double x, double y) {
    if (!any) { min_x = max_x = x; min_y = max_y = y; any = true; }
    min_x = std::min(min_x, x); max_x = std::max(max_x, x);
    min_y = std::min(min_y, y); max_y = std::max(max_y, y);
  };
  for (const Pose2& p : trajectory_) grow(p.x, p.y);
  for (const Point2& p : points_O_) grow(p.x, p.y);
  const double margin = 1.0;  // m
  const int max_px = 4000;
  const double res = std::max(resolution_m, std::max(max_x - min_x, max_y - min_y) / max_px);
  const int w = static_cast<int>((max_x - min_x + 2 * margin) / res) + 1;
  const int h = static_cast<int>((max_y - min_y + 2 * margin) / res) + 1;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>((x - min_x + margin) / res),
                     static_cast<int>((max_y + margin - y) / res));
  };
  for (const Point2& p : points_O_) {
    const cv::Point q = px(p.x, p.y);
    cv::Vec3b& c = img.at<cv::Vec3b>(q);
    c = cv::Vec3b(static_cast<uint8_t>(c[0] * 0.6), static_cast<uint8_t>(c[1] * 0.6),
                  static_cast<uint8_t>(c[2] * 0.6));
  }
  for (size_t i = 1; i < trajectory_.size(); ++i) {
    cv::line(img, px(trajectory_[i - 1].x, trajectory_[i - 1].y),
             px(trajectory_[i].x, trajectory_[i].y), cv::Scalar(40, 40, 220), 2, cv::LINE_AA);
  }
  if (!trajectory_.empty()) {
    cv::circle(img, px(trajectory_.front().x, trajectory_.front().y), 6, cv::Scalar(0, 160, 0), -1);
  }
  return img;
}

}  // namespace omnimerge::app
