#include "worlds/world.h"

#include <cmath>
#include <set>

#include "worlds/internal/geom.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {

using internal::Dist;
using internal::Finite;

namespace {

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}
std::string Fmt(const Point2& p) { return "(" + Fmt(p.x) + ", " + Fmt(p.y) + ")"; }

Status CheckRgb(const std::vector<double>& c, const char* key) {
  if (c.size() != 3) return InvalidArgument(std::string(key) + ": expected [r, g, b]");
  for (double v : c) {
    if (!std::isfinite(v) || v < 0 || v > 1) {
      return InvalidArgument(std::string(key) + ": channels must be in [0, 1]");
    }
  }
  return Status::Ok();
}

Status CheckVec3(const std::vector<double>& c, const char* key) {
  if (c.size() != 3) return InvalidArgument(std::string(key) + ": expected [x, y, z]");
  for (double v : c) {
    if (!std::isfinite(v)) return InvalidArgument(std::string(key) + ": not a finite number");
  }
  return Status::Ok();
}

Color ToColor(const std::vector<double>& c) {
  if (c.size() != 3) return {};
  return {c[0], c[1], c[2]};
}

}  // namespace

Color Material::Rgb() const { return ToColor(color); }
Color Material::Rgb2() const { return ToColor(color2); }

Status Material::Validate() const {
  if (name.empty()) return InvalidArgument("material needs a name");
  OM_RETURN_IF_ERROR(CheckRgb(color, "color"));
  OM_RETURN_IF_ERROR(CheckRgb(color2, "color2"));
  static const std::set<std::string> kPatterns = {"plain", "checker", "stripes", "noise",
                                                  "wood", "bricks", "image"};
  if (!kPatterns.count(pattern)) {
    return InvalidArgument("material '" + name + "': unknown pattern '" + pattern +
                           "' (plain, checker, stripes, noise, wood, bricks, image)");
  }
  if (!(period_m > 0) || !std::isfinite(period_m)) {
    return InvalidArgument("material '" + name + "': period must be > 0 m");
  }
  if (pattern == "image" && image.empty()) {
    return InvalidArgument("material '" + name + "': pattern image needs an 'image' file");
  }
  if (!(reflectivity >= 0 && reflectivity <= 1)) {
    return InvalidArgument("material '" + name + "': reflectivity must be in [0, 1]");
  }
  return Status::Ok();
}

Status Wall::Validate() const {
  const std::string what = "wall" + (name.empty() ? std::string() : " '" + name + "'");
  const size_t need = closed ? 3 : 2;
  if (points.size() < need) {
    return InvalidArgument(what + " has " + std::to_string(points.size()) + " point" +
                           (points.size() == 1 ? "" : "s") + ", needs " + std::to_string(need));
  }
  for (const Point2& p : points) {
    if (!Finite(p)) return InvalidArgument(what + ": point is not finite");
  }
  if (!(thickness_m >= 0) || !(height_m >= 0)) {
    return InvalidArgument(what + ": thickness and height must be >= 0 (0 = world default)");
  }
  const size_t edges = closed ? points.size() : points.size() - 1;
  for (size_t i = 0; i < edges; ++i) {
    const Point2& a = points[i];
    const Point2& b = points[(i + 1) % points.size()];
    if (Dist(a, b) < 1e-3) {
      return InvalidArgument(what + " is degenerate: segment " + std::to_string(i) + " from " +
                             Fmt(a) + " to " + Fmt(b) + " has zero length");
    }
  }
  const internal::EdgePair hit = internal::FirstSelfIntersection(points, closed);
  if (hit.i >= 0) {
    return InvalidArgument(what + " is self-intersecting: segments " + std::to_string(hit.i) +
                           " and " + std::to_string(hit.j) + " cross or overlap");
  }
  return Status::Ok();
}

Status Door::Validate() const {
  if (!Finite(center)) return InvalidArgument("door centre is not finite");
  if (!(width_m > 0.05)) return InvalidArgument("door width must be > 0.05 m");
  if (!(height_m > 0)) return InvalidArgument("door height must be > 0 m");
  return Status::Ok();
}

