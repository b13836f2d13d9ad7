// A World (worlds/world.h) as a render Scene: the triangles of
// worlds::BuildWorldMesh, one texture per material from worlds::MakeWorldTexture
// (procedural patterns or the material's image), and the world's lights.
//
// Texture coordinates come through unchanged (units of Material::period_m);
// texture row 0 (the image's top row) is t = 0. Material colours are already
// in the texture, so the render material colour is white. A world without
// lights renders unlit (L = 1, render/scene.h).
#pragma once

#include "render/scene.h"
#include "worlds/world.h"
#include "worlds/world_mesh.h"

namespace omnimerge::render {

struct WorldSceneOptions {
  worlds::MeshOptions mesh;                  // what BuildWorldMesh includes
  int texture_px = 256;                      // px, size of procedural textures
  Vec3f background{0.55f, 0.6f, 0.65f};      // [0, 1], seen where no surface is (no ceiling)
};

// Fails with the world's and the material's name when a texture cannot be made
// (an unreadable image file), or when the mesh lacks normals or UVs.
Result<Scene> SceneFromWorld(const worlds::World& world, const WorldSceneOptions& options = {});

// A scene by name: a built-in world or world file (worlds::LoadWorld), or one
// of the render test scenes "coloured_box_room" / "textured_box_room"
// (render/test_scenes.h). `start` is the world's first start pose (identity
// when it has none).
struct NamedScene {
  Scene scene;
  Pose2 start;
};
Result<NamedScene> LoadScene(const std::string& name_or_path, const WorldSceneOptions& options = {});

}  // namespace omnimerge::render
