#include "robot/carmen_log.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include "robot/differential_drive.h"
#include "robot/file_io.h"

namespace omnimerge {
namespace {

// Tokens of one line with checked numeric access.
class Tokens {
 public:
  explicit Tokens(const std::string& line) {
    std::istringstream ss(line);
    std::string t;
    while (ss >> t) tokens_.push_back(t);
  }
  size_t size() const { return tokens_.size(); }
  const std::string& operator[](size_t i) const { return tokens_[i]; }
  // Parses token i as a finite double; records the first failure.
  double Num(size_t i) { return Finite(i, Parse(i)); }
  // Parses token i as a range reading: a number, where "nan" or "inf" (a
  // driver's no-return or a corrupt reading) is read as no return and
  // counted, so one bad beam does not cost the scan.
  float Range(size_t i, double range_min, double range_max) {
    const std::optional<double> v = Parse(i);
    if (v && !std::isfinite(*v)) {
      ++nonfinite_ranges_;
      return LaserScan::kNoReturn;
    }
    const double r = Finite(i, v);
    return (r < range_min || r >= range_max) ? LaserScan::kNoReturn : static_cast<float>(r);
  }
  int nonfinite_ranges() const { return nonfinite_ranges_; }
  // Parses token i as a stamp (s): a finite number the nanosecond clock can
  // hold (Duration::kMaxSeconds, +-9.2e9 s).
  Time Stamp(size_t i) {
    const double v = Num(i);  // 0 when it fails
    if (!(std::abs(v) < Duration::kMaxSeconds)) {
      Fail("field " + std::to_string(i + 1) + " '" + tokens_[i] + "' is not a stamp (|s| < 9.2e9)");
      return Time();
    }
    return Time::FromSeconds(v);
  }
  int Count(size_t i, int max) {
    const double v = Num(i);  // 0 when it fails; checked even after an earlier field failed
    if (!(v >= 0 && v <= max && v == std::floor(v))) {
      Fail("field " + std::to_string(i + 1) + " is not a count in 0.." + std::to_string(max));
      return 0;
    }
    return static_cast<int>(v);
  }
  void Fail(std::string why) {
    if (!error_) error_ = std::move(why);
  }
  bool ok() const { return !error_; }
  const std::string& error() const { return *error_; }

