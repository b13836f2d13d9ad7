#include "render/ray_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omnimerge::render {
namespace {

Vec3f Sub(const Vec3f& a, const Vec3f& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3f Cross(const Vec3f& a, const Vec3f& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
float Dot(const Vec3f& a, const Vec3f& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

constexpr uint32_t kLeafSize = 4;

}  // namespace

Vec3f SampleTexture(const Texture& tex, float s, float t) {
  const float x = s * tex.width - 0.5f, y = t * tex.height - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  auto wrap = [](long i, int n) { return static_cast<int>(((i % n) + n) % n); };
  const int x0 = wrap(static_cast<long>(fx), tex.width), x1 = wrap(static_cast<long>(fx) + 1, tex.width);
  const int y0 = wrap(static_cast<long>(fy), tex.height), y1 = wrap(static_cast<long>(fy) + 1, tex.height);
  auto at = [&](int xi, int yi, int k) {
    return tex.rgb[(static_cast<size_t>(yi) * tex.width + xi) * 3 + k] / 255.0f;
  };
  Vec3f c;
  for (int k = 0; k < 3; ++k) {
    c[k] = (1 - ay) * ((1 - ax) * at(x0, y0, k) + ax * at(x1, y0, k)) +
           ay * ((1 - ax) * at(x0, y1, k) + ax * at(x1, y1, k));
  }
  return c;
}

Result<RayTracer> RayTracer::Create(const Scene& scene, const LightingOptions& lighting) {
  OM_RETURN_IF_ERROR(scene.Validate());
  OM_RETURN_IF_ERROR(lighting.Validate());
  RayTracer rt;
  rt.scene_ = scene;
  rt.lights_ = MakeShadingLights(scene, lighting);
  for (const Material& m : scene.materials) {
    rt.material_texture_.push_back(m.texture.empty() ? -1 : scene.TextureIndex(m.texture));
  }
  const SceneMesh& g = scene.mesh;
  std::vector<Vec3f> centroids;
  for (const auto& tri : g.triangles) {
    const Vec3f& a = g.positions[tri[0]];
    const Vec3f& b = g.positions[tri[1]];
    const Vec3f& c = g.positions[tri[2]];
    rt.tris_.push_back({a, Sub(b, a), Sub(c, a)});
    centroids.push_back({(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3});
  }
  rt.order_.resize(rt.tris_.size());
  for (uint32_t i = 0; i < rt.order_.size(); ++i) rt.order_[i] = i;
  if (!rt.tris_.empty()) rt.Build(0, static_cast<uint32_t>(rt.tris_.size()), centroids);
  return rt;
}

uint32_t RayTracer::Build(uint32_t begin, uint32_t end, std::vector<Vec3f>& centroids) {
  const auto index = static_cast<uint32_t>(nodes_.size());
  nodes_.push_back({});
  Node node;
  for (int k = 0; k < 3; ++k) {
    node.lo[k] = std::numeric_limits<float>::max();
    node.hi[k] = -std::numeric_limits<float>::max();
  }
  float clo[3] = {node.lo[0], node.lo[1], node.lo[2]}, chi[3] = {node.hi[0], node.hi[1], node.hi[2]};
  for (uint32_t i = begin; i < end; ++i) {
    const Tri& t = tris_[order_[i]];
    for (int k = 0; k < 3; ++k) {
      const float v[3] = {t.v0[k], t.v0[k] + t.e1[k], t.v0[k] + t.e2[k]};
      node.lo[k] = std::min({node.lo[k], v[0], v[1], v[2]});
      node.hi[k] = std::max({node.hi[k], v[0], v[1], v[2]});
      clo[k] = std::min(clo[k], centroids[order_[i]][k]);
      chi[k] = std::max(chi[k], centroids[order_[i]][k]);
    }
  }
  const int axis = (chi[0] - clo[0] >= chi[1] - clo[1] && chi[0] - clo[0] >= chi[2] - clo[2]) ? 0
                   : (chi[1] - clo[1] >= chi[2] - clo[2])                                    ? 1
                                                                                             : 2;
  if (end - begin <= kLeafSize || chi[axis] - clo[axis] <= 0) {
    node.first = begin;
    node.count = end - begin;
    nodes_[index] = node;
    return index;
  }
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) { return centroids[a][axis] < centroids[b][axis]; });
  Build(begin, mid, centroids);  // left child is index + 1
  node.first = Build(mid, end, centroids);
  node.count = 0;
  nodes_[index] = node;
  return index;
}

bool RayTracer::Intersect(const Vec3f& o, const Vec3f& d, Hit* hit, float t_min) const {
  if (nodes_.empty()) return false;
  float best = std::numeric_limits<float>::infinity();
  const float inv[3] = {1.0f / d[0], 1.0f / d[1], 1.0f / d[2]};
  uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  bool found = false;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    float t0 = t_min, t1 = best;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      float a = (n.lo[k] - o[k]) * inv[k], b = (n.hi[k] - o[k]) * inv[k];
      if (a > b) std::swap(a, b);
      if (std::isnan(a) || std::isnan(b)) continue;  // ray in the slab plane
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      miss = t0 > t1;
    }
    if (miss) continue;
    if (n.count == 0) {
      const uint32_t self = static_cast<uint32_t>(&n - nodes_.data());
      if (top + 2 > 64) continue;  // depth beyond 64 cannot happen with median splits
      stack[top++] = n.first;
      stack[top++] = self + 1;
      continue;
    }
    for (uint32_t i = n.first; i < n.first + n.count; ++i) {
      const Tri& tri = tris_[order_[i]];
      // Moller-Trumbore.
      const Vec3f p = Cross(d, tri.e2);
      const float det = Dot(tri.e1, p);
      if (std::fabs(det) < 1e-12f) continue;
      const float inv_det = 1.0f / det;
      const Vec3f s = Sub(o, tri.v0);
      const float u = Dot(s, p) * inv_det;
      if (u < 0 || u > 1) continue;
      const Vec3f q = Cross(s, tri.e1);
      const float v = Dot(d, q) * inv_det;
      if (v < 0 || u + v > 1) continue;
      const float t = Dot(tri.e2, q) * inv_det;
      if (t > t_min && t < best) {
        best = t;
        hit->t = t;
        hit->triangle = order_[i];
        hit->b1 = u;
        hit->b2 = v;
        found = true;
      }
    }
  }
  return found;
}

