// Seeded procedural office/lab floors, so tests and benchmarks can draw as
// many distinct worlds as they need.
//
// Layout: a straight corridor along x; rooms on its north and south sides
// (each side one depth, room widths drawn per room, some widths repeated so
// that geometrically alike rooms occur and differ only in texture), one door
// per room into the corridor (closed with closed_door_probability: such a room
// is sealed, like the seeds' high-voltage lab), optional doors between
// neighbouring open rooms, furniture against the walls and in the middle
// (boxes, tables, cylinders) kept clear of door approaches, one region and
// one start pose per room plus the corridor, one light per room, and a
// procedurally textured material per room wall, floor and furniture piece.
//
// Same options and seed -> identical world (WorldHash); the only random
// source is a std::mt19937_64 seeded from `seed`, read as raw 64-bit words.
// Every generated world passes CheckWorld() and, for a robot of radius
// robot_radius_m, every room whose doors are open is reachable from the
// corridor (checked by ReachableRegions before returning; a layout that
// fails is redrawn from the same generator, deterministically).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "robot/status.h"
#include "worlds/world.h"

namespace omnimerge::worlds {

struct GeneratorOptions {
  int rooms = 6;                          // rooms in total (north + south)
  double corridor_width_m = 1.8;          // m
  double room_width_min_m = 3.5;          // m, along the corridor
  double room_width_max_m = 7.0;          // m
  double room_depth_min_m = 4.0;          // m, away from the corridor
  double room_depth_max_m = 7.0;          // m
  double door_width_m = 0.9;              // m
  double closed_door_probability = 0.15;  // [0, 1], per room
  double partition_door_probability = 0.3;  // [0, 1], per pair of neighbouring open rooms
  int furniture_per_room = 5;             // at most, per room
  double wall_height_m = 2.5;             // m
  double wall_thickness_m = 0.12;         // m
  double robot_radius_m = 0.3;            // m, clearance kept for reachability

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("rooms", rooms, "count");
    v("corridor_width", corridor_width_m, "m");
    v("room_width_min", room_width_min_m, "m");
    v("room_width_max", room_width_max_m, "m");
    v("room_depth_min", room_depth_min_m, "m");
    v("room_depth_max", room_depth_max_m, "m");
    v("door_width", door_width_m, "m");
    v("closed_door_probability", closed_door_probability, "[0, 1]");
    v("partition_door_probability", partition_door_probability, "[0, 1]");
    v("furniture_per_room", furniture_per_room, "count");
    v("wall_height", wall_height_m, "m");
    v("wall_thickness", wall_thickness_m, "m");
    v("robot_radius", robot_radius_m, "m");
  }
};

Result<World> GenerateFloor(const GeneratorOptions& options, uint64_t seed);

// Names of the regions a disc robot of radius robot_radius_m can reach from
// `start` (m, in W) through the world's slice at height z_m, by flood fill
// on a grid of cell_m cells (a region counts when any free reachable cell's
// centre lies inside it). Conservative by up to one cell.
std::vector<std::string> ReachableRegions(const World& world, const Point2& start,
                                          double robot_radius_m, double z_m = 0.3,
                                          double cell_m = 0.05);

}  // namespace omnimerge::worlds
