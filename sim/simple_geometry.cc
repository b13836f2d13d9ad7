#include "sim/simple_geometry.h"

namespace omnimerge::sim {
namespace {

// Counter-clockwise outline of a solid box: solid on the left.
void AddOutline(const Box2& b, std::vector<worlds::Segment2>* out) {
  const Point2 p[4] = {{b.x0, b.y0}, {b.x1, b.y0}, {b.x1, b.y1}, {b.x0, b.y1}};
  for (int i = 0; i < 4; ++i) out->push_back({p[i], p[(i + 1) % 4], 0});
}

void AddQuad(const std::array<float, 3>& a, const std::array<float, 3>& b,
             const std::array<float, 3>& c, const std::array<float, 3>& d,
             worlds::TriangleMesh* m) {
  const uint32_t i = static_cast<uint32_t>(m->positions.size());
  for (const auto& p : {a, b, c, d}) {
    m->positions.push_back(p);
    m->normals.push_back({0, 0, 1});
    m->uvs.push_back({0, 0});
  }
  for (const std::array<uint32_t, 3> t : {std::array<uint32_t, 3>{i, i + 1, i + 2},
                                          std::array<uint32_t, 3>{i, i + 2, i + 3}}) {
    m->triangles.push_back(t);
    m->triangle_material.push_back(0);
    m->triangle_kind.push_back(worlds::SurfaceKind::kWall);
    m->triangle_source.push_back(0);
  }
}

void AddBoxMesh(const Box2& b, double h, worlds::TriangleMesh* m) {
  const float x0 = static_cast<float>(b.x0), x1 = static_cast<float>(b.x1);
  const float y0 = static_cast<float>(b.y0), y1 = static_cast<float>(b.y1);
  const float z = static_cast<float>(h);
  AddQuad({x0, y0, 0}, {x1, y0, 0}, {x1, y0, z}, {x0, y0, z}, m);
  AddQuad({x1, y0, 0}, {x1, y1, 0}, {x1, y1, z}, {x1, y0, z}, m);
  AddQuad({x1, y1, 0}, {x0, y1, 0}, {x0, y1, z}, {x1, y1, z}, m);
  AddQuad({x0, y1, 0}, {x0, y0, 0}, {x0, y0, z}, {x0, y1, z}, m);
  AddQuad({x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}, m);
}

}  // namespace

SimGeometry BoxRoomGeometry(const Box2& r, double height, const std::vector<Box2>& boxes) {
  constexpr double t = 0.1;  // m, wall thickness
  std::vector<Box2> solids = {{r.x0 - t, r.y0 - t, r.x1 + t, r.y0},   // south
                              {r.x1, r.y0, r.x1 + t, r.y1},           // east
                              {r.x0 - t, r.y1, r.x1 + t, r.y1 + t},   // north
                              {r.x0 - t, r.y0, r.x0, r.y1}};          // west
  solids.insert(solids.end(), boxes.begin(), boxes.end());
  std::vector<worlds::Segment2> segments;
  for (const Box2& b : solids) AddOutline(b, &segments);
  SimGeometry g;
  g.slice = [segments, height](double z) {
    return z > 0 && z < height ? segments : std::vector<worlds::Segment2>{};
  };
  for (const Box2& b : solids) AddBoxMesh(b, height, &g.mesh);
  const float m = 1;
  AddQuad({static_cast<float>(r.x0) - m, static_cast<float>(r.y0) - m, 0},
          {static_cast<float>(r.x1) + m, static_cast<float>(r.y0) - m, 0},
          {static_cast<float>(r.x1) + m, static_cast<float>(r.y1) + m, 0},
          {static_cast<float>(r.x0) - m, static_cast<float>(r.y1) + m, 0}, &g.mesh);
  g.reflectivity = {1.0};
  return g;
}

}  // namespace omnimerge::sim
