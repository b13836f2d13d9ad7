#include "app/log_tools.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "app/progress.h"
#include "robot/carmen_log.h"
#include "robot/file_io.h"
#include "robot/log_replay.h"

namespace omnimerge::app {
namespace {

bool HasLogMagic(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[sizeof(kLogMagic)] = {};
  in.read(magic, sizeof(magic));
  return in && std::memcmp(magic, kLogMagic, sizeof(magic)) == 0;
}

}  // namespace

Result<int64_t> ImportCarmen(const std::string& carmen_path, const std::string& log_path) {
  OM_ASSIGN_OR_RETURN(CarmenLog carmen, ReadCarmenLog(carmen_path));
  for (const std::string& p : carmen.problems) spdlog::warn("skipped {}", p);
  if (carmen.records.empty()) {
    return InvalidArgument(carmen_path + ": no FLASER, RAWLASER1, ROBOTLASER1, RLASER, RAWLASER2, ROBOTLASER2 "
                           "or ODOM lines");
  }
  OM_ASSIGN_OR_RETURN(LogWriter writer, LogWriter::Create(log_path));
  for (const LogRecord& r : carmen.records) OM_RETURN_IF_ERROR(writer.Write(r));
  OM_RETURN_IF_ERROR(writer.Close());
  spdlog::info("{}: {} lines, {} scans, {} odometry, {} skipped", carmen_path, carmen.lines,
               carmen.scans, carmen.odometry, carmen.problems.size());
  if (carmen.rear_scans > 0) {
    spdlog::info("{}: {} of the scans are the rear laser's ({} lines), read as {}", carmen_path,
                 carmen.rear_scans, carmen.rear_laser_message, CarmenReadOptions{}.rear_laser_id);
  }
  if (carmen.duplicate_scans_ignored > 0) {
    spdlog::info("{}: read the {}{} lines; {} laser lines of other kinds repeat the same scans and "
                 "were not read", carmen_path, carmen.laser_message,
                 carmen.rear_laser_message.empty() ? "" : " and " + carmen.rear_laser_message,
                 carmen.duplicate_scans_ignored);
  }
  if (carmen.nonfinite_ranges > 0) {
    spdlog::warn("{}: {} range readings were 'nan' or 'inf' (the first at {}): read as no return",
                 carmen_path, carmen.nonfinite_ranges, carmen.first_nonfinite_range);
  }
  if (carmen.repeated_scan_stamps > 0) {
    spdlog::warn("{}: {} of {} scans have the stamp of the scan before them (stamps printed too coarsely?): "
                 "read in file order; relations on those stamps are ambiguous and not evaluated (the "
                 "trajectory error pairs them in order against a reference with as many on each stamp)",
                 carmen_path, carmen.repeated_scan_stamps, carmen.scans);
  }
  if (carmen.other_laser_scans_ignored > 0) {
    spdlog::warn("{}: {} laser lines were not read: {}", carmen_path, carmen.other_laser_scans_ignored,
                 carmen.rear_laser_param_off ? "the rear laser's (the log's PARAM robot_use_rear_laser is off) and "
                                               "CARMEN's lasers 3 and 4 (RAWLASER3, RAWLASER4)"
                                             : "CARMEN's lasers 3 and 4 (RAWLASER3, RAWLASER4)");
  }
  return writer.records_written();
}

Result<std::unique_ptr<Robot>> OpenRecordedRun(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return NotFound("no such file '" + path + "'");
  if (!std::filesystem::is_regular_file(path, ec)) {
    return InvalidArgument("'" + path + "' is not a regular file (a log is read from a file)");
  }
  if (HasLogMagic(path)) {
    OM_ASSIGN_OR_RETURN(std::unique_ptr<ReplaySource> src, ReplaySource::Open(path));
    return std::unique_ptr<Robot>(std::move(src));
  }
  // CARMEN: convert to an omnimerge log in the system temp dir, under a name
  // of this call's own (runs at the same time on one log, or on two logs of
  // the same name, must not share it: they did, and one failed or replayed the
  // other's file), removed once open (the reader keeps it open).
  static std::atomic<int64_t> conversions{0};
  const std::string tmp = (std::filesystem::temp_directory_path() /
                           ("omnimerge-" + std::to_string(::getpid()) + "-" + std::to_string(conversions++) +
                            "-" + std::filesystem::path(path).filename().string() + ".omlog"))
                              .string();
  Result<std::unique_ptr<ReplaySource>> src = [&]() -> Result<std::unique_ptr<ReplaySource>> {
    OM_RETURN_IF_ERROR(ImportCarmen(path, tmp).status());
    return ReplaySource::Open(tmp);
  }();
  std::filesystem::remove(tmp, ec);
  std::filesystem::remove(tmp + ".partial", ec);
  if (!src.ok()) return src.status();
  return std::unique_ptr<Robot>(std::move(*src));
}

Status ReplayAll(Robot& robot, SensorSink& sink) {
  auto* replay = dynamic_cast<ReplaySource*>(&robot);
  const Time start = robot.Now();
  const Time end = replay ? replay->end_time() : start;
  const int64_t total_s = std::max<int64_t>(1, static_cast<int64_t>((end - start).seconds()));
  Progress progress("replay", total_s);
  for (Time t = start; !robot.Finished(); t += Duration::FromSeconds(1.0)) {
    OM_RETURN_IF_ERROR(robot.SpinUntil(t, sink));
    progress.Update(static_cast<int64_t>((t - start).seconds()));
  }
  return Status::Ok();
}

Result<std::vector<nav::TimedPose>> ReadReferenceTrajectory(const std::string& path) {
  Result<TextLines> in = TextLines::Open(path);
  if (!in.ok()) return NotFound("cannot read reference trajectory '" + path + "'");
  std::string line;
  in->Next(&line);
  if (line.rfind("# omnimerge-trajectory", 0) == 0) {
    OM_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
    return nav::ParseTrajectory(text, path);
  }
  // Another tool's ground truth: its first line that is neither blank nor a
  // comment starts with a number (a CARMEN line with its message name).
  const auto first_char = [](const std::string& l) {
    const size_t k = l.find_first_not_of(" \t\r");
    return k == std::string::npos ? '\0' : l[k];
  };
  char c = first_char(line);
  while ((c == '\0' || c == '#') && in->Next(&line)) c = first_char(line);
  if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
    OM_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
    return nav::ParsePlainTrajectory(text, path);
  }
  // A corrected log's ODOM lines are not its corrected poses (zeros in most;
  // in the corrected Intel log another trajectory, at the laser lines'
  // stamps, a fifth of them after the laser line): only the laser lines'
  // own poses are read. Each is the odometry record just before its scan,
  // at the same stamp.
  CarmenReadOptions options;
  options.odom_lines = false;
  OM_ASSIGN_OR_RETURN(CarmenLog carmen, ReadCarmenLog(path, options));
  for (const std::string& p : carmen.problems) spdlog::warn("reference: skipped {}", p);
  std::vector<nav::TimedPose> poses;
  for (size_t k = 1; k < carmen.records.size(); ++k) {
    const Odometry* o = std::get_if<Odometry>(&carmen.records[k - 1].data);
    if (std::holds_alternative<LaserScan>(carmen.records[k].data) && o &&
        o->stamp == carmen.records[k].stamp()) {
      poses.push_back({o->stamp.seconds(), o->X_OB});
    }
  }
  if (poses.empty()) return InvalidArgument(path + ": no trajectory header and no laser line with a pose");
  // Lookups by time need them in stamp order, and logs are not always in it
  // (four laser lines of the corrected Intel log are stamped before the line
  // above them).
  std::stable_sort(poses.begin(), poses.end(),
                   [](const nav::TimedPose& p, const nav::TimedPose& q) { return p.stamp_s < q.stamp_s; });
  return poses;
}

}  // namespace omnimerge::app
