// What the renderer draws: triangles in world frame W (z up, metres) with a
// material per triangle, RGB textures, and lights. A World converts to a Scene
// with SceneFromWorld (render/world_scene.h); tests build scenes inline.
//
// Shading model (the GL renderer and the CPU ray tracer evaluate the same
// formula, per pixel, in display units [0, 1]; no shadows, no gamma):
//   colour = exposure * material.color * texture(uv) * L, clamped to [0, 1]
//   L = sum_ambient I c
//     + sum_point   I c max(0, n.l) / (1 + (d / kLightFalloffM)^2)
//     + sum_directional I c max(0, -n.dir)
// with n the surface normal turned towards the viewer, l the unit vector to a
// point light at distance d. A scene with no lights at all is unlit (L = 1).
// Texture lookups are bilinear with wrap-around (GL_REPEAT); texture
// coordinate (s, t) = (0, 0) is the first texel of row 0 of Texture::rgb.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "robot/status.h"

namespace omnimerge::render {

inline constexpr float kLightFalloffM = 4.0f;  // m, a point light's half-power distance
inline constexpr int kMaxLights = 16;          // point + directional lights after options

using Vec3f = std::array<float, 3>;
using Vec2f = std::array<float, 2>;

// An 8-bit RGB image; row 0 holds texture coordinate t = 0.
struct Texture {
  std::string name;            // unique in the scene
  int width = 0;               // px
  int height = 0;              // px
  std::vector<uint8_t> rgb;    // width * height * 3 bytes
};

struct Material {
  std::string name;
  Vec3f color{0.8f, 0.8f, 0.8f};  // [0, 1] per channel; multiplies the texture
  std::string texture;            // name of a Scene texture; empty = plain colour
};

struct Light {
  enum class Kind { kPoint, kDirectional, kAmbient };
  Kind kind = Kind::kPoint;
  Vec3f position_W{0, 0, 2.4f};   // m (point)
  Vec3f direction_W{0, 0, -1};    // unit-free direction light travels (directional)
  Vec3f color{1, 1, 1};           // [0, 1] per channel
  float intensity = 1.0f;         // relative
};

// Triangle soup with per-vertex normals and texture coordinates.
struct SceneMesh {
  std::vector<Vec3f> positions;                      // m, in W
  std::vector<Vec3f> normals;                        // unit, per vertex
  std::vector<Vec2f> uvs;                            // texture coordinates, per vertex
  std::vector<std::array<uint32_t, 3>> triangles;    // vertex indices
  std::vector<int32_t> triangle_material;            // index into Scene::materials
};

struct Scene {
  std::string name;
  SceneMesh mesh;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  Vec3f background{0, 0, 0};  // [0, 1], what a ray that hits nothing sees

  // Index of the named texture, -1 when absent.
  int TextureIndex(const std::string& name) const;
  // Every defect a user or file can cause, named: a material whose texture is
  // missing, a texture of the wrong byte count, a mesh without normals or
  // texture coordinates (or with the wrong number), an index out of range, a
  // non-finite position, more than kMaxLights lights.
  Status Validate() const;
};

// Building blocks for scenes made in code (tests, built-in scenes).
// A quad a, b, c, d (counter-clockwise seen from the side `normal` points to),
// with texture coordinates (0,0) (s,0) (s,t) (0,t).
void AddQuad(SceneMesh* mesh, const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d,
             int material, float s_repeat = 1, float t_repeat = 1);

// A checkerboard texture of n x n cells of `cell_px` px, colours a and b.
Texture CheckerTexture(const std::string& name, int n, int cell_px, const Vec3f& a, const Vec3f& b);

// A closed box room, floor at z = 0, walls of height h, x in [x0, x1], y in
// [y0, y1], inward-facing. Wall materials in order +x (east), +y (north), -x
// (west), -y (south), then floor and ceiling. Returns the scene with those six
// materials (plain colours from `colors`), and one ambient + one point light
// at the ceiling centre.
Scene BoxRoomScene(float x0, float y0, float x1, float y1, float h,
                   const std::array<Vec3f, 6>& colors);

}  // namespace omnimerge::render
