#include "worlds/generator.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <random>

#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

class Rng {
 public:
  explicit Rng(uint64_t seed) : g_(seed) {}
  double U() { return static_cast<double>(g_() >> 11) * 0x1.0p-53; }          // [0, 1)
  double U(double a, double b) { return a + (b - a) * U(); }
  int I(int n) { return static_cast<int>(g_() % static_cast<uint64_t>(n)); }  // [0, n)
  bool B(double p) { return U() < p; }
  uint64_t Bits() { return g_(); }

 private:
  std::mt19937_64 g_;
};

double R2(double v) { return std::round(v * 100.0) / 100.0; }  // to 1 cm
std::vector<double> Rgb(Rng& r, double lo, double hi) {
  return {R2(r.U(lo, hi)), R2(r.U(lo, hi)), R2(r.U(lo, hi))};
}

struct Room {
  std::string name;
  double x0, x1;       // m, along the corridor
  double y_door;       // m, centre line of the corridor wall
  double y_back;       // m, centre line of the back wall
  bool north;
  bool closed;
  Point2 door;         // corridor door centre
  std::vector<Point2> doors;  // every door of the room (for keep-out zones)
};

Material MakeMaterial(Rng& r, const std::string& name, const std::vector<std::string>& patterns,
                      double lo, double hi) {
  Material m;
  m.name = name;
  m.pattern = patterns[r.I(static_cast<int>(patterns.size()))];
  m.color = Rgb(r, lo, hi);
  m.color2 = Rgb(r, lo * 0.6, hi * 0.8);
  m.period_m = R2(r.U(0.5, 2.0));
  m.seed = r.Bits() >> 40;
  return m;
}

struct Box2 {
  double x0, y0, x1, y1;
  bool Overlaps(const Box2& o, double gap) const {
    return x0 - gap < o.x1 && o.x0 - gap < x1 && y0 - gap < o.y1 && o.y0 - gap < y1;
  }
};

// Furniture for one room; footprints kept apart, clear of door approaches.
void Furnish(Rng& r, const GeneratorOptions& o, const Room& room, const std::vector<std::string>& mats,
             World* w) {
  const double t = 0.5 * o.wall_thickness_m;
  const double ylo = std::min(room.y_door, room.y_back) + t, yhi = std::max(room.y_door, room.y_back) - t;
  const double xlo = room.x0 + t, xhi = room.x1 - t;
  const double back_face = room.north ? yhi : ylo;
  const int count = 1 + r.I(std::max(1, o.furniture_per_room));
  std::vector<Box2> placed;
  for (int k = 0, tries = 0; k < count && tries < 40; ++tries) {
    Furniture f;
    f.material = mats[r.I(static_cast<int>(mats.size()))];
    const int kind = r.I(4);
    double sx, sy;
    Point2 c;
    if (kind == 0) {  // cabinet / shelf against the back wall
      sx = R2(r.U(0.8, 2.0));
      sy = R2(r.U(0.4, 0.6));
      c = {R2(r.U(xlo + 0.5 * sx + 0.05, xhi - 0.5 * sx - 0.05)),
           R2(room.north ? back_face - 0.5 * sy - 0.02 : back_face + 0.5 * sy + 0.02)};
      f.shape = "box";
      f.size_m = {sx, sy, R2(r.U(0.8, 2.0))};
    } else if (kind == 1) {  // cabinet against a side wall
      sx = R2(r.U(0.4, 0.6));
      sy = R2(r.U(0.8, 1.8));
      const bool west = r.B(0.5);
      c = {R2(west ? xlo + 0.5 * sx + 0.02 : xhi - 0.5 * sx - 0.02),
           R2(r.U(ylo + 0.5 * sy + 0.05, yhi - 0.5 * sy - 0.05))};
      f.shape = "box";
      f.size_m = {sx, sy, R2(r.U(0.8, 2.0))};
    } else if (kind == 2) {  // table in the middle
      sx = R2(r.U(1.2, 2.4));
      sy = R2(r.U(0.6, 1.0));
      c = {R2(r.U(xlo + 0.5 * sx + 0.8, xhi - 0.5 * sx - 0.8)),
           R2(r.U(ylo + 0.5 * sy + 0.8, yhi - 0.5 * sy - 0.8))};
      f.shape = "table";
      f.size_m = {sx, sy, R2(r.U(0.72, 0.9))};
    } else {  // column or bin
      const double rad = R2(r.U(0.15, 0.4));
      sx = sy = 2 * rad;
      c = {R2(r.U(xlo + rad + 0.7, xhi - rad - 0.7)), R2(r.U(ylo + rad + 0.7, yhi - rad - 0.7))};
      f.shape = "cylinder";
      f.radius_m = rad;
      f.size_m = {sx, sy, R2(r.U(0.5, o.wall_height_m))};
    }
    if (!(std::isfinite(c.x) && std::isfinite(c.y))) continue;
    if (c.x - 0.5 * sx < xlo || c.x + 0.5 * sx > xhi || c.y - 0.5 * sy < ylo || c.y + 0.5 * sy > yhi) continue;
    const Box2 b{c.x - 0.5 * sx, c.y - 0.5 * sy, c.x + 0.5 * sx, c.y + 0.5 * sy};
    bool ok = true;
    for (const Box2& p : placed) ok = ok && !b.Overlaps(p, 2 * o.robot_radius_m + 0.1);
    for (const Point2& d : room.doors) {
      const Box2 keep{d.x - 0.5 * o.door_width_m - 1.0, d.y - 1.2, d.x + 0.5 * o.door_width_m + 1.0, d.y + 1.2};
      ok = ok && !b.Overlaps(keep, 0);
    }
    if (!ok) continue;
    placed.push_back(b);
    f.name = room.name + " " + f.shape + " " + std::to_string(k + 1);
    f.X_WF = {c.x, c.y, 0};
    w->furniture.push_back(f);
    ++k;
  }
}

