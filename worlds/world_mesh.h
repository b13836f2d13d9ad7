// Geometry derived from a World: 3D triangles for the renderer and the Bullet
// ray world, and exact 2D slices at a height for the 2D laser ray caster and
// Box2D static bodies.
//
// Both come from the same primitives, so they agree exactly: every wall piece,
// lintel, closed-door panel, box, table part and (tessellated) cylinder is a
// vertical prism (a 2D polygon footprint between z0 and z1), and imported
// meshes are triangles. SliceAtHeight(world, z) returns the footprint edges of
// every prism with z0 <= z < z1 plus the cut of every mesh triangle through z,
// i.e. the same segments as SliceMesh(BuildWorldMesh(world), z) up to float
// rounding and minus edges hidden inside one solid.
//
// Frame W, z up, metres. Floor at z = 0.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "robot/pose2.h"
#include "worlds/world.h"

namespace omnimerge::worlds {

struct MeshOptions {
  int cylinder_sides = 24;      // polygon sides of a tessellated cylinder
  bool floor = true;            // floor quad (z = 0) over the world bounds + margin
  bool ceiling = true;          // ceiling at the default wall height when the world names one
  double floor_margin_m = 1.0;  // m, floor extends this far beyond the bounds
  bool region_floors = true;    // region floor_material patches (1 mm above the floor)
};

// What a triangle belongs to (for the renderer, and for tests).
enum class SurfaceKind : uint8_t { kWall, kLintel, kDoorPanel, kFurniture, kFloor, kCeiling };

// Flat-shaded triangle soup with shared vertices only within one planar face.
struct TriangleMesh {
  std::vector<std::array<float, 3>> positions;   // m, in W (or the mesh's own frame)
  std::vector<std::array<float, 3>> normals;     // unit, per vertex, pointing out of the solid
  std::vector<std::array<float, 2>> uvs;         // texture coordinates in Material::period_m units
  std::vector<std::array<uint32_t, 3>> triangles;  // vertex indices, counter-clockwise seen from outside
  std::vector<int32_t> triangle_material;        // per triangle: index into World::materials
  std::vector<SurfaceKind> triangle_kind;        // per triangle
  std::vector<int32_t> triangle_source;          // per triangle: index of the wall/door/furniture

  size_t NumTriangles() const { return triangles.size(); }
  // Appends `other` (indices shifted).
  void Append(const TriangleMesh& other);
  // True when every array has the right length and every index is in range.
  bool IsConsistent() const;
};

// A 2D line segment of the slice, oriented so the solid lies on its left:
// the outward normal is (b - a) rotated by -90 degrees.
struct Segment2 {
  Point2 a, b;                  // m, in W
  int32_t material = 0;         // index into World::materials
};

// Distance (m) from p to the segment.
double DistanceToSegment(const Segment2& s, const Point2& p);

// The whole world as triangles in W: walls extruded with their thickness and
// cut by doors (lintels above), closed doors as panels, furniture posed, the
// floor and (optionally) the ceiling.
TriangleMesh BuildWorldMesh(const World& world, const MeshOptions& options = {});

// Exact 2D segments of the world's solids at height z_m (0 < z_m).
std::vector<Segment2> SliceAtHeight(const World& world, double z_m,
                                    const MeshOptions& options = {});

// Cut of arbitrary triangles through the plane z = z_m.
std::vector<Segment2> SliceMesh(const TriangleMesh& mesh, double z_m);

// A vertical prism: the building block of BuildWorldMesh and SliceAtHeight.
struct Prism {
  std::vector<Point2> footprint;  // m, in W, simple polygon, counter-clockwise
  double z0 = 0, z1 = 0;          // m, bottom and top
  int32_t material = 0;           // index into World::materials
  SurfaceKind kind = SurfaceKind::kWall;
  int32_t source = 0;             // index of the wall / door / furniture
};
// Every prism of the world (walls, lintels, door panels, primitive furniture).
std::vector<Prism> WorldPrisms(const World& world, const MeshOptions& options = {});

// Triangulates a simple polygon (ear clipping); indices into `polygon`.
// Returns an empty list for fewer than 3 points or a degenerate polygon.
std::vector<std::array<uint32_t, 3>> TriangulatePolygon(const std::vector<Point2>& polygon);

}  // namespace omnimerge::worlds
