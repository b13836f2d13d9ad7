// The simulated robot: a P3-DX base (Box2D), wheel odometry with the seed-000
// error model, and every "laser" sensor of the RobotDescription simulated as a
// URG-04LX, behind the same omnimerge::Robot interface as hardware and replay.
//
// House style (mujoco/box2d): an immutable SimModel built once from the world
// geometry, the robot description and the options, shared by any number of
// robots; a copyable SimState (time, base, odometry, generators) with a
// Hash(); SimulatedRobot steps Model + State in fixed-step lockstep.
//
//   auto model = sim::SimModel::FromWorld(world, RobotDescription{}, {.seed = 7});
//   sim::SimulatedRobot robot(*model, start_pose);
//   robot.base().Send({.linear_mps = 0.5});
//   robot.SpinUntil(Time::FromSeconds(10), sink);  // scans + odometry, in time order
//   Pose2 X_WB = robot.ground_truth();              // never through the sink
//
// Timing: physics every 1/physics_rate_hz; odometry and each laser at their
// rates (periods must be whole numbers of physics steps). At one time stamp
// the odometry message comes first, then the lasers in description order.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "robot/robot_interface.h"
#include "sim/base_dynamics.h"
#include "sim/odometry_model.h"
#include "sim/ray_caster_2d.h"
#include "sim/ray_world_3d.h"
#include "sim/rng.h"
#include "sim/urg04lx.h"

namespace omnimerge::worlds {
struct World;
}

namespace omnimerge::sim {

struct SimOptions {
  uint64_t seed = 0;                 // scenario seed; every noise source derives its own stream
  double physics_rate_hz = 100;      // Hz, fixed step (>= 50)
  UrgOptions laser;                  // every sensor of kind "laser"
  std::vector<double> laser_phase_s; // s, per laser (description order) delay of the first scan; empty = 0
  OdometryNoise odometry;
  DynamicsOptions dynamics;
  std::vector<double> collision_heights_m = {0.05, 0.20};  // m, slices the base collides with
  double grid_cell_m = 0.5;          // m, cell of the 2D ray caster's grid
  bool cull_back_faces = true;       // 2D rays skip back faces (needs oriented slices, see GridOptions)
  bool lasers = true;                // false: no scans (odometry-only runs)

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("seed", seed, "integer");
    v("physics_rate", physics_rate_hz, "Hz");
    v("laser", laser, "URG-04LX model");
    v("laser_phase", laser_phase_s, "s per laser");
    v("odometry", odometry, "odometry error model");
    v("dynamics", dynamics, "base dynamics");
    v("collision_heights", collision_heights_m, "m");
    v("grid_cell", grid_cell_m, "m");
    v("cull_back_faces", cull_back_faces, "bool");
    v("lasers", lasers, "bool");
  }
};

// World geometry in the form the simulator consumes (the adapter from a
// worlds::World is SimModel::FromWorld; tests build it by hand).
struct SimGeometry {
  // Slice of the solids at a height (m) -> segments in W. Called once per
  // laser height and per collision height.
  std::function<std::vector<worlds::Segment2>(double z_m)> slice;
  worlds::TriangleMesh mesh;          // for 3D ray casts (tilted base); may be empty
  std::vector<double> reflectivity;   // per material index, [0, 1]; missing = 1
};

struct LaserModel {
  int sensor = 0;          // index in RobotDescription::sensors
  std::string id;
  Pose2 X_BL;              // mounting pose
  double height_m = 0;     // m above the floor
  int grid = 0;            // index into SimModel::grids (slice at this height)
  int64_t period_steps = 10;
  int64_t phase_steps = 0;
};

class SimModel {
 public:
  static Result<std::shared_ptr<const SimModel>> Create(const SimGeometry& geometry,
                                                        const RobotDescription& description,
                                                        const SimOptions& options);
  // The adapter from the worlds layer: slices with worlds::SliceAtHeight,
  // triangles with worlds::BuildWorldMesh, reflectivity from the materials.
  static Result<std::shared_ptr<const SimModel>> FromWorld(const worlds::World& world,
                                                           const RobotDescription& description,
                                                           const SimOptions& options);

  const RobotDescription& description() const { return description_; }
  const SimOptions& options() const { return options_; }
  double dt() const { return 1.0 / options_.physics_rate_hz; }  // s
  Duration step() const { return step_; }
  int64_t odometry_period_steps() const { return odometry_period_steps_; }
  const std::vector<LaserModel>& lasers() const { return lasers_; }
  const SegmentGrid& grid(int i) const { return grids_[i]; }
  const std::vector<worlds::Segment2>& collision() const { return collision_; }
  const RayWorld3d& ray_world() const { return ray_world_; }
  const FanTable& fan() const { return fan_; }
  // Physics steps from a sweeping scan's first beam to its delivery (0 without laser.sweep).
  int64_t sweep_steps() const { return sweep_steps_; }
  double Reflectivity(int32_t material) const {
    return material >= 0 && material < static_cast<int32_t>(reflectivity_.size())
               ? reflectivity_[material] : 1.0;
  }
  int32_t TriangleMaterial(int32_t triangle) const {
    return triangle >= 0 && triangle < static_cast<int32_t>(triangle_material_.size())
               ? triangle_material_[triangle] : 0;
  }