bool FreeAt(const World& w, const Point2& p, double radius) {
  for (const Segment2& s : SliceAtHeight(w, 0.3)) {
    const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
    const double len2 = ex * ex + ey * ey;
    double u = len2 > 0 ? ((p.x - s.a.x) * ex + (p.y - s.a.y) * ey) / len2 : 0;
    u = std::clamp(u, 0.0, 1.0);
    if (std::hypot(p.x - s.a.x - u * ex, p.y - s.a.y - u * ey) < radius) return false;
  }
  for (const Prism& pr : WorldPrisms(w)) {
    if (pr.z0 < 0.3 && PointInPolygon(pr.footprint, p)) return false;
  }
  return true;
}

World DrawFloor(const GeneratorOptions& o, Rng& r, uint64_t seed) {
  World w;
  w.name = "generated-" + std::to_string(seed);
  w.description = "Procedural office/lab floor, seed " + std::to_string(seed);
  w.wall_height_m = o.wall_height_m;
  w.wall_thickness_m = o.wall_thickness_m;
  EnsureDefaultMaterial(&w);
  w.floor_material = "corridor_floor";
  w.ceiling_material = "ceiling";
  Material plaster;
  plaster.name = "plaster";
  plaster.color = Rgb(r, 0.8, 0.95);
  Material ceiling;
  ceiling.name = "ceiling";
  ceiling.color = {0.95, 0.95, 0.95};
  w.materials.push_back(plaster);
  w.materials.push_back(ceiling);
  w.materials.push_back(MakeMaterial(r, "corridor_floor", {"noise", "checker", "plain"}, 0.4, 0.7));
  w.materials.push_back(MakeMaterial(r, "door", {"wood", "plain"}, 0.3, 0.7));
  std::vector<std::string> furniture_mats;
  for (int i = 0; i < 5; ++i) {
    Material m = MakeMaterial(r, "furniture_" + std::to_string(i), {"plain", "wood", "noise"}, 0.2, 0.9);
    if (i == 4) m.reflectivity = 0.3;  // a dark, weakly reflecting finish
    furniture_mats.push_back(m.name);
    w.materials.push_back(m);
  }

  // Room widths from a few distinct values, so alike rooms occur.
  const int distinct = std::max(2, o.rooms / 2);
  std::vector<double> widths;
  for (int i = 0; i < distinct; ++i) widths.push_back(R2(r.U(o.room_width_min_m, o.room_width_max_m)));
  const double cw = o.corridor_width_m;
  const double depth_n = R2(r.U(o.room_depth_min_m, o.room_depth_max_m));
  const double depth_s = R2(r.U(o.room_depth_min_m, o.room_depth_max_m));
  const int n_north = (o.rooms + 1) / 2, n_south = o.rooms / 2;
  std::vector<double> xn = {0}, xs = {0};
  for (int i = 0; i < n_north; ++i) xn.push_back(R2(xn.back() + widths[r.I(distinct)]));
  for (int i = 0; i < n_south; ++i) xs.push_back(R2(xs.back() + widths[r.I(distinct)]));
  const double L = std::max(xn.back(), n_south > 0 ? xs.back() : 0.0);
  xn.back() = L;
  if (n_south > 0) xs.back() = L;

  std::vector<Room> rooms;
  for (int side = 0; side < 2; ++side) {
    const bool north = side == 0;
    const std::vector<double>& xb = north ? xn : xs;
    for (size_t k = 0; k + 1 < xb.size(); ++k) {
      Room room;
      room.name = std::string(north ? "room N" : "room S") + std::to_string(k + 1);
      room.x0 = xb[k];
      room.x1 = xb[k + 1];
      room.north = north;
      room.y_door = north ? cw : 0;
      room.y_back = north ? cw + depth_n : -depth_s;
      room.closed = r.B(o.closed_door_probability);
      const double m = o.wall_thickness_m + 0.3 + 0.5 * o.door_width_m;
      room.door = {R2(r.U(room.x0 + m, room.x1 - m)), room.y_door};
      room.doors.push_back(room.door);
      rooms.push_back(room);
    }
  }
  if (std::all_of(rooms.begin(), rooms.end(), [](const Room& rm) { return rm.closed; })) {
    rooms.front().closed = false;
  }

  // Walls and doors.
  auto add_wall = [&](const std::string& name, std::vector<Point2> pts, const std::string& mat) {
    Wall wall;
    wall.name = name;
    wall.points = std::move(pts);
    wall.material = mat;
    w.walls.push_back(wall);
  };
  for (size_t i = 0; i < rooms.size(); ++i) {
    Room& room = rooms[i];
    const Material wall_mat =
        MakeMaterial(r, room.name + " wall", {"plain", "noise", "stripes", "bricks", "checker", "wood"}, 0.45, 0.95);
    const Material floor_mat =
        MakeMaterial(r, room.name + " floor", {"plain", "noise", "checker", "wood"}, 0.3, 0.8);
    w.materials.push_back(wall_mat);
    w.materials.push_back(floor_mat);
    const bool last = (i + 1 == rooms.size()) || rooms[i + 1].north != room.north;
    std::vector<Point2> outline = {{room.x0, room.y_door}, {room.x0, room.y_back}, {room.x1, room.y_back}};
    if (last) outline.push_back({room.x1, room.y_door});
    add_wall(room.name + " outline", outline, wall_mat.name);
    add_wall(room.name + " corridor wall", {{room.x0, room.y_door}, {room.x1, room.y_door}}, wall_mat.name);
    Door d;
    d.name = room.name;
    d.wall = room.name + " corridor wall";
    d.center = room.door;
    d.width_m = o.door_width_m;
    d.open = !room.closed;
    d.material = "door";
    w.doors.push_back(d);
    // A door to the previous room on the same side, on this room's west wall.
    if (i > 0 && rooms[i - 1].north == room.north && !room.closed && !rooms[i - 1].closed &&
        r.B(o.partition_door_probability)) {
      const double lo = std::min(room.y_door, room.y_back) + 0.7 + 0.5 * o.door_width_m;
      const double hi = std::max(room.y_door, room.y_back) - 0.7 - 0.5 * o.door_width_m;
      if (hi > lo) {
        Door p;
        p.name = rooms[i - 1].name + " - " + room.name;
        p.wall = room.name + " outline";
        p.center = {room.x0, R2(r.U(lo, hi))};
        p.width_m = o.door_width_m;
        p.material = "door";
        w.doors.push_back(p);
        room.doors.push_back(p.center);
        rooms[i - 1].doors.push_back(p.center);
      }
    }
    Region reg;
    reg.name = room.name;
    reg.polygon = {{room.x0, room.y_door}, {room.x1, room.y_door}, {room.x1, room.y_back}, {room.x0, room.y_back}};
    reg.floor_material = floor_mat.name;
    w.regions.push_back(reg);
    Light light;
    light.name = room.name;
    light.position_m = {R2(0.5 * (room.x0 + room.x1)), R2(0.5 * (room.y_door + room.y_back)), o.wall_height_m - 0.1};
    w.lights.push_back(light);
  }
  if (n_south == 0) add_wall("corridor south", {{0, 0}, {L, 0}}, "plaster");
  add_wall("corridor west end", {{0, cw}, {0, 0}}, "plaster");
  add_wall("corridor east end", {{L, cw}, {L, 0}}, "plaster");
  Region corridor;
  corridor.name = "corridor";
  corridor.polygon = {{0, 0}, {L, 0}, {L, cw}, {0, cw}};
  w.regions.push_back(corridor);
  for (double x = 3; x < L; x += 6) {
    Light light;
    light.name = "corridor " + std::to_string(static_cast<int>(x));
    light.position_m = {x, R2(0.5 * cw), o.wall_height_m - 0.1};
    light.intensity = 0.7;
    w.lights.push_back(light);
  }

  for (const Room& room : rooms) Furnish(r, o, room, furniture_mats, &w);

  // Start poses: the corridor's west end, and a free spot in each room.
  NamedPose start;
  start.name = "corridor";
  start.X_WB = {R2(0.5 + o.robot_radius_m), R2(0.5 * cw), 0};
  w.start_poses.push_back(start);
  for (const Room& room : rooms) {
    const double m = 0.5 * o.wall_thickness_m + o.robot_radius_m + 0.05;
    const double ylo = std::min(room.y_door, room.y_back) + m, yhi = std::max(room.y_door, room.y_back) - m;
    for (int tries = 0; tries < 60; ++tries) {
      const Point2 p{R2(r.U(room.x0 + m, room.x1 - m)), R2(r.U(ylo, yhi))};
      if (!FreeAt(w, p, o.robot_radius_m + 0.05)) continue;
      NamedPose np;
      np.name = room.name;
      np.X_WB = {p.x, p.y, R2(r.U(-M_PI, M_PI))};
      w.start_poses.push_back(np);
      break;
    }
  }
  return w;
}

