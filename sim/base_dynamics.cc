#include "sim/base_dynamics.h"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omnimerge::sim {
namespace {
constexpr double kGravity = 9.81;  // m/s^2
}  // namespace

Status DynamicsOptions::Validate() const {
  if (!(mass_kg > 0 && std::isfinite(mass_kg))) return InvalidArgument("dynamics.mass must be > 0 kg");
  if (!(tyre_friction > 0 && tyre_friction < 10)) {
    return InvalidArgument("dynamics.tyre_friction must be in (0, 10)");
  }
  if (!(motor_max_force_n > 0 && std::isfinite(motor_max_force_n))) {
    return InvalidArgument("dynamics.motor_max_force must be > 0 N");
  }
  if (!(body_friction >= 0 && body_friction < 10)) {
    return InvalidArgument("dynamics.body_friction must be in [0, 10)");
  }
  if (!(corner_chamfer_m >= 0)) return InvalidArgument("dynamics.corner_chamfer must be >= 0 m");
  if (velocity_iterations < 1 || position_iterations < 1) {
    return InvalidArgument("dynamics solver iterations must be >= 1");
  }
  return Status::Ok();
}

BaseDynamics::BaseDynamics(const BaseSpec& base, const DynamicsOptions& options,
                           const std::vector<worlds::Segment2>& obstacles)
    : base_(base), options_(options), world_(std::make_unique<b2World>(b2Vec2(0, 0))) {
  world_->SetContinuousPhysics(true);
  world_->SetWarmStarting(false);  // a step depends on the body state only (SetState exact)
  world_->SetAllowSleeping(false);
  b2BodyDef walls_def;
  b2Body* walls = world_->CreateBody(&walls_def);
  for (const worlds::Segment2& s : obstacles) {
    if (std::hypot(s.b.x - s.a.x, s.b.y - s.a.y) < 1e-4) continue;  // Box2D rejects tiny edges
    b2EdgeShape edge;
    edge.SetTwoSided(b2Vec2(static_cast<float>(s.a.x), static_cast<float>(s.a.y)),
                     b2Vec2(static_cast<float>(s.b.x), static_cast<float>(s.b.y)));
    b2FixtureDef fd;
    fd.shape = &edge;
    fd.friction = static_cast<float>(options.body_friction);
    walls->CreateFixture(&fd);
  }
  b2BodyDef def;
  def.type = b2_dynamicBody;
  def.bullet = true;
  def.allowSleep = false;
  body_ = world_->CreateBody(&def);
  const double hx = base.length_m / 2, hy = base.width_m / 2;
  const double c = std::min(options.corner_chamfer_m, 0.45 * std::min(hx, hy) * 2);
  b2Vec2 pts[8];
  int n = 0;
  auto add = [&](double x, double y) { pts[n++] = b2Vec2(static_cast<float>(x), static_cast<float>(y)); };
  if (c > 0) {
    add(hx, -hy + c), add(hx, hy - c), add(hx - c, hy), add(-hx + c, hy);
    add(-hx, hy - c), add(-hx, -hy + c), add(-hx + c, -hy), add(hx - c, -hy);
  } else {
    add(hx, -hy), add(hx, hy), add(-hx, hy), add(-hx, -hy);
  }
  b2PolygonShape shape;
  shape.Set(pts, n);
  b2FixtureDef fd;
  fd.shape = &shape;
  fd.density = static_cast<float>(options.mass_kg / (4 * hx * hy - 2 * c * c));
  fd.friction = static_cast<float>(options.body_friction);
  body_->CreateFixture(&fd);
}

BaseDynamics::~BaseDynamics() = default;

void BaseDynamics::Reset(const BaseState& s) {
  body_->SetTransform(b2Vec2(static_cast<float>(s.X_WB.x), static_cast<float>(s.X_WB.y)),
                      static_cast<float>(s.X_WB.theta));
  body_->SetLinearVelocity(b2Vec2(static_cast<float>(s.vx), static_cast<float>(s.vy)));
  body_->SetAngularVelocity(static_cast<float>(s.omega));
}

void BaseDynamics::Command(const BaseSpec& base, double v, double w, bool stop, BaseState* s) {
  if (!std::isfinite(v)) v = 0;
  if (!std::isfinite(w)) w = 0;
  s->cmd_v = std::clamp(v, -base.max_linear_mps, base.max_linear_mps);
  s->cmd_w = std::clamp(w, -base.max_angular_radps, base.max_angular_radps);
  if (stop) s->v_ref = s->w_ref = s->cmd_v = s->cmd_w = 0;
}

