#include "worlds/mesh_import.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace omnimerge::worlds {
namespace {

void AddNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, double scale,
             TriangleMesh* out) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  aiMatrix3x3 R(T);  // for normals: inverse transpose of the linear part
  R.Inverse().Transpose();
  for (unsigned mi = 0; mi < node->mNumMeshes; ++mi) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[mi]];
    if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    auto uv = [&](unsigned v, const aiVector3D& p) -> std::array<float, 2> {
      if (mesh->HasTextureCoords(0)) return {mesh->mTextureCoords[0][v].x, mesh->mTextureCoords[0][v].y};
      return {float(p.x * scale), float(p.y * scale)};
    };
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      aiVector3D p[3];
      for (int k = 0; k < 3; ++k) p[k] = T * mesh->mVertices[face.mIndices[k]];
      // Flat face normal (counter-clockwise = outside) when the file has none.
      aiVector3D fn = (p[1] - p[0]) ^ (p[2] - p[0]);
      if (fn.Length() <= 0) continue;  // degenerate
      fn.Normalize();
      const uint32_t base = static_cast<uint32_t>(out->positions.size());
      for (int k = 0; k < 3; ++k) {
        const unsigned v = face.mIndices[k];
        aiVector3D n = fn;
        if (mesh->HasNormals()) {
          n = R * mesh->mNormals[v];
          if (n.Length() > 0) n.Normalize(); else n = fn;
        }
        out->positions.push_back({float(p[k].x * scale), float(p[k].y * scale), float(p[k].z * scale)});
        out->normals.push_back({n.x, n.y, n.z});
        out->uvs.push_back(uv(v, p[k]));
      }
      out->triangles.push_back({base, base + 1, base + 2});
      out->triangle_material.push_back(0);
      out->triangle_kind.push_back(SurfaceKind::kFurniture);
      out->triangle_source.push_back(0);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) AddNode(scene, node->mChildren[c], T, scale, out);
}

}  // namespace

Result<TriangleMesh> LoadMeshFile(const std::string& path, double scale) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return NotFound("mesh file '" + path + "' does not exist");
  }
  if (!std::ifstream(path)) return NotFound("mesh file '" + path + "' cannot be read");
  if (!(scale > 0) || !std::isfinite(scale)) return InvalidArgument("mesh scale must be > 0");
  Assimp::Importer importer;
  // Normals are computed here (flat, per face) when the file has none;
  // degenerate triangles dropped; NaNs caught.
  const unsigned flags = aiProcess_Triangulate | aiProcess_FindInvalidData |
                         aiProcess_FindDegenerates | aiProcess_SortByPType |
                         aiProcess_ValidateDataStructure;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyBool(AI_CONFIG_PP_FD_REMOVE, true);
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    return DataLoss("mesh file '" + path + "' is unreadable: " + importer.GetErrorString());
  }
  TriangleMesh out;
  AddNode(scene, scene->mRootNode, aiMatrix4x4(), scale, &out);
  if (out.triangles.empty()) return DataLoss("mesh file '" + path + "' holds no triangles");
  for (const auto& p : out.positions) {
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      return DataLoss("mesh file '" + path + "' has a non-finite vertex");
    }
  }
  return out;
}

}  // namespace omnimerge::worlds
