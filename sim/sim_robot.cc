#include "sim/sim_robot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace omnimerge::sim {
namespace {

// |cos| of the angle between a ray of unit direction (dx, dy) and the normal of `g`.
double Incidence(const worlds::Segment2& g, double dx, double dy) {
  const double ex = g.b.x - g.a.x, ey = g.b.y - g.a.y;
  const double len2 = ex * ex + ey * ey;
  return len2 > 0 ? std::abs(dx * ey - dy * ex) / std::sqrt(len2) : 0;
}

// k when a / b is (within 1e-9) the whole number k >= 1, else an error.
Result<int64_t> WholeRatio(double a, double b, const std::string& what) {
  const double r = a / b;
  const double k = std::round(r);
  if (!(k >= 1 && std::abs(r - k) < 1e-9 * std::max(1.0, k))) {
    char why[160];
    std::snprintf(why, sizeof why, "%s rate %g Hz is not a whole fraction of the %g Hz physics rate (%.6g steps)",
                  what.c_str(), b, a, r);
    return InvalidArgument(why);
  }
  return static_cast<int64_t>(k);
}

}  // namespace

Status SimOptions::Validate() const {
  if (!(physics_rate_hz >= 50 && physics_rate_hz <= 100000)) {
    return InvalidArgument("physics_rate must be in [50, 100000] Hz, got " +
                           std::to_string(physics_rate_hz));
  }
  OM_RETURN_IF_ERROR(laser.Validate());
  OM_RETURN_IF_ERROR(odometry.Validate());
  OM_RETURN_IF_ERROR(dynamics.Validate());
  for (double h : collision_heights_m) {
    if (!(h > 0 && std::isfinite(h))) return InvalidArgument("collision_heights must be > 0 m");
  }
  for (double p : laser_phase_s) {
    if (!(p >= 0 && std::isfinite(p))) return InvalidArgument("laser_phase must be >= 0 s");
  }
  if (!(grid_cell_m > 0.01 && grid_cell_m < 100)) return InvalidArgument("grid_cell must be in (0.01, 100) m");
  return Status::Ok();
}

Result<std::shared_ptr<const SimModel>> SimModel::Create(const SimGeometry& geometry,
                                                         const RobotDescription& description,
                                                         const SimOptions& options) {
  OM_RETURN_IF_ERROR(description.Validate());
  OM_RETURN_IF_ERROR(options.Validate());
  if (!geometry.slice) return InvalidArgument("SimGeometry has no slice function");
  std::shared_ptr<SimModel> m(new SimModel());
  m->description_ = description;
  m->options_ = options;
  m->step_ = Duration::FromNanoseconds(std::llround(1e9 / options.physics_rate_hz));
  OM_ASSIGN_OR_RETURN(m->odometry_period_steps_,
                      WholeRatio(options.physics_rate_hz, options.odometry.rate_hz, "odometry"));
  int64_t laser_period = 0;
  OM_ASSIGN_OR_RETURN(laser_period, WholeRatio(options.physics_rate_hz, options.laser.rate_hz, "laser"));
  std::map<double, int> grid_of_height;
  for (size_t i = 0; i < description.sensors.size(); ++i) {
    const SensorSpec& s = description.sensors[i];
    if (s.kind != "laser") continue;
    LaserModel l;
    l.sensor = static_cast<int>(i);
    l.id = s.id;
    l.X_BL = s.X_BS;
    l.height_m = s.height_m;
    l.period_steps = laser_period;
    const size_t k = m->lasers_.size();
    const double phase = k < options.laser_phase_s.size() ? options.laser_phase_s[k] : 0.0;
    const double phase_steps = phase * options.physics_rate_hz;
    if (std::abs(phase_steps - std::round(phase_steps)) > 1e-6) {
      return InvalidArgument("laser_phase[" + std::to_string(k) +
                             "] must be a whole number of physics steps");
    }
    l.phase_steps = std::llround(phase_steps);
    auto [it, inserted] = grid_of_height.emplace(s.height_m, static_cast<int>(m->grids_.size()));
    if (inserted) {
      m->grids_.emplace_back(geometry.slice(s.height_m), GridOptions{.cell_size_m = options.grid_cell_m, .cull_back_faces = options.cull_back_faces});
    }
    l.grid = it->second;
    m->lasers_.push_back(l);
  }
  for (double h : options.collision_heights_m) {
    std::vector<worlds::Segment2> s = geometry.slice(h);
    m->collision_.insert(m->collision_.end(), s.begin(), s.end());
  }
  m->ray_world_ = RayWorld3d(geometry.mesh);
  m->triangle_material_ = geometry.mesh.triangle_material;
  m->reflectivity_ = geometry.reflectivity;
  m->fan_ = FanTable(options.laser.angle_min(), options.laser.angle_increment(), options.laser.beams());
  if (options.laser.sweep) {
    m->sweep_steps_ = static_cast<int64_t>(std::ceil(options.laser.sweep_s() * options.physics_rate_hz - 1e-9));
  }
  return std::shared_ptr<const SimModel>(std::move(m));
}