Vec3f RayTracer::Trace(const Vec3f& o, const Vec3f& d) const {
  Hit hit;
  if (!Intersect(o, d, &hit)) return scene_.background;
  const SceneMesh& g = scene_.mesh;
  const auto& tri = g.triangles[hit.triangle];
  const float w0 = 1 - hit.b1 - hit.b2;
  Vec3f n, p;
  float s = 0, t = 0;
  for (int k = 0; k < 3; ++k) {
    n[k] = w0 * g.normals[tri[0]][k] + hit.b1 * g.normals[tri[1]][k] + hit.b2 * g.normals[tri[2]][k];
    p[k] = o[k] + hit.t * d[k];
  }
  const float len = std::sqrt(Dot(n, n));
  if (len > 0) n = {n[0] / len, n[1] / len, n[2] / len};
  s = w0 * g.uvs[tri[0]][0] + hit.b1 * g.uvs[tri[1]][0] + hit.b2 * g.uvs[tri[2]][0];
  t = w0 * g.uvs[tri[0]][1] + hit.b1 * g.uvs[tri[1]][1] + hit.b2 * g.uvs[tri[2]][1];
  const int m = g.triangle_material[hit.triangle];
  Vec3f albedo = scene_.materials[m].color;
  if (material_texture_[m] >= 0) {
    const Vec3f tex = SampleTexture(scene_.textures[material_texture_[m]], s, t);
    for (int k = 0; k < 3; ++k) albedo[k] *= tex[k];
  }
  return Shade(lights_, albedo, p, n, o);
}

}  // namespace omnimerge::render
