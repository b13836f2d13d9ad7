// Bullet 3D ray world: the world's triangles in a BVH (btBvhTriangleMeshShape)
// for ray casts from a laser that is not level (base pitched or rolled).
//
// Frame W, z up, metres. The triangles are worlds::BuildWorldMesh output (or
// any triangle soup); the floor and ceiling are part of it, so a tilted beam
// can hit the floor, as on the real robot.
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <vector>

#include "worlds/world_mesh.h"

namespace omnimerge::sim {

struct Vec3 {
  double x = 0, y = 0, z = 0;  // m (or unit-free for directions)
};

struct RayHit3 {
  double distance = std::numeric_limits<double>::infinity();  // m; +inf = no hit within max
  Vec3 normal;          // unit normal of the surface hit, facing the ray origin
  int32_t triangle = -1;
  bool hit() const { return triangle >= 0; }
};

class RayWorld3d {
 public:
  // An empty world (every ray misses).
  RayWorld3d();
  explicit RayWorld3d(const worlds::TriangleMesh& mesh);
  ~RayWorld3d();
  RayWorld3d(RayWorld3d&&) noexcept;
  RayWorld3d& operator=(RayWorld3d&&) noexcept;

  // First hit of from + t * dir (dir unit), 0 < t <= max_range_m.
  RayHit3 CastRay(const Vec3& from, const Vec3& dir, double max_range_m) const;
  size_t num_triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnimerge::sim
