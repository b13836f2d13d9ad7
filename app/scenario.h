// Scenario files (docs/scenarios.md): a world, the earlier runs that build the
// maps to preload, the run under test, and the outcomes expected of it.
//
// How the robot moves: a route of waypoints in the world frame, driven by the
// scenario harness (app/scenario_runner.h) with a pure-pursuit follower that
// stops and turns away when the front laser sees an obstacle closer than
// `stop_distance_m`. The harness stands in for the Voronoi loop exploration
// of seed 000 (not built yet): it reads ground truth the way a person with a
// joystick would, and hands nav/ only what a real robot delivers (scans,
// images, odometry).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "robot/options.h"
#include "robot/pose2.h"
#include "robot/status.h"

namespace omnimerge::app {

inline constexpr int kScenarioFormatVersion = 1;
inline constexpr double kMaxRunDurationSeconds = 1e6;  // s of simulated time a run may ask for (11.6 days)

// Where a run starts: exactly one of pose, start (a named start pose of the
// world) or region (a pose drawn uniformly in that region's free space from
// the scenario seed).
struct ScenarioStart {
  std::vector<double> pose;  // [x m, y m, theta rad] in W
  std::string start;         // a world start-pose name
  std::string region;        // a world region name

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("pose", pose, "[x m, y m, theta rad] in W");
    v("start", start, "world start-pose name");
    v("region", region, "world region name");
  }
};

struct ScenarioRun {
  std::string name;                 // unique in the scenario; maps are saved as <name>.ommap
  ScenarioStart start;
  std::vector<Point2> route;        // m, waypoints in W, driven in order
  bool tour = false;                // no route: drive the planned tour through every reachable
                                    // region from the start (worlds/route_planner.h), for any world
  bool loop_route = false;          // after the last waypoint, drive back to the first
  bool from_nearest = false;        // begin at the waypoint nearest the start (random starts)
  double speed_mps = 0.4;           // m/s cruise speed
  double duration_s = 600;          // s of simulated time at most, (0, kMaxRunDurationSeconds]
  std::vector<std::string> preload; // names of earlier runs (or .ommap paths) loaded at start

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("name", name, "name");
    v("start", start, "where the run starts");
    v("route", route, "[[x, y], ...] m in W");
    v("tour", tour, "bool: plan the route through every reachable region");
    v("loop_route", loop_route, "bool");
    v("from_nearest", from_nearest, "bool");
    v("speed", speed_mps, "m/s");
    v("duration", duration_s, "s");
    v("preload", preload, "list of run names or .ommap paths");
  }
};

// Outcomes the run under test must show; -1 = not checked.
struct ScenarioExpect {
  int merges = -1;
  int false_merges = -1;
  int max_false_loop_closures = -1;
  int min_loop_closures = -1;

  Status Validate() const { return Status::Ok(); }
  template <typename V>
  void Fields(V& v) {
    v("merges", merges, "count");
    v("false_merges", false_merges, "count");
    v("max_false_loop_closures", max_false_loop_closures, "count");
    v("min_loop_closures", min_loop_closures, "count");
  }
};

struct Scenario {
  int version = kScenarioFormatVersion;
  std::string name;
  std::string description;
  std::string world = "floor";        // built-in name or world file
  uint64_t seed = 1;                  // every random source derives from it
  std::vector<ScenarioRun> prepare;   // earlier runs, in order, each saving its map
  ScenarioRun run;                    // the run under test
  ScenarioExpect expect;

  Status Validate() const;  // version, unique names, preload names resolve
  template <typename V>
  void Fields(V& v) {
    v("version", version, "format version");
    v("name", name, "name");
    v("description", description, "text");
    v("world", world, "world name or file");
    v("seed", seed, "integer");
    v("prepare", prepare, "earlier runs that build maps");
    v("run", run, "the run under test");
    v("expect", expect, "expected outcomes");
  }
};

// Loads and checks a scenario file (file:line:col errors).
Result<Scenario> LoadScenario(const std::string& path);

}  // namespace omnimerge::app
