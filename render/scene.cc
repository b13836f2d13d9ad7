#include "render/scene.h"

#include <algorithm>
#include <cmath>

namespace omnimerge::render {
namespace {

bool Finite(const Vec3f& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

int Scene::TextureIndex(const std::string& texture_name) const {
  for (size_t i = 0; i < textures.size(); ++i) {
    if (textures[i].name == texture_name) return static_cast<int>(i);
  }
  return -1;
}

Status Scene::Validate() const {
  const std::string where = "scene '" + name + "'";
  for (size_t i = 0; i < textures.size(); ++i) {
    const Texture& t = textures[i];
    if (t.width <= 0 || t.height <= 0 ||
        t.rgb.size() != static_cast<size_t>(t.width) * t.height * 3) {
      return InvalidArgument(where + ": texture '" + t.name + "' is " + std::to_string(t.width) +
                             " x " + std::to_string(t.height) + " px but holds " +
                             std::to_string(t.rgb.size()) + " bytes (needs width * height * 3)");
    }
  }
  for (const Material& m : materials) {
    if (!m.texture.empty() && TextureIndex(m.texture) < 0) {
      return NotFound(where + ": material '" + m.name + "' uses texture '" + m.texture +
                      "', which the scene does not have");
    }
    if (!Finite(m.color)) return InvalidArgument(where + ": material '" + m.name + "' colour is not finite");
  }
  const SceneMesh& g = mesh;
  if (g.normals.size() != g.positions.size()) {
    return InvalidArgument(where + ": the mesh has " + std::to_string(g.positions.size()) +
                           " vertices but " + std::to_string(g.normals.size()) +
                           " normals (every vertex needs a normal)");
  }
  if (g.uvs.size() != g.positions.size()) {
    return InvalidArgument(where + ": the mesh has " + std::to_string(g.positions.size()) +
                           " vertices but " + std::to_string(g.uvs.size()) +
                           " texture coordinates (every vertex needs UVs)");
  }
  if (g.triangle_material.size() != g.triangles.size()) {
    return InvalidArgument(where + ": " + std::to_string(g.triangles.size()) + " triangles but " +
                           std::to_string(g.triangle_material.size()) + " triangle materials");
  }
  for (size_t i = 0; i < g.positions.size(); ++i) {
    if (!Finite(g.positions[i]) || !Finite(g.normals[i]) || !std::isfinite(g.uvs[i][0]) ||
        !std::isfinite(g.uvs[i][1])) {
      return InvalidArgument(where + ": vertex " + std::to_string(i) + " is not finite");
    }
  }
  for (size_t i = 0; i < g.triangles.size(); ++i) {
    for (uint32_t v : g.triangles[i]) {
      if (v >= g.positions.size()) {
        return InvalidArgument(where + ": triangle " + std::to_string(i) + " uses vertex " +
                               std::to_string(v) + " of " + std::to_string(g.positions.size()));
      }
    }
    const int32_t m = g.triangle_material[i];
    if (m < 0 || m >= static_cast<int32_t>(materials.size())) {
      return InvalidArgument(where + ": triangle " + std::to_string(i) + " uses material " +
                             std::to_string(m) + " of " + std::to_string(materials.size()));
    }
  }
  int lamps = 0;
  for (const Light& l : lights) {
    if (!Finite(l.position_W) || !Finite(l.direction_W) || !Finite(l.color) ||
        !std::isfinite(l.intensity)) {
      return InvalidArgument(where + ": a light has a non-finite field");
    }
    if (l.kind != Light::Kind::kAmbient) ++lamps;
  }
  if (lamps > kMaxLights) {
    return InvalidArgument(where + ": " + std::to_string(lamps) +
                           " point/directional lights; the renderer supports at most " +
                           std::to_string(kMaxLights));
  }
  if (!Finite(background)) return InvalidArgument(where + ": background colour is not finite");
  return Status::Ok();
}

void AddQuad(SceneMesh* mesh, const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d,
             int material, float s_repeat, float t_repeat) {
  const Vec3f e1{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const Vec3f e2{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  Vec3f n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len > 0) n = {n[0] / len, n[1] / len, n[2] / len};
  const auto base = static_cast<uint32_t>(mesh->positions.size());
  mesh->positions.insert(mesh->positions.end(), {a, b, c, d});
  mesh->normals.insert(mesh->normals.end(), {n, n, n, n});
  mesh->uvs.insert(mesh->uvs.end(), {Vec2f{0, 0}, Vec2f{s_repeat, 0}, Vec2f{s_repeat, t_repeat},
                                     Vec2f{0, t_repeat}});
  mesh->triangles.push_back({base, base + 1, base + 2});
  mesh->triangles.push_back({base, base + 2, base + 3});
  mesh->triangle_material.push_back(material);
  mesh->triangle_material.push_back(material);
}

Texture CheckerTexture(const std::string& name, int n, int cell_px, const Vec3f& a, const Vec3f& b) {
  Texture t;
  t.name = name;
  t.width = t.height = n * cell_px;
  t.rgb.resize(static_cast<size_t>(t.width) * t.height * 3);
  for (int y = 0; y < t.height; ++y) {
    for (int x = 0; x < t.width; ++x) {
      const Vec3f& c = ((x / cell_px + y / cell_px) % 2 == 0) ? a : b;
      for (int k = 0; k < 3; ++k) {
        t.rgb[(static_cast<size_t>(y) * t.width + x) * 3 + k] =
            static_cast<uint8_t>(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255));
      }
    }
  }
  return t;
}

Scene BoxRoomScene(float x0, float y0, float x1, float y1, float h,
                   const std::array<Vec3f, 6>& colors) {
  Scene s;
  s.name = "box_room";
  const char* names[6] = {"east", "north", "west", "south", "floor", "ceiling"};
  for (int i = 0; i < 6; ++i) s.materials.push_back({names[i], colors[i], ""});
  SceneMesh* m = &s.mesh;
  // Inward-facing: counter-clockwise seen from inside.
  AddQuad(m, {x1, y0, 0}, {x1, y1, 0}, {x1, y1, h}, {x1, y0, h}, 0);  // east, normal -x
  AddQuad(m, {x1, y1, 0}, {x0, y1, 0}, {x0, y1, h}, {x1, y1, h}, 1);  // north, normal -y
  AddQuad(m, {x0, y1, 0}, {x0, y0, 0}, {x0, y0, h}, {x0, y1, h}, 2);  // west, normal +x
  AddQuad(m, {x0, y0, 0}, {x1, y0, 0}, {x1, y0, h}, {x0, y0, h}, 3);  // south, normal +y
  AddQuad(m, {x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}, 4);  // floor, normal +z
  AddQuad(m, {x0, y0, h}, {x0, y1, h}, {x1, y1, h}, {x1, y0, h}, 5);  // ceiling, normal -z
  s.lights.push_back({.kind = Light::Kind::kAmbient, .color = {1, 1, 1}, .intensity = 0.6f});
  s.lights.push_back({.kind = Light::Kind::kPoint,
                      .position_W = {(x0 + x1) / 2, (y0 + y1) / 2, h - 0.1f},
                      .color = {1, 1, 1},
                      .intensity = 0.5f});
  return s;
}

}  // namespace omnimerge::render
