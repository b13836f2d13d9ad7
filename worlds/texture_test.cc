// Procedural textures: deterministic, seamless when tiled, seed-dependent.
#include "worlds/texture.h"

#include <gtest/gtest.h>

#include <cmath>

namespace omnimerge::worlds {
namespace {

Material Mat(const std::string& pattern, uint64_t seed) {
  Material m;
  m.name = pattern;
  m.pattern = pattern;
  m.color = {0.9, 0.7, 0.3};
  m.color2 = {0.1, 0.2, 0.5};
  m.seed = seed;
  return m;
}

// Mean absolute difference (0..255) between two columns x0 and x1.
double ColumnDiff(const TextureImage& t, int x0, int x1) {
  double d = 0;
  for (int y = 0; y < t.height; ++y) {
    for (int c = 0; c < 3; ++c) {
      d += std::abs(t.rgb[(y * t.width + x0) * 3 + c] - t.rgb[(y * t.width + x1) * 3 + c]);
    }
  }
  return d / (3.0 * t.height);
}

TEST(Texture, DeterministicAndSeedDependent) {
  for (const char* p : {"noise", "wood", "bricks"}) {
    const TextureImage a = *MakeTexture(Mat(p, 7), 64), b = *MakeTexture(Mat(p, 7), 64);
    const TextureImage c = *MakeTexture(Mat(p, 8), 64);
    EXPECT_EQ(a.rgb, b.rgb) << p;
    EXPECT_NE(a.rgb, c.rgb) << p;
  }
}

// Tiling: the seam between the last and first column is no larger than the
// largest step between neighbouring columns inside the image.
TEST(Texture, NoiseAndWoodTileSeamlessly) {
  for (const char* p : {"noise", "wood"}) {
    const TextureImage t = *MakeTexture(Mat(p, 3), 128);
    double inner = 0;
    for (int x = 0; x + 1 < t.width; ++x) inner = std::max(inner, ColumnDiff(t, x, x + 1));
    EXPECT_LE(ColumnDiff(t, t.width - 1, 0), inner + 1e-9) << p;
  }
}

TEST(Texture, CheckerHasBothColours) {
  const TextureImage t = *MakeTexture(Mat("checker", 0), 16);
  const Color tl = t.At(0, 0), tr = t.At(15, 0);
  // Cells with u and v on the same side of 0.5 take colour 1: the top-right
  // (u, v > 0.5); the top-left (u < 0.5 < v) takes colour 2.
  EXPECT_NEAR(tr.r, 0.9, 0.01);
  EXPECT_NEAR(tl.r, 0.1, 0.01);
  EXPECT_FALSE(MakeTexture(Mat("checker", 0), 2).ok());
}

TEST(Texture, MissingImageIsAnError) {
  Material m = Mat("image", 0);
  m.image = "/nonexistent/texture.png";
  EXPECT_FALSE(MakeTexture(m).ok());
}

}  // namespace
}  // namespace omnimerge::worlds
