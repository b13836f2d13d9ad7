#include "render/test_scenes.h"

namespace omnimerge::render {

Scene ColouredBoxRoom() {
  Scene s = BoxRoomScene(-2, -1.5f, 3, 2.5f, 2.5f,
                         {kEastColor, kNorthColor, kWestColor, kSouthColor, Vec3f{1, 1, 1},
                          Vec3f{0.9f, 0.9f, 0.9f}});
  s.name = "coloured_box_room";
  s.textures.push_back(CheckerTexture("floor_checker", 2, 8, {0.6f, 0.6f, 0.6f}, {0.3f, 0.3f, 0.3f}));
  s.materials[4].texture = "floor_checker";
  // Floor quad is 5 x 4 m; one 2 x 2 texture = 1 m, cells 0.5 m.
  for (size_t i = 16; i < 20; ++i) {
    s.mesh.uvs[i][0] *= 5;
    s.mesh.uvs[i][1] *= 4;
  }
  return s;
}

Scene TexturedBoxRoom() {
  Scene s = ColouredBoxRoom();
  s.name = "textured_box_room";
  s.textures.push_back(CheckerTexture("wall_fine", 2, 4, {1, 1, 1}, {0.45f, 0.45f, 0.45f}));
  s.textures.push_back(CheckerTexture("wall_coarse", 2, 4, {1, 1, 1}, {0.25f, 0.25f, 0.25f}));
  const float repeat[4][2] = {{8, 5}, {5, 2}, {4, 3}, {10, 4}};  // cells per wall (s, t) / 2
  for (int w = 0; w < 4; ++w) {
    s.materials[w].texture = (w % 2 == 0) ? "wall_fine" : "wall_coarse";
    for (size_t i = 4 * w; i < 4 * w + 4; ++i) {
      s.mesh.uvs[i][0] *= repeat[w][0];
      s.mesh.uvs[i][1] *= repeat[w][1];
    }
  }
  // An asymmetric block near the north-east corner and a low bench at the west.
  const int box = static_cast<int>(s.materials.size());
  s.materials.push_back({"box", {0.9f, 0.5f, 0.1f}, "wall_fine"});
  auto add_box = [&](float x0, float y0, float x1, float y1, float z1, int m) {
    AddQuad(&s.mesh, {x0, y0, 0}, {x1, y0, 0}, {x1, y0, z1}, {x0, y0, z1}, m, 2, 2);
    AddQuad(&s.mesh, {x1, y0, 0}, {x1, y1, 0}, {x1, y1, z1}, {x1, y0, z1}, m, 2, 2);
    AddQuad(&s.mesh, {x1, y1, 0}, {x0, y1, 0}, {x0, y1, z1}, {x1, y1, z1}, m, 2, 2);
    AddQuad(&s.mesh, {x0, y1, 0}, {x0, y0, 0}, {x0, y0, z1}, {x0, y1, z1}, m, 2, 2);
    AddQuad(&s.mesh, {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, m, 2, 2);
  };
  add_box(1.8f, 1.2f, 2.4f, 2.0f, 1.1f, box);
  add_box(-1.9f, -0.6f, -1.4f, 0.9f, 0.45f, box);
  return s;
}

}  // namespace omnimerge::render