uint64_t SimState::Hash() const {
  StateHasher h;
  h.Add(step);
  h.Add(static_cast<uint64_t>(delivered));
  for (double v : {base.X_WB.x, base.X_WB.y, base.X_WB.theta, base.vx, base.vy, base.omega,
                   base.v_ref, base.w_ref, base.cmd_v, base.cmd_w, roll_rad, pitch_rad,
                   odometry.X_OB.x, odometry.X_OB.y, odometry.X_OB.theta, odometry.left_m,
                   odometry.right_m}) {
    h.Add(v);
  }
  h.Add(static_cast<uint64_t>(base.slip_left | base.slip_right << 1 | base.stall_left << 2 |
                              base.stall_right << 3 | base.in_contact << 4));
  odometry_rng.HashInto(h);
  for (const Rng& r : laser_rng) r.HashInto(h);
  h.Add(scans);
  h.Add(odometry_messages);
  for (const Pose2& p : recent_X_WB) {
    for (double v : {p.x, p.y, p.theta}) h.Add(v);
  }
  return h.value();
}

SimulatedRobot::SimulatedRobot(std::shared_ptr<const SimModel> model, const Pose2& X_WB,
                               std::optional<uint64_t> seed_override)
    : model_(std::move(model)) {
  OM_CHECK(model_ != nullptr && X_WB.IsFinite());
  const uint64_t seed = seed_override.value_or(model_->options().seed);
  state_.base.X_WB = X_WB;
  if (model_->sweep_steps() > 0) state_.recent_X_WB = {X_WB};
  state_.odometry_rng = Rng(StreamSeed(seed, kOdometryStream));
  for (size_t i = 0; i < model_->lasers().size(); ++i) {
    state_.laser_rng.emplace_back(StreamSeed(seed, kLaserStreamBase + i));
  }
  dynamics_ = std::make_unique<BaseDynamics>(model_->description().base, model_->options().dynamics,
                                             model_->collision());
  dynamics_->Reset(state_.base);
}

SimulatedRobot::~SimulatedRobot() = default;

Time SimulatedRobot::Now() const {
  return Time::FromNanoseconds(state_.step * model_->step().nanoseconds());
}

void SimulatedRobot::SetState(const SimState& state) {
  OM_CHECK(state.laser_rng.size() == model_->lasers().size());
  state_ = state;
  // A kidnap (the base elsewhere than the sweep's newest pose): the sweep's
  // poses start again there, as after construction.
  std::vector<Pose2>& r = state_.recent_X_WB;
  if (model_->sweep_steps() > 0 && (r.empty() || !(r.back() == state_.base.X_WB))) r = {state_.base.X_WB};
  dynamics_->Reset(state_.base);
}

void SimulatedRobot::SetTilt(double roll, double pitch) {
  state_.roll_rad = std::isfinite(roll) ? roll : 0;
  state_.pitch_rad = std::isfinite(pitch) ? pitch : 0;
}