bool Reachable(const World& w, const GeneratorOptions& o) {
  const NamedPose* start = w.FindStartPose("corridor");
  if (!start) return false;
  const std::vector<std::string> reached =
      ReachableRegions(w, {start->X_WB.x, start->X_WB.y}, o.robot_radius_m);
  for (const Door& d : w.doors) {
    if (d.wall.find("corridor wall") == std::string::npos) continue;  // corridor doors name the room
    const bool got = std::find(reached.begin(), reached.end(), d.name) != reached.end();
    if (got != d.open) return false;  // open rooms reachable, closed ones sealed
  }
  // Every room with an open door must also hold its start pose.
  for (const NamedPose& p : w.start_poses) {
    if (p.name == "corridor") continue;
    if (std::find(reached.begin(), reached.end(), p.name) == reached.end()) {
      bool closed = false;
      for (const Door& d : w.doors) closed = closed || (d.name == p.name && !d.open);
      if (!closed) return false;
    }
  }
  return true;
}

}  // namespace

Status GeneratorOptions::Validate() const {
  if (rooms < 1 || rooms > 200) return InvalidArgument("rooms must be in [1, 200]");
  if (!(corridor_width_m >= 2 * robot_radius_m + 0.2)) {
    return InvalidArgument("corridor_width must leave room for the robot (>= 2 robot_radius + 0.2 m)");
  }
  if (!(door_width_m >= 2 * robot_radius_m + 0.1)) {
    return InvalidArgument("door_width must be >= 2 robot_radius + 0.1 m");
  }
  if (!(room_width_min_m >= door_width_m + 2 * wall_thickness_m + 1.0) || !(room_width_max_m >= room_width_min_m)) {
    return InvalidArgument("room_width_min must be >= door_width + 2 wall_thickness + 1 m, and <= room_width_max");
  }
  if (!(room_depth_min_m >= 2.5) || !(room_depth_max_m >= room_depth_min_m)) {
    return InvalidArgument("room_depth_min must be >= 2.5 m and <= room_depth_max");
  }
  if (!(closed_door_probability >= 0 && closed_door_probability <= 1) ||
      !(partition_door_probability >= 0 && partition_door_probability <= 1)) {
    return InvalidArgument("probabilities must be in [0, 1]");
  }
  if (furniture_per_room < 0 || furniture_per_room > 50) return InvalidArgument("furniture_per_room in [0, 50]");
  if (!(wall_height_m > 0.5) || !(wall_thickness_m > 0.01) || !(robot_radius_m > 0)) {
    return InvalidArgument("wall_height > 0.5 m, wall_thickness > 0.01 m, robot_radius > 0 m");
  }
  return Status::Ok();
}

