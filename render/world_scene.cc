#include "render/world_scene.h"

#include "render/test_scenes.h"
#include "worlds/texture.h"
#include "worlds/world_loader.h"

namespace omnimerge::render {
namespace {

Vec3f ToVec3(const std::vector<double>& v, const Vec3f& fallback) {
  if (v.size() != 3) return fallback;
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

}  // namespace

Result<Scene> SceneFromWorld(const worlds::World& world, const WorldSceneOptions& options) {
  const std::string where = "world '" + world.name + "'";
  Scene scene;
  scene.name = world.name;
  scene.background = options.background;
  const worlds::TriangleMesh mesh = worlds::BuildWorldMesh(world, options.mesh);
  if (!mesh.IsConsistent()) return Internal(where + ": BuildWorldMesh returned an inconsistent mesh");
  SceneMesh& g = scene.mesh;
  g.positions = mesh.positions;
  g.normals = mesh.normals;
  g.uvs = mesh.uvs;
  g.triangles = mesh.triangles;
  g.triangle_material = mesh.triangle_material;
  for (size_t i = 0; i < world.materials.size(); ++i) {
    const worlds::Material& m = world.materials[i];
    auto tex = worlds::MakeWorldTexture(world, static_cast<int>(i), options.texture_px);
    if (!tex.ok()) {
      return Status(tex.status().code(),
                    where + ": material '" + m.name + "': texture: " + tex.status().message());
    }
    Texture t;
    t.name = "material:" + m.name;
    t.width = tex->width;
    t.height = tex->height;
    t.rgb = std::move(tex->rgb);
    scene.textures.push_back(std::move(t));
    scene.materials.push_back({m.name, {1, 1, 1}, "material:" + m.name});
  }
  for (const worlds::Light& l : world.lights) {
    Light out;
    if (l.kind == "point") {
      out.kind = Light::Kind::kPoint;
    } else if (l.kind == "directional") {
      out.kind = Light::Kind::kDirectional;
    } else if (l.kind == "ambient") {
      out.kind = Light::Kind::kAmbient;
    } else {
      return InvalidArgument(where + ": light '" + l.name + "' has unknown kind '" + l.kind + "'");
    }
    out.position_W = ToVec3(l.position_m, out.position_W);
    out.direction_W = ToVec3(l.direction, out.direction_W);
    out.color = ToVec3(l.color, out.color);
    out.intensity = static_cast<float>(l.intensity);
    scene.lights.push_back(out);
  }
  OM_RETURN_IF_ERROR(scene.Validate().WithContext(where));
  return scene;
}

Result<NamedScene> LoadScene(const std::string& name_or_path, const WorldSceneOptions& options) {
  if (name_or_path == "coloured_box_room") return NamedScene{ColouredBoxRoom(), Pose2{}};
  if (name_or_path == "textured_box_room") return NamedScene{TexturedBoxRoom(), Pose2{}};
  OM_ASSIGN_OR_RETURN(worlds::World world, worlds::LoadWorld(name_or_path));
  NamedScene out;
  OM_ASSIGN_OR_RETURN(out.scene, SceneFromWorld(world, options));
  if (!world.start_poses.empty()) out.start = world.start_poses.front().X_WB;
  return out;
}

}  // namespace omnimerge::render
