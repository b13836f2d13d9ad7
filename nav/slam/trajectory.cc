#include "nav/slam/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "robot/file_io.h"

namespace omnimerge::nav {

std::string FormatTrajectory(const std::vector<TimedPose>& poses) {
  std::string out = "# omnimerge-trajectory " + std::to_string(kTrajectoryVersion) +
                    "\n# stamp_s x_m y_m theta_rad\n";
  char buf[4 * 320 + 8];  // "%.6f" of a double is at most 317 characters (1e308)
  for (const TimedPose& p : poses) {
    std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f %.6f\n", p.stamp_s, p.pose.x, p.pose.y,
                  p.pose.theta);
    out += buf;
  }
  return out;
}

Result<std::vector<TimedPose>> ParseTrajectory(const std::string& text, const std::string& src) {
  std::istringstream in(text);
  std::string line;
  int no = 0;
  bool have_version = false;
  std::vector<TimedPose> out;
  while (std::getline(in, line)) {
    ++no;
    const std::string where = src + ":" + std::to_string(no) + ": ";
    if (line.empty()) continue;
    if (line[0] == '#') {
      int v = 0;
      if (std::sscanf(line.c_str(), "# omnimerge-trajectory %d", &v) == 1) {
        if (v < 1 || v > kTrajectoryVersion) {
          return DataLoss(where + "trajectory version " + std::to_string(v) + " not supported");
        }
        have_version = true;
      }
      continue;
    }
    if (!have_version) return DataLoss(where + "missing '# omnimerge-trajectory 1' header");
    TimedPose p;
    std::istringstream ls(line);
    std::string extra;
    if (!(ls >> p.stamp_s >> p.pose.x >> p.pose.y >> p.pose.theta) || !p.pose.IsFinite() ||
        !std::isfinite(p.stamp_s) || ls >> extra) {
      return DataLoss(where + "expected 'stamp_s x_m y_m theta_rad'");
    }
    if (!out.empty() && p.stamp_s < out.back().stamp_s) {
      return DataLoss(where + "stamps must not decrease");
    }
    out.push_back(p);
  }
  if (!have_version) return DataLoss(src + ": missing '# omnimerge-trajectory 1' header");
  return out;
}

Result<std::vector<TimedPose>> ParsePlainTrajectory(const std::string& text, const std::string& src) {
  std::istringstream in(text);
  std::string line;
  int no = 0;
  size_t columns = 0;
  std::vector<TimedPose> out;
  while (std::getline(in, line)) {
    ++no;
    const std::string where = src + ":" + std::to_string(no) + ": ";
    std::istringstream ls(line);
    std::vector<double> v;
    std::string word;
    while (ls >> word) {
      if (v.empty() && word[0] == '#') break;
      char* end = nullptr;
      const double d = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end != '\0' || !std::isfinite(d)) {
        return DataLoss(where + "'" + word + "' is not a finite number");
      }
      v.push_back(d);
    }
    if (v.empty()) continue;
    if (columns == 0) columns = v.size();
    if ((v.size() != 4 && v.size() != 8) || v.size() != columns) {
      return DataLoss(where + std::to_string(v.size()) + " columns; expected 'stamp_s x_m y_m theta_rad' (4) or " +
                      "'stamp_s x y z qx qy qz qw' (8) on every line" +
                      (columns != v.size() ? " (the first pose has " + std::to_string(columns) + ")" : ""));
    }
    TimedPose p{v[0], {v[1], v[2], 0}};
    if (columns == 4) {
      p.pose.theta = NormalizeAngle(v[3]);
    } else {
      const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
      if (!(qx * qx + qy * qy + qz * qz + qw * qw > 1e-12)) return DataLoss(where + "zero quaternion");
      p.pose.theta = std::atan2(2 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz);
    }
    out.push_back(p);
  }
  if (out.empty()) return DataLoss(src + ": no pose");
  std::stable_sort(out.begin(), out.end(), [](const TimedPose& a, const TimedPose& b) { return a.stamp_s < b.stamp_s; });
  return out;
}

