// Procedural textures: deterministic, seamless when tiled, seed-dependent.
#include "worlds/texture.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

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
  // Cells with u and v on the same side of 0.5 take colour 1. Row 0 is
  // v = 0: pixel (0, 0) has u, v < 0.5 (colour 1), pixel (15, 0) has
  // u > 0.5 > v (colour 2), pixel (15, 15) has u, v > 0.5 (colour 1).
  EXPECT_NEAR(t.At(0, 0).r, 0.9, 0.01);
  EXPECT_NEAR(t.At(15, 0).r, 0.1, 0.01);
  EXPECT_NEAR(t.At(15, 15).r, 0.9, 0.01);
  EXPECT_FALSE(MakeTexture(Mat("checker", 0), 2).ok());
}

// An image file is read with its top row at v = 1 (the last row of bytes).
TEST(Texture, ImageFileTopRowIsVOne) {
  const std::string dir = std::filesystem::temp_directory_path() / ("omnimerge-tex-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  cv::Mat img(2, 3, CV_8UC3, cv::Scalar(255, 0, 0));           // BGR blue everywhere
  img.row(0).setTo(cv::Scalar(0, 0, 255));                      // top row red
  ASSERT_TRUE(cv::imwrite(dir + "/t.png", img));
  Material m = Mat("image", 0);
  m.image = "t.png";
  Result<TextureImage> t = MakeTexture(m, 256, dir);
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->width, 3);
  EXPECT_EQ(t->height, 2);
  EXPECT_NEAR(t->At(0, 1).r, 1.0, 1e-9);  // last row of bytes = top of the picture = red
  EXPECT_NEAR(t->At(0, 0).b, 1.0, 1e-9);  // first row = bottom = blue
}

TEST(Texture, MissingImageIsAnError) {
  Material m = Mat("image", 0);
  m.image = "/nonexistent/texture.png";
  EXPECT_FALSE(MakeTexture(m).ok());
}

}  // namespace
}  // namespace omnimerge::worlds