void SimulatedRobot::Step() {
  const SimModel& m = *model_;
  const WheelTravel w = dynamics_->Step(m.dt(), &state_.base);
  AddWheelTravel(m.options().odometry, m.description().base.wheel_base_m, w.left_m, w.right_m,
                 &state_.odometry_rng, &state_.odometry);
  ++state_.step;
  state_.delivered = false;
  if (const int64_t keep = model_->sweep_steps() + 1; keep > 1) {
    std::vector<Pose2>& r = state_.recent_X_WB;
    r.push_back(state_.base.X_WB);
    if (static_cast<int64_t>(r.size()) > keep) r.erase(r.begin(), r.end() - keep);
  }
}

Status SimulatedRobot::SpinUntil(Time until, SensorSink& sink) {
  const int64_t step_ns = model_->step().nanoseconds();
  while (true) {
    if (!state_.delivered) {
      Deliver(sink);
      state_.delivered = true;
    }
    if ((state_.step + 1) * step_ns > until.nanoseconds()) break;
    Step();
  }
  return Status::Ok();
}

void SimulatedRobot::Deliver(SensorSink& sink) {
  const int64_t n = state_.step;
  if (n % model_->odometry_period_steps() == 0) {
    sink.AddOdometry(TakeOdometry(Now(), &state_.odometry));
    ++state_.odometry_messages;
  }
  if (!model_->options().lasers) return;
  // A sweeping scan is delivered when its last beam is taken.
  const int64_t start = n - model_->sweep_steps();
  for (size_t i = 0; i < model_->lasers().size(); ++i) {
    const LaserModel& l = model_->lasers()[i];
    if (start < l.phase_steps || (start - l.phase_steps) % l.period_steps != 0) continue;
    const LaserScan scan = SimulateScan(static_cast<int>(i));
    sink.AddScan(l.id, scan);
    ++state_.scans;
  }
}

LaserScan SimulatedRobot::SimulateScan(int index) {
  const bool tilted = state_.roll_rad != 0 || state_.pitch_rad != 0;
  LaserScan scan;
  scan.stamp = Now();
  scan.X_BL = model_->lasers()[index].X_BL;
  const int64_t sweep = model_->sweep_steps();
  if (sweep == 0) {
    CastLaser(index, tilted, &truth_);
  } else {
    // Beam k at t_k = stamp + k dt_beam, the base interpolated between the
    // two physics steps around it (recent_X_WB[j] is at step - (size - 1 - j)).
    const UrgOptions& o = model_->options().laser;
    scan.stamp = Now() - Duration::FromNanoseconds(sweep * model_->step().nanoseconds());
    scan.time_increment = static_cast<float>(o.time_increment());
    const std::vector<Pose2>& r = state_.recent_X_WB;
    const double first = static_cast<double>(static_cast<int64_t>(r.size()) - 1 - sweep);  // steps into r of the stamp
    beam_X_WB_.resize(o.beams());
    for (int k = 0; k < o.beams(); ++k) {
      const double u = std::clamp(first + scan.BeamTime(k) * model_->options().physics_rate_hz, 0.0,
                                  static_cast<double>(r.size() - 1));
      const size_t j = std::min(static_cast<size_t>(u), r.size() - 1);
      const Pose2& a = r[j];
      const Pose2& b = r[std::min(j + 1, r.size() - 1)];
      const double f = u - static_cast<double>(j);
      beam_X_WB_[k] = {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                       a.theta + f * NormalizeAngle(b.theta - a.theta)};
    }
    CastLaser(index, tilted, &truth_, &beam_X_WB_);
  }
  FillUrgScan(model_->options().laser, truth_, &state_.laser_rng[index], &scan);
  return scan;
}

