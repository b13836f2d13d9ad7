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
    const uint32_t base = static_cast<uint32_t>(out->positions.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = T * mesh->mVertices[v];
      out->positions.push_back({float(p.x * scale), float(p.y * scale), float(p.z * scale)});
      aiVector3D n(0, 0, 1);
      if (mesh->HasNormals()) {
        n = R * mesh->mNormals[v];
        n.Normalize();
      }
      out->normals.push_back({n.x, n.y, n.z});
      if (mesh->HasTextureCoords(0)) {
        out->uvs.push_back({mesh->mTextureCoords[0][v].x, mesh->mTextureCoords[0][v].y});
      } else {
        out->uvs.push_back({float(p.x * scale), float(p.y * scale)});
      }
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      out->triangles.push_back({base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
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
  // Flat normals only where the file has none (aiProcess_GenNormals keeps
  // existing ones); degenerate triangles dropped; NaNs caught.
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_GenNormals | aiProcess_FindInvalidData |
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