 private:
  // Token i as a number (finite or not); nullopt when missing or no number.
  std::optional<double> Parse(size_t i) const {
    if (i >= tokens_.size()) return std::nullopt;
    const std::string& s = tokens_[i];
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') return std::nullopt;
    return v;
  }
  // Parse(i)'s value, the first failure recorded when it is not finite.
  double Finite(size_t i, const std::optional<double>& v) {
    if (i >= tokens_.size()) {
      Fail("line ends after " + std::to_string(tokens_.size()) + " fields");
    } else if (!v || !std::isfinite(*v)) {
      Fail("field " + std::to_string(i + 1) + " '" + tokens_[i] + "' is not a finite number");
    } else {
      return *v;
    }
    return 0;
  }
  std::vector<std::string> tokens_;
  std::optional<std::string> error_;
  int nonfinite_ranges_ = 0;
};

struct Parsed {
  std::optional<LaserScan> scan;
  std::optional<std::pair<Time, Pose2>> odom;  // stamp, X_OB
};

// What PARAM lines say about the laser lines after them (CARMEN's logger
// writes them first).
struct LogParams {
  double front_resolution_deg = 0;  // deg, PARAM laser_front_laser_resolution (0 = none)
  double rear_resolution_deg = 0;   // deg, PARAM laser_rear_laser_resolution (0 = none)
  double rear_offset_m = 0;         // m behind the base, PARAM robot_rearlaser_offset
  bool use_rear_laser = true;       // PARAM robot_use_rear_laser (off: the rear lines are not read)
};

// CARMEN's convention for the rear laser (see the header): facing backward,
// PARAM robot_rearlaser_offset behind the base.
Pose2 RearConvention(const LogParams& params) { return {-params.rear_offset_m, 0, std::numbers::pi}; }

// The laser pose in a line is the robot pose composed with the laser's
// mounting offset (CARMEN's robot module). An offset larger than any robot
// (1 m) means the two poses come from different frames (some converted
// logs): the front laser is then taken to sit at the base, the rear laser by
// CARMEN's convention, and so is a rear laser whose two poses are one (a
// corrected log).
Pose2 MountingPose(const Pose2& X_OB, const Pose2& X_OL, bool rear, const LogParams& params) {
  const Pose2 X_BL = X_OB.Between(X_OL);
  const double offset = std::hypot(X_BL.x, X_BL.y);
  if (!rear) return offset <= 1.0 ? X_BL : Pose2();
  const bool one_pose = offset < 1e-3 && std::abs(X_BL.theta) < 1e-3;
  return offset <= 1.0 && !one_pose ? X_BL : RearConvention(params);
}

void ParseParam(Tokens& t, LogParams* params) {
  if (t.size() < 3) return;
  if (t[1] == "robot_use_rear_laser") {
    if (t[2] != "on" && t[2] != "off") {
      t.Fail("robot_use_rear_laser must be on or off, got '" + t[2] + "'");
      return;
    }
    params->use_rear_laser = t[2] == "on";
    return;
  }
  double* field = t[1] == "laser_front_laser_resolution" ? &params->front_resolution_deg
                  : t[1] == "laser_rear_laser_resolution" ? &params->rear_resolution_deg
                  : t[1] == "robot_rearlaser_offset"      ? &params->rear_offset_m
                                                          : nullptr;
  if (!field) return;
  const double v = t.Num(2);
  const bool resolution = field != &params->rear_offset_m;
  if (t.ok() && resolution && !(v > 0)) t.Fail(t[1] + " must be positive");
  if (t.ok() && !resolution && !(std::abs(v) <= 1.0)) t.Fail(t[1] + " must be within 1 m");
  if (t.ok()) *field = v;
}

// FLASER, and RLASER (`rear`): one format.
void ParseFlaser(Tokens& t, const CarmenReadOptions& o, const LogParams& params, bool rear, Parsed* out) {
  const int n = t.Count(1, 100000);
  if (!t.ok()) return;
  if (n == 0) {
    t.Fail(t[0] + " holds no ranges");
    return;
  }
  if (t.size() != static_cast<size_t>(n) + 11) {
    t.Fail(t[0] + " with " + std::to_string(n) + " ranges needs " + std::to_string(n + 11) +
           " fields, found " + std::to_string(t.size()));
    return;
  }
  LaserScan s;
  const FlaserGeometry g =
      GuessFlaserGeometry(n, rear ? params.rear_resolution_deg : params.front_resolution_deg);
  s.angle_min = static_cast<float>(g.angle_min_rad);
  s.angle_increment = static_cast<float>(g.angle_increment_rad);
  s.range_min = static_cast<float>(o.range_min_m);
  s.range_max = static_cast<float>(o.flaser_range_max_m);
  for (int i = 0; i < n; ++i) {
    s.ranges.push_back(t.Range(2 + i, o.range_min_m, o.flaser_range_max_m));
  }
  const size_t k = 2 + n;
  const Pose2 X_OL{t.Num(k), t.Num(k + 1), NormalizeAngle(t.Num(k + 2))};
  const Pose2 odom{t.Num(k + 3), t.Num(k + 4), NormalizeAngle(t.Num(k + 5))};
  s.X_BL = MountingPose(odom, X_OL, rear, params);
  s.stamp = t.Stamp(k + 6);
  out->odom = {s.stamp, odom};
  out->scan = std::move(s);
}

// RAWLASERn and ROBOTLASERn share their first part; the rear laser's (`rear`,
// n = 2) is mounted as MountingPose says.
void ParseRawLaser(Tokens& t, const CarmenReadOptions& o, const LogParams& params, bool robot, bool rear,
                   Parsed* out) {
  LaserScan s;
  s.angle_min = static_cast<float>(t.Num(2));
  const double res = t.Num(4);
  const double max_range = t.Num(5);
  const int n = t.Count(8, 100000);
  if (!t.ok()) return;
  const size_t rem_at = 9 + static_cast<size_t>(n);
  const int m = t.Count(rem_at, 100000);
  if (!t.ok()) return;
  const size_t tail = rem_at + 1 + static_cast<size_t>(m);
  const size_t expected = tail + (robot ? 11 : 0) + 3;
  if (t.size() != expected) {
    t.Fail(t[0] + " needs " +
           std::to_string(expected) + " fields, found " + std::to_string(t.size()));
    return;
  }
  if (!(res > 0) || !(max_range > 0)) {
    t.Fail("angular resolution and maximum range must be positive");
    return;
  }
  if (n == 0) {
    t.Fail(t[0] + " holds no ranges");
    return;
  }
  s.angle_increment = static_cast<float>(res);
  s.range_min = static_cast<float>(o.range_min_m);
  s.range_max = static_cast<float>(max_range);
  for (int i = 0; i < n; ++i) s.ranges.push_back(t.Range(9 + i, o.range_min_m, max_range));
  size_t k = tail;
  if (robot) {
    const Pose2 X_OL{t.Num(k), t.Num(k + 1), NormalizeAngle(t.Num(k + 2))};
    const Pose2 X_OB{t.Num(k + 3), t.Num(k + 4), NormalizeAngle(t.Num(k + 5))};
    s.X_BL = MountingPose(X_OB, X_OL, rear, params);
    k += 11;
    s.stamp = t.Stamp(k);
    out->odom = {s.stamp, X_OB};
  } else {
    if (rear) s.X_BL = RearConvention(params);
    s.stamp = t.Stamp(k);
  }
  out->scan = std::move(s);
}

void ParseOdom(Tokens& t, Parsed* out) {
  if (t.size() != 10) {
    t.Fail("ODOM needs 10 fields, found " + std::to_string(t.size()));
    return;
  }
  const Pose2 pose{t.Num(1), t.Num(2), NormalizeAngle(t.Num(3))};
  out->odom = {t.Stamp(7), pose};
}

// Laser line kinds, per laser in the order of preference when a log holds
// several: the front laser's, then the rear laser's (kRearKinds on).
enum LaserKind { kRobotLaser = 0, kFlaser = 1, kRawLaser = 2, kKindsPerLaser = 3, kLaserKinds = 6 };
constexpr int kRearKinds = kKindsPerLaser;
constexpr const char* kLaserKindName[kLaserKinds] = {"ROBOTLASER1", "FLASER", "RAWLASER1",
                                                     "ROBOTLASER2", "RLASER", "RAWLASER2"};

struct Stamped {
  LogRecord record;
  int laser_kind;  // LaserKind of a scan (+ kRearKinds for the rear laser's); -1 for odometry
  int nonfinite_ranges = 0;  // of a scan: readings "nan" or "inf" (no return)
  int64_t line = 0;          // of a scan: its line number
};

}  // namespace

FlaserGeometry GuessFlaserGeometry(int beams, double resolution_deg) {
  constexpr double kDeg = std::numbers::pi / 180;
  const auto centred = [beams](double increment_rad) {
    return FlaserGeometry{-0.5 * (beams - 1) * increment_rad, increment_rad};
  };
  switch (beams) {
    case 180: case 181: return {-90 * kDeg, 1 * kDeg};
    case 360: case 361: return {-90 * kDeg, 0.5 * kDeg};
    case 400: case 401: return {-50 * kDeg, 0.25 * kDeg};
    case 540: case 541: return centred(0.5 * kDeg);
    case 681: case 682: case 683: case 769: return centred(360.0 / 1024 * kDeg);
    case 1080: case 1081: return centred(0.25 * kDeg);
    default:
      // One beam: on the laser's axis, the increment nominal (it must be > 0).
      if (beams <= 1) return {0.0, 180 * kDeg};
      if (resolution_deg > 0 && resolution_deg * (beams - 1) <= 360) {
        return centred(resolution_deg * kDeg);
      }
      return {-90 * kDeg, 180 * kDeg / (beams - 1)};
  }
}

Status CarmenReadOptions::Validate() const {
  if (laser_id.empty()) return InvalidArgument("carmen laser_id is empty");
  if (read_rear && (rear_laser_id.empty() || rear_laser_id == laser_id)) {
    return InvalidArgument("carmen rear_laser_id must be set and differ from laser_id");
  }
  if (!(wheel_base_m > 0)) return InvalidArgument("carmen wheel_base_m must be positive");
  if (!(flaser_range_max_m > range_min_m) || !(range_min_m >= 0)) {
    return InvalidArgument("carmen range limits must satisfy 0 <= range_min < flaser_range_max");
  }
  return Status::Ok();
}

Result<CarmenLog> ReadCarmenLog(const std::string& path, const CarmenReadOptions& options) {
  OM_RETURN_IF_ERROR(options.Validate());
  Result<TextLines> in = TextLines::Open(path);
  if (!in.ok()) return NotFound("cannot open CARMEN log '" + path + "'");
  CarmenLog log;
  LogParams params;
  std::vector<Stamped> items;
  std::string line;
  while (in->Next(&line)) {
    ++log.lines;
    if (line.empty() || line[0] == '#') continue;
    Tokens t(line);
    if (t.size() == 0) continue;
    Parsed p;
    const std::string& type = t[0];
    int laser_kind = -1;
    const bool rear = type == "RLASER" || type == "RAWLASER2" || type == "ROBOTLASER2";
    if (rear && (!options.read_rear || !params.use_rear_laser)) {
      ++log.other_laser_scans_ignored;
      continue;
    }
    if (type == "FLASER" || type == "RLASER") {
      ParseFlaser(t, options, params, rear, &p);
      laser_kind = kFlaser;
    } else if (type == "RAWLASER1" || type == "RAWLASER2" || type == "ROBOTLASER1" || type == "ROBOTLASER2") {
      const bool robot = type.rfind("ROBOTLASER", 0) == 0;
      ParseRawLaser(t, options, params, robot, rear, &p);
      laser_kind = robot ? kRobotLaser : kRawLaser;
    } else if (type == "ODOM") {
      if (!options.odom_lines) continue;
      ParseOdom(t, &p);
    } else if (type == "RAWLASER3" || type == "RAWLASER4") {
      ++log.other_laser_scans_ignored;
      continue;
    } else if (type == "PARAM") {
      ParseParam(t, &params);
      log.rear_laser_param_off = !params.use_rear_laser;
    } else {
      continue;  // SYNC, TRUEPOS, ...: not measurements
    }
    if (!t.ok()) {
      log.problems.push_back(path + ":" + std::to_string(log.lines) + ": " + type + ": " +
                             t.error());
      continue;
    }
    if (p.odom) {
      Odometry o;
      o.stamp = p.odom->first;
      o.X_OB = p.odom->second;
      items.push_back({{"", o}, -1});
    }
    if (p.scan) {
      items.push_back({{rear ? options.rear_laser_id : options.laser_id, std::move(*p.scan)},
                       laser_kind + (rear ? kRearKinds : 0), t.nonfinite_ranges(), log.lines});
    }
  }
  OM_RETURN_IF_ERROR(in->status());
  // One kind of line per laser only: the others repeat the same scans.
  int64_t per_kind[kLaserKinds] = {};
  for (const Stamped& s : items) {
    if (s.laser_kind >= 0) ++per_kind[s.laser_kind];
  }
  int chosen[2] = {0, kRearKinds};  // front, rear
  for (int& c : chosen) {
    const int last = c + kKindsPerLaser - 1;
    while (c < last && per_kind[c] == 0) ++c;
  }
  if (per_kind[chosen[0]] > 0) log.laser_message = kLaserKindName[chosen[0]];
  if (per_kind[chosen[1]] > 0) log.rear_laser_message = kLaserKindName[chosen[1]];
  std::erase_if(items, [&](const Stamped& s) {
    const bool other = s.laser_kind >= 0 && s.laser_kind != chosen[s.laser_kind >= kRearKinds];
    log.duplicate_scans_ignored += other;
    if (!other && s.nonfinite_ranges > 0) {
      if (log.nonfinite_ranges == 0) log.first_nonfinite_range = path + ":" + std::to_string(s.line);
      log.nonfinite_ranges += s.nonfinite_ranges;
    }
    return other;
  });
  // By stamp; on one stamp in file order (a laser line's own odometry pose
  // is read before its scan). Ordering odometry before every scan of its
  // stamp put all of a coarsely stamped log's odometry before its first scan.
  std::stable_sort(items.begin(), items.end(),
                   [](const Stamped& a, const Stamped& b) { return a.record.stamp() < b.record.stamp(); });
  // Wheel distances from consecutive odometry poses.
  std::optional<Pose2> previous;
  std::optional<Time> previous_scan[2];  // front, rear
  for (Stamped& s : items) {
    if (s.laser_kind >= 0) {
      std::optional<Time>& last = previous_scan[s.laser_kind >= kRearKinds];
      log.repeated_scan_stamps += last == s.record.stamp();
      last = s.record.stamp();
      log.rear_scans += s.laser_kind >= kRearKinds;
    }
    if (auto* o = std::get_if<Odometry>(&s.record.data)) {
      if (previous) {
        const WheelDistances w = WheelDistancesBetween(*previous, o->X_OB, options.wheel_base_m);
        o->left_m = w.left_m;
        o->right_m = w.right_m;
      }
      previous = o->X_OB;
      ++log.odometry;
    } else {
      ++log.scans;
    }
    log.records.push_back(std::move(s.record));
  }
  return log;
}

}  // namespace omnimerge