Result<std::vector<Relation>> ReadRelations(const std::string& path) {
  Result<TextLines> in = TextLines::Open(path);
  if (!in.ok()) return NotFound("cannot read relations file '" + path + "'");
  std::vector<Relation> out;
  std::string line;
  while (in->Next(&line)) {
    const int64_t no = in->line_number();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    Relation r;
    double dz, roll, pitch;
    if (!(ls >> r.t1 >> r.t2 >> r.delta.x >> r.delta.y >> dz >> roll >> pitch >> r.delta.theta) ||
        !r.delta.IsFinite() || !std::isfinite(r.t1) || !std::isfinite(r.t2)) {
      return DataLoss(path + ":" + std::to_string(no) + ": expected 't1 t2 dx dy dz roll pitch yaw'");
    }
    r.delta.theta = NormalizeAngle(r.delta.theta);
    out.push_back(r);
  }
  OM_RETURN_IF_ERROR(in->status());
  if (out.empty()) return DataLoss(path + ": no relations");
  return out;
}

const TimedPose* NearestInTime(const std::vector<TimedPose>& poses, double t, double max_dt_s) {
  auto it = std::lower_bound(poses.begin(), poses.end(), t,
                             [](const TimedPose& p, double v) { return p.stamp_s < v; });
  const TimedPose* best = nullptr;
  if (it != poses.end()) best = &*it;
  if (it != poses.begin()) {
    const TimedPose* prev = &*std::prev(it);
    if (!best || std::abs(prev->stamp_s - t) < std::abs(best->stamp_s - t)) best = prev;
  }
  return best && std::abs(best->stamp_s - t) <= max_dt_s ? best : nullptr;
}

std::vector<int> PairInTime(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& reference,
                            double max_dt_s) {
  const auto by_stamp = [](const TimedPose& p, double v) { return p.stamp_s < v; };
  std::vector<int> pair(estimate.size(), -1);
  for (size_t i = 0; i < estimate.size();) {
    const double t = estimate[i].stamp_s;
    size_t run = i + 1;  // estimate[i, run) share stamp t
    while (run < estimate.size() && estimate[run].stamp_s == t) ++run;
    const auto first = std::lower_bound(reference.begin(), reference.end(), t, by_stamp);
    const auto last = std::upper_bound(reference.begin(), reference.end(), t,
                                       [](double v, const TimedPose& p) { return v < p.stamp_s; });
    const bool in_order = run - i > 1 && last - first == static_cast<std::ptrdiff_t>(run - i);
    for (size_t k = i; k < run; ++k) {
      if (in_order) {
        pair[k] = static_cast<int>(first - reference.begin() + (k - i));
      } else if (const TimedPose* p = NearestInTime(reference, t, max_dt_s)) {
        pair[k] = static_cast<int>(p - reference.data());
      }
    }
    i = run;
  }
  return pair;
}

namespace {

// Whether another pose of `poses` (sorted by stamp) has p's stamp.
bool SharedStamp(const std::vector<TimedPose>& poses, const TimedPose& p) {
  const size_t k = &p - poses.data();
  return (k > 0 && poses[k - 1].stamp_s == p.stamp_s) || (k + 1 < poses.size() && poses[k + 1].stamp_s == p.stamp_s);
}

}  // namespace

