// The built-in worlds: they load, the floor is connected as in seed 000
// (high-voltage lab unreachable), its two junctions look alike to the laser
// but not to the camera, and the corridor is featureless.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "worlds/generator.h"
#include "worlds/texture.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge::worlds {
namespace {

double Ray(const std::vector<Segment2>& segs, Point2 p, double a, int32_t* material = nullptr) {
  const double dx = std::cos(a), dy = std::sin(a);
  double best = INFINITY;
  for (const Segment2& s : segs) {
    const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
    const double den = dx * ey - dy * ex;
    if (std::abs(den) < 1e-15) continue;
    const double wx = s.a.x - p.x, wy = s.a.y - p.y;
    const double t = (wx * ey - wy * ex) / den, u = (wx * dy - wy * dx) / den;
    if (t > 0 && u >= 0 && u <= 1 && t < best) {
      best = t;
      if (material) *material = s.material;
    }
  }
  return best;
}

TEST(BuiltinWorlds, AllLoadAndMesh) {
  const std::vector<std::string> names = BuiltinWorldNames();
  for (const char* n : {"box", "corridor", "floor"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  for (const std::string& n : names) {
    Result<World> w = LoadWorld(n);
    ASSERT_TRUE(w.ok()) << n << ": " << w.status().message();
    EXPECT_FALSE(w->start_poses.empty()) << n;
    EXPECT_FALSE(w->regions.empty()) << n;
    const TriangleMesh m = BuildWorldMesh(*w);
    EXPECT_TRUE(m.IsConsistent()) << n;
    for (int32_t mat : m.triangle_material) {
      ASSERT_GE(mat, 0);
      ASSERT_LT(mat, static_cast<int32_t>(w->materials.size()));
    }
  }
}

// Writing a world and reading it back gives the same world, meshes included.
TEST(BuiltinWorlds, YamlRoundTrip) {
  for (const std::string& n : BuiltinWorldNames()) {
    Result<World> w = LoadWorld(n);
    ASSERT_TRUE(w.ok()) << n << ": " << w.status().message();
    const std::string yaml = WorldToYaml(*w);
    Result<World> back = ParseWorld(yaml, w->source_path);
    ASSERT_TRUE(back.ok()) << n << ": " << back.status().message();
    EXPECT_EQ(WorldToYaml(*back), yaml) << n;
    EXPECT_EQ(BuildWorldMesh(*back).NumTriangles(), BuildWorldMesh(*w).NumTriangles()) << n;
  }
}

TEST(FloorWorld, SeedRoomsAndStartPoses) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  for (const char* r : {"lab G15", "lab G10", "room G13", "high-voltage lab", "corridor"}) {
    EXPECT_NE(w->FindRegion(r), nullptr) << r;
  }
  // A start pose in each lab lies in that lab's region.
  for (const auto& [pose, region] : {std::pair{"g15", "lab G15"}, {"g10", "lab G10"},
                                     {"g13", "room G13"}, {"high-voltage lab", "high-voltage lab"}}) {
    const NamedPose* p = w->FindStartPose(pose);
    ASSERT_NE(p, nullptr) << pose;
    const Region* in = w->RegionAt({p->X_WB.x, p->X_WB.y});
    ASSERT_NE(in, nullptr) << pose;
    EXPECT_EQ(in->name, region);
  }
}

TEST(FloorWorld, HighVoltageLabIsUnreachable) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const NamedPose* g10 = w->FindStartPose("g10");
  ASSERT_NE(g10, nullptr);
  const std::vector<std::string> reached = ReachableRegions(*w, {g10->X_WB.x, g10->X_WB.y}, 0.3);
  for (const Region& r : w->regions) {
    const bool got = std::find(reached.begin(), reached.end(), r.name) != reached.end();
    EXPECT_EQ(got, r.name != "high-voltage lab") << r.name;
  }
}

// The 2D slice and the cut of the 3D mesh give the same first hits in the
// furnished floor (doors, lintels, tables, cylinders, a mesh chair), at the
// laser height and above the door openings.
TEST(FloorWorld, SliceAgreesWithMeshCut) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const TriangleMesh mesh = BuildWorldMesh(*w);
  for (double z : {0.3, 0.8, 2.2}) {
    const std::vector<Segment2> a = SliceAtHeight(*w, z), b = SliceMesh(mesh, z);
    for (const char* pose : {"g15", "g10", "corridor", "junction A", "g13"}) {
      const NamedPose* p = w->FindStartPose(pose);
      ASSERT_NE(p, nullptr);
      for (int i = 0; i < 360; ++i) {
        const double ang = (i + 0.37) * M_PI / 180;
        const double ra = Ray(a, {p->X_WB.x, p->X_WB.y}, ang), rb = Ray(b, {p->X_WB.x, p->X_WB.y}, ang);
        if (std::isinf(ra) || std::isinf(rb)) {
          EXPECT_EQ(std::isinf(ra), std::isinf(rb)) << pose << " z " << z << " beam " << i;
        } else {
          EXPECT_NEAR(ra, rb, 1e-4) << pose << " z " << z << " beam " << i;  // float mesh
        }
      }
    }
  }
}

// Perceptual aliasing: from the two junction poses, every laser-plane ray
// shorter than 3 m has the same length, while the surfaces hit carry
// different materials with different textures.
TEST(FloorWorld, JunctionsAlikeInGeometryNotInTexture) {
  Result<World> w = LoadWorld("floor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const std::vector<Segment2> segs = SliceAtHeight(*w, 0.3);
  const NamedPose* a = w->FindStartPose("junction A");
  const NamedPose* b = w->FindStartPose("junction B");
  ASSERT_TRUE(a && b);
  int compared = 0, differ = 0;
  for (int i = 0; i < 720; ++i) {
    const double ang = (i + 0.5) * M_PI / 360;  // off the exact corner diagonals
    int32_t ma = -1, mb = -1;
    const double ra = Ray(segs, {a->X_WB.x, a->X_WB.y}, ang, &ma);
    const double rb = Ray(segs, {b->X_WB.x, b->X_WB.y}, ang, &mb);
    if (std::min(ra, rb) > 3.0) continue;
    ++compared;
    EXPECT_NEAR(ra, rb, 1e-9) << "beam " << i;
    if (ma != mb) ++differ;
  }
  EXPECT_GT(compared, 400);
  EXPECT_GT(differ, compared / 2);
  // The side corridor walls look different to a camera.
  const TextureImage ta = *MakeWorldTexture(*w, w->MaterialIndex("bricks_red"), 64);
  const TextureImage tb = *MakeWorldTexture(*w, w->MaterialIndex("stripes_blue"), 64);
  double diff = 0;
  for (size_t i = 0; i < ta.rgb.size(); ++i) diff += std::abs(ta.rgb[i] - tb.rgb[i]);
  EXPECT_GT(diff / ta.rgb.size(), 40.0);  // mean absolute difference, of 255
}

// A long featureless corridor: scans 10 m apart along it are identical.
TEST(CorridorWorld, Featureless) {
  Result<World> w = LoadWorld("corridor");
  ASSERT_TRUE(w.ok()) << w.status().message();
  const std::vector<Segment2> segs = SliceAtHeight(*w, 0.3);
  for (int i = 0; i < 360; ++i) {
    const double ang = (i + 0.5) * M_PI / 180;
    const double r1 = Ray(segs, {15, 1}, ang), r2 = Ray(segs, {25, 1}, ang);
    if (std::min(r1, r2) < 4.0) {
      EXPECT_NEAR(r1, r2, 1e-9) << i;
    }
  }
}

}  // namespace
}  // namespace omnimerge::worlds
