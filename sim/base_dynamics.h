// Planar dynamics of a differential-drive base in Box2D.
//
// The base is one rigid body (the footprint, corners chamfered) moving among
// static edges (the world's slice at collision height). Each physics step:
//   1. the controller ramps its reference (v_ref, w_ref) towards the clamped
//      command within the acceleration limits (Stop() jumps to zero);
//   2. the wheels apply the impulses that would bring the body to the
//      reference in one step (wheel contact points at y = +-b/2 on the axle
//      through the centre of mass) and cancel its sideways velocity, each
//      wheel limited by its tyre friction (mu * m g / 2, friction circle) and
//      its motor (max force);
//   3. Box2D steps the body against the walls, with continuous collision
//      (time of impact) so no speed tunnels through a wall.
// A wheel whose traction saturates on friction spins at its set speed (slip:
// the encoder counts travel the base did not make); one that saturates on its
// motor stalls (turns with the ground). Unsaturated wheels roll: the encoder
// reads the base's own motion.
#pragma once

#include <memory>
#include <vector>

#include "robot/measurements.h"
#include "robot/robot_description.h"
#include "worlds/world_mesh.h"

class b2World;
class b2Body;

namespace omnimerge::sim {

struct DynamicsOptions {
  double mass_kg = 14.0;            // kg, P3-DX (9 kg) with lasers, camera and laptop
  double tyre_friction = 0.6;       // mu, tyre on floor
  double motor_max_force_n = 60.0;  // N per wheel at the tyre (stall force)
  double body_friction = 0.3;       // mu, body against walls and furniture
  double corner_chamfer_m = 0.05;   // m, cut off each footprint corner
  int velocity_iterations = 8;      // Box2D solver iterations
  int position_iterations = 3;

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("mass", mass_kg, "kg");
    v("tyre_friction", tyre_friction, "mu");
    v("motor_max_force", motor_max_force_n, "N");
    v("body_friction", body_friction, "mu");
    v("corner_chamfer", corner_chamfer_m, "m");
    v("velocity_iterations", velocity_iterations, "iterations");
    v("position_iterations", position_iterations, "iterations");
  }
};

// Everything that defines the base's future motion (copyable, hashable).
struct BaseState {
  Pose2 X_WB;               // ground-truth pose of the base in the world
  double vx = 0, vy = 0;    // m/s, velocity of the base origin in W
  double omega = 0;         // rad/s
  double v_ref = 0;         // m/s, controller reference after acceleration limits
  double w_ref = 0;         // rad/s
  double cmd_v = 0;         // m/s, last command (clamped)
  double cmd_w = 0;         // rad/s
  bool slip_left = false;   // last step: wheel saturated on friction (spinning)
  bool slip_right = false;
  bool stall_left = false;  // last step: wheel saturated on its motor
  bool stall_right = false;
  bool in_contact = false;  // last step: touching a wall or furniture
  bool operator==(const BaseState&) const = default;
};

// True wheel travel of one step (m), as the encoders count it.
struct WheelTravel {
  double left_m = 0, right_m = 0;
};

class BaseDynamics {
 public:
  BaseDynamics(const BaseSpec& base, const DynamicsOptions& options,
               const std::vector<worlds::Segment2>& obstacles);
  ~BaseDynamics();
  BaseDynamics(const BaseDynamics&) = delete;
  BaseDynamics& operator=(const BaseDynamics&) = delete;

  // Puts the body where `state` says (its contacts are found again).
  void Reset(const BaseState& state);
  // Clamps and stores a command (stop = zero now, no ramp).
  static void Command(const BaseSpec& base, double v, double w, bool stop, BaseState* state);
  // One step of dt seconds; updates *state and returns the encoder travel.
  WheelTravel Step(double dt, BaseState* state);

 private:
  BaseSpec base_;
  DynamicsOptions options_;
  std::unique_ptr<b2World> world_;
  b2Body* body_ = nullptr;
};

}  // namespace omnimerge::sim