Status Furniture::Validate() const {
  const std::string what = "furniture" + (name.empty() ? std::string() : " '" + name + "'");
  if (!X_WF.IsFinite() || !std::isfinite(z_m)) return InvalidArgument(what + ": pose is not finite");
  if (shape != "box" && shape != "cylinder" && shape != "table" && shape != "mesh") {
    return InvalidArgument(what + ": unknown shape '" + shape + "' (box, cylinder, table, mesh)");
  }
  if (shape == "mesh") {
    if (mesh.empty()) return InvalidArgument(what + ": shape mesh needs a 'mesh' file");
    if (!(scale > 0) || !std::isfinite(scale)) return InvalidArgument(what + ": scale must be > 0");
    return Status::Ok();
  }
  if (size_m.size() != 3) return InvalidArgument(what + ": size must be [x, y, z]");
  for (double s : size_m) {
    if (!(s > 0) || !std::isfinite(s)) return InvalidArgument(what + ": size must be > 0 m");
  }
  if (shape == "cylinder" && (!(radius_m > 0) || !std::isfinite(radius_m))) {
    return InvalidArgument(what + ": radius must be > 0 m");
  }
  if (shape == "table" && (size_m[0] < 0.15 || size_m[1] < 0.15 || size_m[2] < 0.1)) {
    return InvalidArgument(what + ": a table must be at least 0.15 x 0.15 x 0.1 m");
  }
  return Status::Ok();
}

Status Light::Validate() const {
  if (kind != "point" && kind != "directional" && kind != "ambient") {
    return InvalidArgument("light kind '" + kind + "' (point, directional, ambient)");
  }
  OM_RETURN_IF_ERROR(CheckVec3(position_m, "position"));
  OM_RETURN_IF_ERROR(CheckVec3(direction, "direction"));
  OM_RETURN_IF_ERROR(CheckRgb(color, "color"));
  if (kind == "directional" &&
      std::hypot(direction[0], direction[1], direction[2]) < 1e-9) {
    return InvalidArgument("directional light needs a non-zero direction");
  }
  if (!(intensity >= 0)) return InvalidArgument("light intensity must be >= 0");
  return Status::Ok();
}

Status Region::Validate() const {
  if (name.empty()) return InvalidArgument("region needs a name");
  if (polygon.size() < 3) return InvalidArgument("region '" + name + "' needs at least 3 points");
  for (const Point2& p : polygon) {
    if (!Finite(p)) return InvalidArgument("region '" + name + "': point is not finite");
  }
  if (std::abs(internal::SignedArea(polygon)) < 1e-6) {
    return InvalidArgument("region '" + name + "' has zero area");
  }
  if (internal::FirstSelfIntersection(polygon, true).i >= 0) {
    return InvalidArgument("region '" + name + "' is self-intersecting");
  }
  return Status::Ok();
}

Status NamedPose::Validate() const {
  if (name.empty()) return InvalidArgument("start pose needs a name");
  if (!X_WB.IsFinite()) return InvalidArgument("start pose '" + name + "' is not finite");
  return Status::Ok();
}

Status World::Validate() const {
  if (version != kWorldFormatVersion) {
    return InvalidArgument("world format version " + std::to_string(version) +
                           " is not supported (this build reads version " +
                           std::to_string(kWorldFormatVersion) + ")");
  }
  if (!(wall_height_m > 0) || !std::isfinite(wall_height_m)) {
    return InvalidArgument("wall_height must be > 0 m");
  }
  if (!(wall_thickness_m > 0) || !std::isfinite(wall_thickness_m)) {
    return InvalidArgument("wall_thickness must be > 0 m");
  }
  return Status::Ok();
}

int World::MaterialIndex(const std::string& n) const {
  const std::string& key = n.empty() ? std::string("default") : n;
  for (size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == key) return static_cast<int>(i);
  }
  return -1;
}

const NamedPose* World::FindStartPose(const std::string& n) const {
  for (const NamedPose& p : start_poses) {
    if (p.name == n) return &p;
  }
  return nullptr;
}

const Region* World::FindRegion(const std::string& n) const {
  for (const Region& r : regions) {
    if (r.name == n) return &r;
  }
  return nullptr;
}

const Region* World::RegionAt(const Point2& p) const {
  for (const Region& r : regions) {
    if (PointInPolygon(r.polygon, p)) return &r;
  }
  return nullptr;
}

void EnsureDefaultMaterial(World* world) {
  if (world->MaterialIndex("default") >= 0) return;
  Material m;
  m.name = "default";
  m.color = {0.75, 0.75, 0.72};
  world->materials.push_back(m);
}

void Bounds2::Add(const Point2& p) {
  if (!Finite(p)) return;
  if (empty) {
    min = max = p;
    empty = false;
    return;
  }
  min.x = std::min(min.x, p.x);
  min.y = std::min(min.y, p.y);
  max.x = std::max(max.x, p.x);
  max.y = std::max(max.y, p.y);
}

