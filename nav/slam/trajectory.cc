#include "nav/slam/trajectory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

namespace omnimerge::nav {

std::string FormatTrajectory(const std::vector<TimedPose>& poses) {
  std::string out = "# omnimerge-trajectory " + std::to_string(kTrajectoryVersion) +
                    "\n# stamp_s x_m y_m theta_rad\n";
  char buf[128];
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
    if (!(ls >> p.stamp_s >> p.pose.x >> p.pose.y >> p.pose.theta) || !p.pose.IsFinite() ||
        !std::isfinite(p.stamp_s)) {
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

Result<std::vector<Relation>> ReadRelations(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot read relations file '" + path + "'");
  std::vector<Relation> out;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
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
  if (out.empty()) return DataLoss(path + ": no relations");
  return out;
}

Result<RelationsError> EvaluateRelations(const std::vector<TimedPose>& poses,
                                         const std::vector<Relation>& relations,
                                         double max_dt_s) {
  auto nearest = [&](double t) -> const TimedPose* {
    auto it = std::lower_bound(poses.begin(), poses.end(), t,
                               [](const TimedPose& p, double v) { return p.stamp_s < v; });
    const TimedPose* best = nullptr;
    if (it != poses.end()) best = &*it;
    if (it != poses.begin()) {
      const TimedPose* prev = &*std::prev(it);
      if (!best || std::abs(prev->stamp_s - t) < std::abs(best->stamp_s - t)) best = prev;
    }
    return best && std::abs(best->stamp_s - t) <= max_dt_s ? best : nullptr;
  };
  RelationsError r;
  std::vector<double> et, er;
  for (const Relation& rel : relations) {
    const TimedPose* a = nearest(rel.t1);
    const TimedPose* b = nearest(rel.t2);
    if (!a || !b) {
      ++r.skipped;
      continue;
    }
    const Pose2 d = a->pose.Between(b->pose);
    const Pose2 e = rel.delta.Between(d);
    et.push_back(std::hypot(e.x, e.y));
    er.push_back(std::abs(e.theta) * 180 / std::numbers::pi);
  }
  if (et.empty()) {
    return InvalidArgument("no relation has trajectory poses within " + std::to_string(max_dt_s) +
                           " s of both its stamps");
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

}  // namespace omnimerge::nav