Result<World> GenerateFloor(const GeneratorOptions& o, uint64_t seed) {
  OM_RETURN_IF_ERROR(o.Validate());
  Rng r(seed);
  std::string last;
  for (int attempt = 0; attempt < 20; ++attempt) {
    World w = DrawFloor(o, r, seed);
    const std::vector<WorldIssue> issues = CheckWorld(w);
    if (!issues.empty()) {
      last = issues.front().path + ": " + issues.front().message;
      continue;
    }
    if (!Reachable(w, o)) {
      last = "a room with an open door is not reachable";
      continue;
    }
    return w;
  }
  return Internal("generator: no valid floor for seed " + std::to_string(seed) +
                  " after 20 attempts (last: " + last + ")");
}

std::vector<std::string> ReachableRegions(const World& world, const Point2& start, double radius,
                                          double z_m, double cell) {
  const Bounds2 b = WorldBounds(world);
  std::vector<std::string> out;
  if (b.empty || !(cell > 0)) return out;
  const double x0 = b.min.x - 1, y0 = b.min.y - 1;
  const int nx = static_cast<int>(std::ceil((b.max.x - b.min.x + 2) / cell));
  const int ny = static_cast<int>(std::ceil((b.max.y - b.min.y + 2) / cell));
  if (static_cast<int64_t>(nx) * ny > 50'000'000) return out;
  std::vector<uint8_t> state(static_cast<size_t>(nx) * ny, 0);  // 1 blocked, 2 reached
  auto centre = [&](int i, int j) { return Point2{x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell}; };
  for (const Segment2& s : SliceAtHeight(world, z_m)) {
    const int i0 = std::max(0, static_cast<int>((std::min(s.a.x, s.b.x) - radius - x0) / cell) - 1);
    const int i1 = std::min(nx - 1, static_cast<int>((std::max(s.a.x, s.b.x) + radius - x0) / cell) + 1);
    const int j0 = std::max(0, static_cast<int>((std::min(s.a.y, s.b.y) - radius - y0) / cell) - 1);
    const int j1 = std::min(ny - 1, static_cast<int>((std::max(s.a.y, s.b.y) + radius - y0) / cell) + 1);
    const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y, len2 = ex * ex + ey * ey;
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Point2 p = centre(i, j);
        double u = len2 > 0 ? ((p.x - s.a.x) * ex + (p.y - s.a.y) * ey) / len2 : 0;
        u = std::clamp(u, 0.0, 1.0);
        if (std::hypot(p.x - s.a.x - u * ex, p.y - s.a.y - u * ey) <= radius) state[j * nx + i] = 1;
      }
    }
  }
  const int si = static_cast<int>((start.x - x0) / cell), sj = static_cast<int>((start.y - y0) / cell);
  if (si < 0 || sj < 0 || si >= nx || sj >= ny || state[sj * nx + si] != 0) return out;
  std::queue<std::pair<int, int>> q;
  q.push({si, sj});
  state[sj * nx + si] = 2;
  std::vector<bool> hit(world.regions.size(), false);
  while (!q.empty()) {
    const auto [i, j] = q.front();
    q.pop();
    const Point2 p = centre(i, j);
    for (size_t k = 0; k < world.regions.size(); ++k) {
      if (!hit[k] && PointInPolygon(world.regions[k].polygon, p)) hit[k] = true;
    }
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int d = 0; d < 4; ++d) {
      const int a = i + di[d], c = j + dj[d];
      if (a < 0 || c < 0 || a >= nx || c >= ny || state[c * nx + a] != 0) continue;
      state[c * nx + a] = 2;
      q.push({a, c});
    }
  }
  for (size_t k = 0; k < world.regions.size(); ++k) {
    if (hit[k]) out.push_back(world.regions[k].name);
  }
  return out;
}

}  // namespace omnimerge::worlds