Bounds2 WorldBounds(const World& world) {
  Bounds2 b;
  for (const Wall& w : world.walls) {
    const double h = 0.5 * world.WallThickness(w);
    for (const Point2& p : w.points) {
      b.Add({p.x - h, p.y - h});
      b.Add({p.x + h, p.y + h});
    }
  }
  for (const Region& r : world.regions) {
    for (const Point2& p : r.polygon) b.Add(p);
  }
  for (const Furniture& f : world.furniture) {
    double r = 0.5;
    if (f.shape == "cylinder") r = f.radius_m;
    else if (f.size_m.size() == 3) r = 0.5 * std::hypot(f.size_m[0], f.size_m[1]);
    if (f.shape == "mesh" && f.mesh_data) {
      for (const auto& v : f.mesh_data->positions) r = std::max(r, std::hypot(double(v[0]), double(v[1])));
    }
    b.Add({f.X_WF.x - r, f.X_WF.y - r});
    b.Add({f.X_WF.x + r, f.X_WF.y + r});
  }
  for (const NamedPose& p : world.start_poses) b.Add({p.X_WB.x, p.X_WB.y});
  return b;
}

bool PointInPolygon(const std::vector<Point2>& poly, const Point2& p) {
  bool inside = false;
  const size_t n = poly.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2& a = poly[i];
    const Point2& b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) &&
        p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
      inside = !inside;
    }
  }
  return inside;
}

DoorPlacement PlaceDoor(const World& world, const Door& door) {
  DoorPlacement best;
  double best_d = 1e300;
  for (size_t wi = 0; wi < world.walls.size(); ++wi) {
    const Wall& w = world.walls[wi];
    if (!door.wall.empty() && w.name != door.wall) continue;
    const size_t n = w.points.size();
    if (n < 2) continue;
    const size_t edges = w.closed ? n : n - 1;
    const double tol = std::max(0.5 * world.WallThickness(w), 0.01);
    for (size_t s = 0; s < edges; ++s) {
      const Point2& a = w.points[s];
      const Point2& b = w.points[(s + 1) % n];
      double t = 0;
      const double d = internal::PointSegmentDistance(door.center, a, b, &t);
      const double len = Dist(a, b);
      const double along = t * len;
      if (d > tol || d >= best_d) continue;
      // The opening stays a wall thickness clear of the segment's ends (mitred joints).
      const double clear = world.WallThickness(w);
      if (along - 0.5 * door.width_m < clear - 1e-9 || along + 0.5 * door.width_m > len - clear + 1e-9) {
        continue;
      }
      best = {true, static_cast<int>(wi), static_cast<int>(s), along};
      best_d = d;
    }
  }
  return best;
}

namespace {

std::string Indexed(const char* list, size_t i) {
  return std::string(list) + "[" + std::to_string(i) + "]";
}

template <typename T>
void CheckEach(const std::vector<T>& items, const char* list, std::vector<WorldIssue>* out) {
  for (size_t i = 0; i < items.size(); ++i) {
    const Status s = items[i].Validate();
    if (!s.ok()) out->push_back({Indexed(list, i), s.message()});
  }
}

template <typename T>
void CheckUnique(const std::vector<T>& items, const char* list, const char* what,
                 std::vector<WorldIssue>* out) {
  std::set<std::string> seen;
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].name.empty()) continue;
    if (!seen.insert(items[i].name).second) {
      out->push_back({Indexed(list, i) + ".name",
                      std::string("duplicate ") + what + " name '" + items[i].name + "'"});
    }
  }
}

void CheckMaterialRef(const World& w, const std::string& name, const std::string& path,
                      std::vector<WorldIssue>* out) {
  if (w.MaterialIndex(name) < 0) {
    out->push_back({path, "unknown material '" + (name.empty() ? std::string("default") : name) + "'"});
  }
}

