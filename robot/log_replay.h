// Recording a run and playing it back through the same interfaces.
//
// LogRecorder is a SensorSink (tee it beside nav to record a live run);
// ReplaySource is a Robot whose measurements come from a log, delivered in
// time order (stable: records with equal stamps keep their file order).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "robot/log_format.h"
#include "robot/robot_interface.h"

namespace omnimerge {

class LogRecorder : public SensorSink {
 public:
  static Result<std::unique_ptr<LogRecorder>> Create(const std::string& path);

  void AddScan(std::string_view sensor_id, const LaserScan& scan) override;
  void AddImage(std::string_view sensor_id, const OmniImage& image) override;
  void AddOdometry(const Odometry& odometry) override;
  void AddCommand(const VelocityCommand& command);

  // The first write error, if any; later records are dropped after one.
  // Invalid measurements (NaN ranges) are not an error of the log: they are
  // skipped, counted in rejected() and the first reason kept.
  Status status() const { return status_; }
  int64_t rejected() const { return rejected_; }
  const std::string& first_rejection() const { return first_rejection_; }
  // Finishes the log (atomic rename); returns the first error of the run.
  Status Close();
  int64_t records_written() const { return writer_.records_written(); }

 private:
  explicit LogRecorder(LogWriter writer) : writer_(std::move(writer)) {}
  void Write(LogRecord record);
  LogWriter writer_;
  Status status_;
  int64_t rejected_ = 0;
  std::string first_rejection_;
};

class ReplaySource : public Robot {
 public:
  // Reads the whole log once to check it and build a time-ordered index;
  // payloads are read again on delivery, so large image logs stay on disk.
  static Result<std::unique_ptr<ReplaySource>> Open(const std::string& path,
                                                    RobotDescription description = {});

  const RobotDescription& description() const override { return description_; }
  Base& base() override { return base_; }
  Time Now() const override { return now_; }
  Status SpinUntil(Time until, SensorSink& sink) override;
  bool Finished() const override { return next_ == index_.size(); }

  Time start_time() const;  // stamp of the first record (Time() if empty)
  Time end_time() const;    // stamp of the last record
  size_t size() const { return index_.size(); }
  // Recorded commands are passed here as they are replayed (a replayed robot
  // cannot obey new ones; those are counted by base() and dropped).
  void set_command_listener(std::function<void(const VelocityCommand&)> listener) {
    command_listener_ = std::move(listener);
  }
  int64_t ignored_commands() const { return base_.ignored; }

 private:
  struct Entry {
    Time stamp;
    int64_t offset;  // bytes
    int64_t record;  // index in file order
  };
  // A replayed robot cannot be driven: commands are counted and dropped.
  class IgnoringBase : public Base {
   public:
    Status Send(const VelocityCommand&) override { ++ignored; return Status::Ok(); }
    Status Stop() override { return Status::Ok(); }
    int64_t ignored = 0;
  };

  ReplaySource(LogReader reader, RobotDescription description)
      : reader_(std::move(reader)), description_(std::move(description)) {}

  LogReader reader_;
  RobotDescription description_;
  IgnoringBase base_;
  std::vector<Entry> index_;
  size_t next_ = 0;
  Time now_;
  std::function<void(const VelocityCommand&)> command_listener_;
};

}  // namespace omnimerge
