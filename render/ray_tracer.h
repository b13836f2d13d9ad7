// The exact CPU reference: rays against the scene's triangles (a bounding
// volume hierarchy), textured hits shaded with the formula of render/scene.h.
// OmniCamera::CaptureReference traces each raw pixel's exact reflected ray
// (origin on the mirror surface, robot/mirror_model.h) through it.
#pragma once

#include <cstdint>
#include <vector>

#include "render/lighting.h"
#include "render/scene.h"

namespace omnimerge::render {

// Bilinear, wrap-around (GL_REPEAT, GL_LINEAR): texel centres at
// ((i + 0.5) / width, (j + 0.5) / height). Returns [0, 1] per channel.
Vec3f SampleTexture(const Texture& texture, float s, float t);

class RayTracer {
 public:
  static Result<RayTracer> Create(const Scene& scene, const LightingOptions& lighting);

  struct Hit {
    float t = 0;          // m along the unit direction
    uint32_t triangle = 0;
    float b1 = 0, b2 = 0; // barycentric weights of vertices 1 and 2
  };
  // Nearest hit with t > t_min; false when the ray escapes.
  bool Intersect(const Vec3f& origin, const Vec3f& direction, Hit* hit, float t_min = 1e-4f) const;
  // The shaded colour seen along the ray ([0, 1]; the background on a miss).
  Vec3f Trace(const Vec3f& origin, const Vec3f& direction) const;

  size_t num_triangles() const { return tris_.size(); }

 private:
  struct Tri {
    Vec3f v0, e1, e2;
  };
  struct Node {
    float lo[3], hi[3];
    uint32_t first = 0;   // leaf: first index into order_; inner: right child
    uint32_t count = 0;   // leaf: triangle count; inner: 0
  };
  uint32_t Build(uint32_t begin, uint32_t end, std::vector<Vec3f>& centroids);

  Scene scene_;
  ShadingLights lights_;
  std::vector<int> material_texture_;  // per material: texture index or -1
  std::vector<Tri> tris_;
  std::vector<uint32_t> order_;        // triangle indices in BVH leaf order
  std::vector<Node> nodes_;
};

}  // namespace omnimerge::render