 private:
  SimModel() = default;
  RobotDescription description_;
  SimOptions options_;
  Duration step_;
  int64_t odometry_period_steps_ = 10;
  std::vector<LaserModel> lasers_;
  std::vector<SegmentGrid> grids_;
  std::vector<worlds::Segment2> collision_;
  RayWorld3d ray_world_;
  std::vector<int32_t> triangle_material_;
  std::vector<double> reflectivity_;
  FanTable fan_;
  int64_t sweep_steps_ = 0;
};

// Everything that changes during a run. Copy it to snapshot a run, compare or
// Hash() it to check determinism, SetState() it to restore or kidnap.
struct SimState {
  int64_t step = 0;               // physics steps since start; time = step * dt
  bool delivered = false;         // measurements stamped at `step` already sent
  BaseState base;                 // ground truth (W) and controller
  double roll_rad = 0;            // rad, base tilt about its x axis (0 = level)
  double pitch_rad = 0;           // rad, base tilt about its y axis (0 = level)
  OdometryState odometry;         // what the odometry has integrated
  Rng odometry_rng;               // noise stream of the odometry
  std::vector<Rng> laser_rng;     // one noise stream per laser
  int64_t scans = 0, odometry_messages = 0;  // counts delivered
  std::vector<Pose2> recent_X_WB; // ground truth at the last sweep_steps + 1 steps, newest last
                                  // (laser.sweep only; one entry after construction or a kidnap)

  uint64_t Hash() const;
  bool operator==(const SimState&) const = default;
};

class SimulatedRobot : public Robot {
 public:
  // A robot at X_WB (ground truth) at time 0; odometry starts at identity.
  // Its noise streams derive from `seed` (default: the model's options.seed),
  // so one model serves many seeded runs.
  SimulatedRobot(std::shared_ptr<const SimModel> model, const Pose2& X_WB,
                 std::optional<uint64_t> seed = std::nullopt);
  ~SimulatedRobot() override;

  const RobotDescription& description() const override { return model_->description(); }
  Base& base() override { return base_; }
  Time Now() const override;
  Status SpinUntil(Time until, SensorSink& sink) override;
  bool Finished() const override { return false; }

  // One physics step (no measurements are delivered).
  void Step();
  // Ground truth, for tests and the app; never reaches the SensorSink.
  const Pose2& ground_truth() const { return state_.base.X_WB; }
  const SimState& state() const { return state_; }
  void SetState(const SimState& state);
  // Sets the base tilt (rad); lasers then cast 3D rays in the Bullet world.
  void SetTilt(double roll_rad, double pitch_rad);
  const SimModel& model() const { return *model_; }

  // Simulates laser `index` (SimModel::lasers()) from the current state; with
  // laser.sweep, the scan whose first beam was taken sweep_steps() ago and
  // whose last is taken now (beams before the oldest pose kept are cast from it).
  LaserScan SimulateScan(int index);
  // The exact geometry of every beam of laser `index` (no noise), 2D path
  // when the base is level and use_3d is false, else Bullet. With
  // `beam_X_WB` (one base pose per beam), beam k is cast from beam_X_WB[k];
  // else every beam from the current pose.
  void CastLaser(int index, bool use_3d, std::vector<BeamTruth>* out,
                 const std::vector<Pose2>* beam_X_WB = nullptr);

 private:
  class SimBase : public Base {
   public:
    explicit SimBase(SimulatedRobot* robot) : robot_(robot) {}
    Status Send(const VelocityCommand& command) override;
    Status Stop() override;

   private:
    SimulatedRobot* robot_;
  };
  void Deliver(SensorSink& sink);

  std::shared_ptr<const SimModel> model_;
  SimState state_;
  std::unique_ptr<BaseDynamics> dynamics_;
  SimBase base_{this};
  SegmentGrid::Scratch scratch_;
  std::vector<RayHit> hits_;
  std::vector<BeamTruth> truth_;
  std::vector<Pose2> beam_X_WB_;
};

// The seeds for the noise streams of `options.seed`.
inline constexpr uint64_t kOdometryStream = 1;
inline constexpr uint64_t kLaserStreamBase = 100;  // laser i uses kLaserStreamBase + i

}  // namespace omnimerge::sim