void SimulatedRobot::CastLaser(int index, bool use_3d, std::vector<BeamTruth>* out,
                               const std::vector<Pose2>* beam_X_WB) {
  const SimModel& m = *model_;
  const LaserModel& l = m.lasers()[index];
  const FanTable& fan = m.fan();
  const double max_range = m.options().laser.range_max_m;
  OM_CHECK(beam_X_WB == nullptr || static_cast<int>(beam_X_WB->size()) == fan.size());
  out->assign(fan.size(), BeamTruth{LaserScan::kNoReturn, 0});
  if (!use_3d && beam_X_WB) {
    const SegmentGrid& grid = m.grid(l.grid);
    for (int k = 0; k < fan.size(); ++k) {
      const Pose2 X_WL = (*beam_X_WB)[k] * l.X_BL;
      const double heading = X_WL.theta + fan.angle_min + k * fan.angle_increment;
      const RayHit h = grid.CastRay({X_WL.x, X_WL.y}, heading, max_range);
      if (!h.hit()) continue;
      (*out)[k] = {h.distance, m.Reflectivity(grid.segments()[h.segment].material) *
                                   Incidence(grid.segments()[h.segment], std::cos(heading), std::sin(heading))};
    }
    return;
  }
  const Pose2 X_WL = state_.base.X_WB * l.X_BL;
  if (!use_3d) {
    const SegmentGrid& grid = m.grid(l.grid);
    grid.CastFan(X_WL, fan, max_range, &scratch_, &hits_);
    const double c = std::cos(X_WL.theta), s = std::sin(X_WL.theta);
    for (int k = 0; k < fan.size(); ++k) {
      if (!hits_[k].hit()) continue;
      const worlds::Segment2& g = grid.segments()[hits_[k].segment];
      const double dx = c * fan.cos_k[k] - s * fan.sin_k[k], dy = s * fan.cos_k[k] + c * fan.sin_k[k];
      (*out)[k] = {hits_[k].distance, m.Reflectivity(g.material) * Incidence(g, dx, dy)};
    }
    return;
  }
  // 3D: R_WB = Rz(theta) Ry(pitch) Rx(roll); base origin on the floor.
  const double cr = std::cos(state_.roll_rad), sr = std::sin(state_.roll_rad);
  const double cp = std::cos(state_.pitch_rad), sp = std::sin(state_.pitch_rad);
  const double cl = std::cos(l.X_BL.theta), sl = std::sin(l.X_BL.theta);
  double R[3][3] = {};
  Vec3 from{};
  auto rot = [&](double x, double y, double z) {
    return Vec3{R[0][0] * x + R[0][1] * y + R[0][2] * z, R[1][0] * x + R[1][1] * y + R[1][2] * z,
                R[2][0] * x + R[2][1] * y + R[2][2] * z};
  };
  auto place = [&](const Pose2& X_WB) {
    const double cy = std::cos(X_WB.theta), sy = std::sin(X_WB.theta);
    const double rows[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                               {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                               {-sp, cp * sr, cp * cr}};
    std::copy(&rows[0][0], &rows[0][0] + 9, &R[0][0]);
    const Vec3 o = rot(l.X_BL.x, l.X_BL.y, l.height_m);
    from = {X_WB.x + o.x, X_WB.y + o.y, o.z};
  };
  place(state_.base.X_WB);
  for (int k = 0; k < fan.size(); ++k) {
    if (beam_X_WB) place((*beam_X_WB)[k]);
    const double bx = cl * fan.cos_k[k] - sl * fan.sin_k[k], by = sl * fan.cos_k[k] + cl * fan.sin_k[k];
    const Vec3 d = rot(bx, by, 0);
    const RayHit3 h = m.ray_world().CastRay(from, d, max_range);
    if (!h.hit()) continue;
    const double cos_inc = std::abs(d.x * h.normal.x + d.y * h.normal.y + d.z * h.normal.z);
    (*out)[k] = {h.distance, m.Reflectivity(m.TriangleMaterial(h.triangle)) * cos_inc};
  }
}

Status SimulatedRobot::SimBase::Send(const VelocityCommand& c) {
  BaseDynamics::Command(robot_->model_->description().base, c.linear_mps, c.angular_radps, false,
                        &robot_->state_.base);
  return Status::Ok();
}

Status SimulatedRobot::SimBase::Stop() {
  BaseDynamics::Command(robot_->model_->description().base, 0, 0, true, &robot_->state_.base);
  return Status::Ok();
}

}  // namespace omnimerge::sim
