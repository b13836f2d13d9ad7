// assimp mesh loading: OBJ, PLY, STL and glTF written by the test into a
// temporary folder, each loaded and checked against the cube they describe.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "worlds/mesh_import.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

namespace fs = std::filesystem;

// Unit cube [0, 1]^3: 8 corners, 12 triangles counter-clockwise from outside.
const double kV[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                         {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const int kT[12][3] = {{0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                       {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

std::string Obj() {
  std::ostringstream s;
  s << "# unit cube, no normals\n";
  for (const auto& v : kV) s << "v " << v[0] << " " << v[1] << " " << v[2] << "\n";
  for (const auto& t : kT) s << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return s.str();
}

std::string Ply() {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : kV) s << v[0] << " " << v[1] << " " << v[2] << "\n";
  for (const auto& t : kT) s << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return s.str();
}

std::array<double, 3> Normal(const int* t) {
  const double* a = kV[t[0]];
  const double* b = kV[t[1]];
  const double* c = kV[t[2]];
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

std::string Stl() {
  std::ostringstream s;
  s << "solid cube\n";
  for (const auto& t : kT) {
    const auto n = Normal(t);
    s << " facet normal " << n[0] << " " << n[1] << " " << n[2] << "\n  outer loop\n";
    for (int k = 0; k < 3; ++k) s << "   vertex " << kV[t[k]][0] << " " << kV[t[k]][1] << " " << kV[t[k]][2] << "\n";
    s << "  endloop\n endfacet\n";
  }
  s << "endsolid cube\n";
  return s.str();
}

std::string Base64(const std::vector<uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = (uint32_t(in[i]) << 16) | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? in[i + 2] : 0);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += i + 1 < in.size() ? k[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[n & 63] : '=';
  }
  return out;
}

std::string Gltf() {
  std::vector<uint8_t> buf;
  for (const auto& v : kV) {
    for (double c : v) {
      const float f = static_cast<float>(c);
      const auto* p = reinterpret_cast<const uint8_t*>(&f);
      buf.insert(buf.end(), p, p + 4);
    }
  }
  for (const auto& t : kT) {
    for (int i : t) {
      const uint16_t u = static_cast<uint16_t>(i);
      buf.push_back(u & 0xff);
      buf.push_back(u >> 8);
    }
  }
  std::ostringstream s;
  s << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": )" << buf.size() << R"(, "uri": "data:application/octet-stream;base64,)"
    << Base64(buf) << R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 1]},
                {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}]})";
  return s.str();
}

class MeshImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("omnimerge-mesh-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // The loaded mesh is the cube scaled by `scale`: 12 triangles, the right
  // bounds, unit normals pointing away from the cube's centre.
  void ExpectCube(const std::string& path, double scale) {
    Result<TriangleMesh> m = LoadMeshFile(path, scale);
    ASSERT_TRUE(m.ok()) << m.status().message();
    ASSERT_TRUE(m->IsConsistent());
    EXPECT_EQ(m->NumTriangles(), 12u) << path;
    for (const auto& p : m->positions) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(p[c], -1e-6);
        EXPECT_LE(p[c], scale + 1e-6);
      }
    }
    for (const auto& t : m->triangles) {
      double centre[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        for (int c = 0; c < 3; ++c) centre[c] += m->positions[t[k]][c] / 3.0;
      }
      for (int k = 0; k < 3; ++k) {
        const auto& n = m->normals[t[k]];
        EXPECT_NEAR(std::hypot(n[0], n[1], n[2]), 1.0, 1e-4);
        const double out = n[0] * (centre[0] - 0.5 * scale) + n[1] * (centre[1] - 0.5 * scale) +
                           n[2] * (centre[2] - 0.5 * scale);
        EXPECT_GT(out, 0) << path << ": normal points into the cube";
      }
    }
  }
  fs::path dir_;
};

TEST_F(MeshImport, ObjWithoutNormalsGetsFlatNormals) { ExpectCube(Write("cube.obj", Obj()), 1.0); }
TEST_F(MeshImport, Ply) { ExpectCube(Write("cube.ply", Ply()), 2.0); }
TEST_F(MeshImport, Stl) { ExpectCube(Write("cube.stl", Stl()), 0.5); }
TEST_F(MeshImport, Gltf) { ExpectCube(Write("cube.gltf", Gltf()), 1.0); }

TEST_F(MeshImport, MissingAndUnreadableFilesAreErrors) {
  Result<TriangleMesh> missing = LoadMeshFile((dir_ / "nope.obj").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  Result<TriangleMesh> junk = LoadMeshFile(Write("junk.ply", "ply\nformat nonsense\n"));
  ASSERT_FALSE(junk.ok());
  EXPECT_EQ(junk.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(junk.status().message().find("junk.ply"), std::string::npos);
}

// A mesh placed in a world shows up in the slice where the pose puts it.
TEST_F(MeshImport, PosedMeshInWorldSlice) {
  Write("cube.obj", Obj());
  const std::string world_path = Write("w.yaml",
                                       "version: 1\n"
                                       "furniture:\n"
                                       "  - {shape: mesh, mesh: cube.obj, scale: 2, pose: [5, 1, 0.7853981633974483]}\n");
  Result<World> w = LoadWorldFile(world_path);
  ASSERT_TRUE(w.ok()) << w.status().message();
  const std::vector<Segment2> segs = SliceAtHeight(*w, 0.5);
  ASSERT_EQ(segs.size(), 8u);  // two triangles per side face
  // The cube's origin corner sits at (5, 1); rotated 45 degrees, its far
  // corner (2, 2) lands at (5, 1 + 2 sqrt 2).
  double ymax = -1e9, ymin = 1e9;
  for (const Segment2& s : segs) {
    ymax = std::max({ymax, s.a.y, s.b.y});
    ymin = std::min({ymin, s.a.y, s.b.y});
    // Outward normal (b - a rotated -90 deg) points away from the centre.
    const double cx = 5, cy = 1 + std::sqrt(2.0);
    const double nx = s.b.y - s.a.y, ny = -(s.b.x - s.a.x);
    EXPECT_GT(nx * (0.5 * (s.a.x + s.b.x) - cx) + ny * (0.5 * (s.a.y + s.b.y) - cy), 0);
  }
  EXPECT_NEAR(ymin, 1.0, 1e-5);
  EXPECT_NEAR(ymax, 1.0 + 2 * std::sqrt(2.0), 1e-5);
}

}  // namespace
}  // namespace omnimerge::worlds