Result<RelationsError> EvaluateRelations(const std::vector<TimedPose>& poses,
                                         const std::vector<Relation>& relations,
                                         double max_dt_s) {
  const auto nearest = [&](double t) { return NearestInTime(poses, t, max_dt_s); };
  RelationsError r;
  std::vector<double> et, er;
  for (const Relation& rel : relations) {
    const TimedPose* a = nearest(rel.t1);
    const TimedPose* b = nearest(rel.t2);
    if (!a || !b) {
      ++r.skipped;
      continue;
    }
    if (SharedStamp(poses, *a) || SharedStamp(poses, *b)) {
      ++r.ambiguous;
      continue;
    }
    const Pose2 d = a->pose.Between(b->pose);
    const Pose2 e = rel.delta.Between(d);
    et.push_back(std::hypot(e.x, e.y));
    er.push_back(std::abs(e.theta) * 180 / std::numbers::pi);
  }
  if (et.empty()) {
    return InvalidArgument("no relation has trajectory poses within " + std::to_string(max_dt_s) +
                           " s of both its stamps" +
                           (r.ambiguous > 0 ? " that no other pose shares (" + std::to_string(r.ambiguous) +
                                                  " relations fall on repeated stamps)"
                                            : std::string()));
  }
  auto mean_std = [](const std::vector<double>& v, double* m, double* s) {
    double sum = 0, sq = 0;
    for (double x : v) sum += x;
    *m = sum / v.size();
    for (double x : v) sq += (x - *m) * (x - *m);
    *s = v.size() > 1 ? std::sqrt(sq / (v.size() - 1)) : 0;
  };
  r.relations = static_cast<int>(et.size());
  mean_std(et, &r.translational_error_mean, &r.translational_error_std);
  mean_std(er, &r.rotational_error_mean_deg, &r.rotational_error_std_deg);
  for (double x : et) {
    r.translational_error_max = std::max(r.translational_error_max, x);
    r.translational_error_sq_mean += x * x / et.size();
  }
  return r;
}

Result<AbsoluteTrajectoryError> EvaluateAbsoluteTrajectory(const std::vector<TimedPose>& estimate,
                                                           const std::vector<TimedPose>& reference,
                                                           double max_dt_s) {
  AbsoluteTrajectoryError r;
  std::vector<std::pair<Pose2, Pose2>> pairs;  // (X_MB, X_RB)
  const std::vector<int> paired = PairInTime(estimate, reference, max_dt_s);
  for (size_t i = 0; i < estimate.size(); ++i) {
    const Pose2& e = estimate[i].pose;
    if (paired[i] >= 0 && e.IsFinite() && reference[paired[i]].pose.IsFinite()) {
      pairs.emplace_back(e, reference[paired[i]].pose);
    } else {
      ++r.skipped;
    }
  }
  if (pairs.size() < 2) {
    return InvalidArgument("fewer than 2 estimated poses have a reference pose within " + std::to_string(max_dt_s) +
                           " s");
  }
  const double n = static_cast<double>(pairs.size());
  double mx = 0, my = 0, rx = 0, ry = 0;
  for (const auto& [m, ref] : pairs) {
    mx += m.x / n;
    my += m.y / n;
    rx += ref.x / n;
    ry += ref.y / n;
  }
  // Rotation maximising sum ref_c . R(a) m_c: a = atan2(sum cross, sum dot).
  double dot = 0, cross = 0;
  for (const auto& [m, ref] : pairs) {
    const double ax = m.x - mx, ay = m.y - my, bx = ref.x - rx, by = ref.y - ry;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
  }
  if (!(std::hypot(dot, cross) > 1e-12)) {
    return InvalidArgument("the paired poses do not spread out: no rotation to align");
  }
  const double a = std::atan2(cross, dot), c = std::cos(a), s = std::sin(a);
  r.X_RM = {rx - (c * mx - s * my), ry - (s * mx + c * my), a};
  double sq = 0, sq_rot = 0;
  for (const auto& [m, ref] : pairs) {
    const Pose2 aligned = r.X_RM * m;
    const double d = TranslationDistance(aligned, ref);
    const double dr = RotationDistance(aligned, ref) * 180 / std::numbers::pi;
    sq += d * d;
    sq_rot += dr * dr;
    r.mean_m += d / n;
    r.max_m = std::max(r.max_m, d);
  }
  r.poses = static_cast<int>(pairs.size());
  r.rmse_m = std::sqrt(sq / n);
  r.rotation_rmse_deg = std::sqrt(sq_rot / n);
  return r;
}

}  // namespace omnimerge::nav