void CheckDoors(const World& world, std::vector<WorldIssue>* out) {
  std::vector<DoorPlacement> placed;
  for (size_t i = 0; i < world.doors.size(); ++i) {
    const Door& d = world.doors[i];
    const std::string what = "door" + (d.name.empty() ? std::string() : " '" + d.name + "'");
    const DoorPlacement p = PlaceDoor(world, d);
    placed.push_back(p);
    if (!p.found) {
      double nearest = 1e300;
      for (const Wall& w : world.walls) {
        for (size_t s = 0; s + 1 < w.points.size() + (w.closed ? 1 : 0); ++s) {
          nearest = std::min(nearest, internal::PointSegmentDistance(
                                          d.center, w.points[s], w.points[(s + 1) % w.points.size()]));
        }
      }
      std::string msg = what + " at " + Fmt(d.center) + " (width " + Fmt(d.width_m) +
                        " m) is not on a wall";
      if (!d.wall.empty()) msg += " named '" + d.wall + "'";
      if (nearest < 1e299) msg += " (nearest wall centre line " + Fmt(nearest) + " m away)";
      msg += "; the whole opening must lie on one straight wall segment, a wall thickness clear of its ends";
      out->push_back({Indexed("doors", i) + ".center", msg});
      continue;
    }
    const Wall& wall = world.walls[p.wall];
    if (d.height_m > world.WallHeight(wall) + 1e-9) {
      out->push_back({Indexed("doors", i) + ".height", what + " is higher than its wall"});
    }
    for (size_t j = 0; j < i; ++j) {
      const DoorPlacement& q = placed[j];
      if (!q.found || q.wall != p.wall || q.segment != p.segment) continue;
      const double gap = std::abs(q.along_m - p.along_m);
      if (gap < 0.5 * (d.width_m + world.doors[j].width_m)) {
        out->push_back({Indexed("doors", i) + ".center",
                        what + " overlaps door " + std::to_string(j) + " on the same wall"});
      }
    }
  }
}

void CheckFinite(const World& world, std::vector<WorldIssue>* out) {
  auto finite = [](double v) { return std::isfinite(v); };
  for (size_t i = 0; i < world.lights.size(); ++i) {
    for (double v : world.lights[i].position_m) {
      if (!finite(v)) out->push_back({Indexed("lights", i), "light position is not finite"});
    }
  }
  if (!finite(world.wall_height_m) || !finite(world.wall_thickness_m)) {
    out->push_back({"", "wall_height / wall_thickness not finite"});
  }
}

}  // namespace

std::vector<WorldIssue> CheckWorld(const World& world) {
  std::vector<WorldIssue> out;
  {
    const Status s = world.Validate();
    if (!s.ok()) out.push_back({"", s.message()});
  }
  CheckFinite(world, &out);
  CheckEach(world.materials, "materials", &out);
  CheckEach(world.walls, "walls", &out);
  CheckEach(world.doors, "doors", &out);
  CheckEach(world.furniture, "furniture", &out);
  CheckEach(world.lights, "lights", &out);
  CheckEach(world.regions, "regions", &out);
  CheckEach(world.start_poses, "start_poses", &out);
  if (!out.empty()) return out;  // later checks assume well-formed elements

  CheckUnique(world.materials, "materials", "material", &out);
  CheckUnique(world.walls, "walls", "wall", &out);
  CheckUnique(world.regions, "regions", "region", &out);
  CheckUnique(world.start_poses, "start_poses", "start pose", &out);
  CheckMaterialRef(world, world.floor_material, "floor_material", &out);
  if (!world.ceiling_material.empty()) {
    CheckMaterialRef(world, world.ceiling_material, "ceiling_material", &out);
  }
  for (size_t i = 0; i < world.walls.size(); ++i) {
    CheckMaterialRef(world, world.walls[i].material, Indexed("walls", i) + ".material", &out);
  }
  for (size_t i = 0; i < world.doors.size(); ++i) {
    CheckMaterialRef(world, world.doors[i].material, Indexed("doors", i) + ".material", &out);
  }
  for (size_t i = 0; i < world.furniture.size(); ++i) {
    const Furniture& f = world.furniture[i];
    CheckMaterialRef(world, f.material, Indexed("furniture", i) + ".material", &out);
    if (f.shape == "mesh" && (!f.mesh_data || f.mesh_data->triangles.empty())) {
      out.push_back({Indexed("furniture", i) + ".mesh",
                     "mesh '" + f.mesh + "' is not loaded or has no triangles"});
    }
  }
  for (size_t i = 0; i < world.regions.size(); ++i) {
    if (!world.regions[i].floor_material.empty()) {
      CheckMaterialRef(world, world.regions[i].floor_material,
                       Indexed("regions", i) + ".floor_material", &out);
    }
  }
  CheckDoors(world, &out);

  // Start poses must stand in free space.
  const std::vector<Prism> prisms = WorldPrisms(world);
  for (size_t i = 0; i < world.start_poses.size(); ++i) {
    const Point2 p{world.start_poses[i].X_WB.x, world.start_poses[i].X_WB.y};
    for (const Prism& pr : prisms) {
      if (pr.z0 < 0.3 && PointInPolygon(pr.footprint, p)) {
        out.push_back({Indexed("start_poses", i) + ".pose",
                       "start pose '" + world.start_poses[i].name + "' at " + Fmt(p) +
                           " is inside a solid"});
        break;
      }
    }
  }
  return out;
}

}  // namespace omnimerge::worlds