WheelTravel BaseDynamics::Step(double dt, BaseState* s) {
  const double b = base_.wheel_base_m;
  // 1. Controller ramp.
  const double dv_max = base_.max_linear_accel_mps2 * dt, dw_max = base_.max_angular_accel_radps2 * dt;
  s->v_ref += std::clamp(s->cmd_v - s->v_ref, -dv_max, dv_max);
  s->w_ref += std::clamp(s->cmd_w - s->w_ref, -dw_max, dw_max);
  const double set_l = s->v_ref - 0.5 * b * s->w_ref, set_r = s->v_ref + 0.5 * b * s->w_ref;

  // 2. Wheel impulses (body frame: f forward, l left).
  const double m = body_->GetMass(), inertia = body_->GetInertia();
  // Drive along the mid-step heading, so each step's chord follows the arc
  // the wheels roll (Box2D moves the body along its new velocity).
  const double th = body_->GetAngle() + 0.5 * s->w_ref * dt;
  const double c = std::cos(th), sn = std::sin(th);
  const b2Vec2 v = body_->GetLinearVelocity();
  const double u = v.x * c + v.y * sn, lat = -v.x * sn + v.y * c;
  const double jf = m * (s->v_ref - u), jt = inertia * (s->w_ref - body_->GetAngularVelocity());
  const double jl = -m * lat;
  double f[2] = {0.5 * jf - jt / b, 0.5 * jf + jt / b};  // left, right
  double l[2] = {0.5 * jl, 0.5 * jl};
  bool slip[2] = {false, false}, stall[2] = {false, false};
  const double motor = options_.motor_max_force_n * dt;
  const double grip = options_.tyre_friction * m * kGravity * 0.5 * dt;
  for (int i = 0; i < 2; ++i) {
    if (std::abs(f[i]) > motor) {
      f[i] = std::copysign(motor, f[i]);
      stall[i] = true;
    }
    const double norm = std::hypot(f[i], l[i]);
    if (norm > grip) {
      const double k = grip / norm;
      f[i] *= k;
      l[i] *= k;
      // Sideways skid alone does not spin a wheel; saturating the drive does.
      slip[i] = std::abs(f[i]) > 1e-12 || stall[i];
      stall[i] = false;
    }
  }
  const double fl = f[0] + f[1], ll = l[0] + l[1];
  body_->ApplyLinearImpulseToCenter(
      b2Vec2(static_cast<float>(fl * c - ll * sn), static_cast<float>(fl * sn + ll * c)), true);
  body_->ApplyAngularImpulse(static_cast<float>((f[1] - f[0]) * 0.5 * b), true);

  // 3. Box2D.
  const Pose2 before = s->X_WB;
  world_->Step(static_cast<float>(dt), options_.velocity_iterations, options_.position_iterations);
  double angle = body_->GetAngle();
  if (std::abs(angle) > 4 * std::numbers::pi) {  // keep float precision of the angle
    body_->SetTransform(body_->GetPosition(), static_cast<float>(NormalizeAngle(angle)));
    angle = body_->GetAngle();
  }
  const b2Vec2 p = body_->GetPosition(), v2 = body_->GetLinearVelocity();
  s->X_WB = {p.x, p.y, NormalizeAngle(angle)};
  s->vx = v2.x;
  s->vy = v2.y;
  s->omega = body_->GetAngularVelocity();
  s->slip_left = slip[0], s->slip_right = slip[1];
  s->stall_left = stall[0], s->stall_right = stall[1];
  s->in_contact = false;
  for (b2ContactEdge* e = body_->GetContactList(); e; e = e->next) {
    if (e->contact->IsTouching()) s->in_contact = true;
  }

  // Encoders: rolling wheels read the base's motion, spinning ones their set speed.
  const Pose2 d = before.Between(s->X_WB);
  const double fwd = d.x * std::cos(0.5 * d.theta) + d.y * std::sin(0.5 * d.theta);
  WheelTravel w{fwd - 0.5 * b * d.theta, fwd + 0.5 * b * d.theta};
  if (slip[0]) w.left_m = set_l * dt;
  if (slip[1]) w.right_m = set_r * dt;
  return w;
}

}  // namespace omnimerge::sim
