#include "robot/log_replay.h"

#include <algorithm>

namespace omnimerge {

Result<std::unique_ptr<LogRecorder>> LogRecorder::Create(const std::string& path) {
  OM_ASSIGN_OR_RETURN(LogWriter writer, LogWriter::Create(path));
  return std::unique_ptr<LogRecorder>(new LogRecorder(std::move(writer)));
}

void LogRecorder::Write(LogRecord record) {
  if (!status_.ok()) return;
  const Status s = writer_.Write(record);
  if (s.code() == StatusCode::kInvalidArgument) {
    if (rejected_++ == 0) first_rejection_ = s.message();
  } else {
    status_ = s;
  }
}

void LogRecorder::AddScan(std::string_view id, const LaserScan& scan) {
  Write({std::string(id), scan});
}
void LogRecorder::AddImage(std::string_view id, const OmniImage& image) {
  Write({std::string(id), image});
}
void LogRecorder::AddOdometry(const Odometry& odometry) { Write({"", odometry}); }
void LogRecorder::AddCommand(const VelocityCommand& command) { Write({"", command}); }

Status LogRecorder::Close() {
  Status close = writer_.Close();
  return status_.ok() ? close : status_;
}

Result<std::unique_ptr<ReplaySource>> ReplaySource::Open(const std::string& path,
                                                         RobotDescription description) {
  OM_RETURN_IF_ERROR(description.Validate().WithContext("replay robot description"));
  OM_ASSIGN_OR_RETURN(LogReader reader, LogReader::Open(path));
  std::unique_ptr<ReplaySource> src(new ReplaySource(std::move(reader), std::move(description)));
  for (int64_t record = 0;; ++record) {
    const int64_t offset = src->reader_.Tell();
    OM_ASSIGN_OR_RETURN(auto skim, src->reader_.SkimNext());
    if (!skim) break;
    src->index_.push_back({skim->second, offset, record});
  }
  std::stable_sort(src->index_.begin(), src->index_.end(),
                   [](const Entry& a, const Entry& b) { return a.stamp < b.stamp; });
  if (!src->index_.empty()) src->now_ = src->index_.front().stamp;
  return src;
}

Time ReplaySource::start_time() const { return index_.empty() ? Time() : index_.front().stamp; }
Time ReplaySource::end_time() const { return index_.empty() ? Time() : index_.back().stamp; }

Status ReplaySource::SpinUntil(Time until, SensorSink& sink) {
  while (next_ < index_.size() && index_[next_].stamp <= until) {
    const Entry& e = index_[next_];
    OM_RETURN_IF_ERROR(reader_.Seek(e.offset, e.record));
    OM_ASSIGN_OR_RETURN(std::optional<LogRecord> rec, reader_.Next());
    if (!rec) return DataLoss(reader_.path() + ": log changed while replaying");
    ++next_;
    if (const auto* s = std::get_if<LaserScan>(&rec->data)) {
      sink.AddScan(rec->sensor_id, *s);
    } else if (const auto* im = std::get_if<OmniImage>(&rec->data)) {
      sink.AddImage(rec->sensor_id, *im);
    } else if (const auto* o = std::get_if<Odometry>(&rec->data)) {
      sink.AddOdometry(*o);
    } else if (const auto* c = std::get_if<VelocityCommand>(&rec->data)) {
      if (command_listener_) command_listener_(*c);
    }
  }
  if (until > now_) now_ = until;
  return Status::Ok();
}

}  // namespace omnimerge
