// Small hand-built geometries for tests and benchmarks that must not depend on
// the worlds layer's files: an axis-aligned box room (inner faces of four
// walls, floor), and extra axis-aligned box obstacles.
#pragma once

#include <vector>

#include "sim/sim_robot.h"

namespace omnimerge::sim {

struct Box2 {
  double x0, y0, x1, y1;  // m, in W, x0 < x1, y0 < y1
};

// A room whose free interior is `room` (walls of thickness 0.1 m outside it,
// height height_m), plus solid boxes (full height) inside. slice(z) returns
// every wall/box outline for 0 < z < height_m (solid on the left of each
// segment); mesh holds the same solids plus a floor.
SimGeometry BoxRoomGeometry(const Box2& room, double height_m = 2.5,
                            const std::vector<Box2>& boxes = {});

}  // namespace omnimerge::sim
