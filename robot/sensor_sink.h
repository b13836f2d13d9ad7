// The one interface through which measurements reach the navigation side.
//
// The consumer (nav/) implements it; simulated devices, hardware drivers and log
// replay feed it, so nav cannot tell them apart. Calls arrive in time order per
// source (see ReplaySource for how a log is ordered).
#pragma once

#include <string_view>

#include "robot/measurements.h"

namespace omnimerge {

class SensorSink {
 public:
  virtual ~SensorSink() = default;
  virtual void AddScan(std::string_view sensor_id, const LaserScan& scan) = 0;
  virtual void AddImage(std::string_view sensor_id, const OmniImage& image) = 0;
  virtual void AddOdometry(const Odometry& odometry) = 0;
};

// Forwards every call to several sinks in order (e.g. SLAM and a recorder).
class TeeSink : public SensorSink {
 public:
  TeeSink(SensorSink* a, SensorSink* b) : a_(a), b_(b) {}
  void AddScan(std::string_view id, const LaserScan& s) override {
    a_->AddScan(id, s);
    b_->AddScan(id, s);
  }
  void AddImage(std::string_view id, const OmniImage& i) override {
    a_->AddImage(id, i);
    b_->AddImage(id, i);
  }
  void AddOdometry(const Odometry& o) override {
    a_->AddOdometry(o);
    b_->AddOdometry(o);
  }

 private:
  SensorSink* a_;
  SensorSink* b_;
};

}  // namespace omnimerge
