#include "sim/ray_world_3d.h"

#include <btBulletCollisionCommon.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>

#include <cmath>

namespace omnimerge::sim {

struct RayWorld3d::Impl {
  std::unique_ptr<btTriangleMesh> mesh;
  std::unique_ptr<btBvhTriangleMeshShape> shape;
  size_t triangles = 0;
};

namespace {

struct ClosestTriangle : btTriangleRaycastCallback {
  ClosestTriangle(const btVector3& from, const btVector3& to)
      : btTriangleRaycastCallback(from, to, 0) {}
  btScalar reportHit(const btVector3& normal, btScalar fraction, int /*part*/,
                     int triangle) override {
    if (fraction < best_fraction) {
      best_fraction = fraction;
      best_normal = normal;
      best_triangle = triangle;
    }
    return fraction;  // keep only closer hits from now on
  }
  btScalar best_fraction = 2;
  btVector3 best_normal{0, 0, 0};
  int best_triangle = -1;
};

}  // namespace

RayWorld3d::RayWorld3d() : impl_(std::make_unique<Impl>()) {}
RayWorld3d::~RayWorld3d() = default;
RayWorld3d::RayWorld3d(RayWorld3d&&) noexcept = default;
RayWorld3d& RayWorld3d::operator=(RayWorld3d&&) noexcept = default;

RayWorld3d::RayWorld3d(const worlds::TriangleMesh& m) : impl_(std::make_unique<Impl>()) {
  if (m.triangles.empty()) return;
  impl_->mesh = std::make_unique<btTriangleMesh>(/*use32bitIndices=*/true, /*use4componentVertices=*/false);
  for (const auto& t : m.triangles) {
    const auto& a = m.positions[t[0]];
    const auto& b = m.positions[t[1]];
    const auto& c = m.positions[t[2]];
    impl_->mesh->addTriangle(btVector3(a[0], a[1], a[2]), btVector3(b[0], b[1], b[2]),
                             btVector3(c[0], c[1], c[2]), /*removeDuplicateVertices=*/false);
  }
  impl_->triangles = m.triangles.size();
  impl_->shape = std::make_unique<btBvhTriangleMeshShape>(impl_->mesh.get(), true, true);
}

size_t RayWorld3d::num_triangles() const { return impl_->triangles; }

RayHit3 RayWorld3d::CastRay(const Vec3& from, const Vec3& dir, double max_range) const {
  RayHit3 out;
  if (!impl_->shape || !(max_range > 0)) return out;
  const btVector3 f(from.x, from.y, from.z);
  const btVector3 t(from.x + dir.x * max_range, from.y + dir.y * max_range,
                    from.z + dir.z * max_range);
  ClosestTriangle cb(f, t);
  impl_->shape->performRaycast(&cb, f, t);
  if (cb.best_triangle < 0 || cb.best_fraction > 1) return out;
  out.distance = static_cast<double>(cb.best_fraction) * max_range;
  btVector3 n = cb.best_normal.normalized();
  if (n.dot(t - f) > 0) n = -n;
  out.normal = {n.x(), n.y(), n.z()};
  out.triangle = cb.best_triangle;
  return out;
}

}  // namespace omnimerge::sim
