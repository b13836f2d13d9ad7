// Triangle meshes from files through assimp: OBJ, PLY, glTF 2 (.gltf/.glb),
// STL, and whatever else the installed assimp reads (Collada, FBX, 3DS, ...).
//
// The result is in the file's own frame, multiplied by `scale` (file units ->
// m), with z up as stored in the file (no axis conversion: author meshes z up,
// or rotate them before export). Every node transform of the scene is applied.
// Normals: taken from the file when present, else computed per face (flat,
// counter-clockwise winding = outside); the result is a triangle soup (three
// vertices per triangle).
// UVs: the file's first UV channel when present, else a planar projection
// (u = x, v = y, in m). Material indices are all 0 (the furniture entry picks
// the material).
#pragma once

#include <string>

#include "robot/status.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {

// NotFound when the file does not exist, DataLoss when assimp cannot read it
// or it holds no triangles; the message names the path and assimp's reason.
Result<TriangleMesh> LoadMeshFile(const std::string& path, double scale = 1.0);

}  // namespace omnimerge::worlds
