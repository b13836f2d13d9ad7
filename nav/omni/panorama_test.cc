#include "nav/omni/panorama.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace omnimerge::nav {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// A raw image painted from the mirror model's forward direction (PixelRay):
// red where the base azimuth is in [20, 40] deg, green above the horizon
// elsewhere, blue below.
OmniImage PaintedImage(const MirrorCalibration& c, int w, int h) {
  auto model = MirrorModel::Create(c);
  OM_CHECK(model.ok());
  OmniImage img;
  img.calibration = c;
  img.width = w;
  img.height = h;
  img.channels = 3;
  img.pixels.assign(static_cast<size_t>(w) * h * 3, 0);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (!model->InRing(i, j)) continue;
      const MirrorRay ray = model->PixelRay(i, j);
      const double psi = NormalizeAngle(std::atan2(ray.direction_K.y, ray.direction_K.x) -
                                        c.heading_offset_rad);
      const double el = std::atan2(ray.direction_K.z, std::hypot(ray.direction_K.x, ray.direction_K.y));
      uint8_t* p = &img.pixels[(static_cast<size_t>(j) * w + i) * 3];
      if (psi >= 20 * kDeg && psi <= 40 * kDeg) {
        p[0] = 255;
      } else if (el > 0) {
        p[1] = 255;
      } else {
        p[2] = 255;
      }
    }
  }
  return img;
}

TEST(Panorama, AzimuthAndElevationLandWhereTheConventionSays) {
  const int w = 640, h = 512;
  MirrorCalibration c = DefaultMirrorCalibration(w, h);
  c.heading_offset_rad = 1.0;  // the offset must be undone by the unwarper
  auto unwarper = PanoramaUnwarper::Create(c, w, h);
  ASSERT_TRUE(unwarper.ok()) << unwarper.status().message();
  auto pano = unwarper->Unwarp(PaintedImage(c, w, h));
  ASSERT_TRUE(pano.ok()) << pano.status().message();
  ASSERT_EQ(pano->width, 512);
  ASSERT_EQ(pano->height, 128);
  // The red band [20, 40] deg is at columns 256 - [40, 20] * 512 / 360.
  const int row = 64;
  int first = -1, last = -1;
  for (int col = 0; col < 512; ++col) {
    const uint8_t* p = &pano->pixels[(static_cast<size_t>(row) * 512 + col) * 3];
    if (p[0] > 128) {
      if (first < 0) first = col;
      last = col;
    }
  }
  EXPECT_NEAR(first, 256 - 40 * 512.0 / 360, 1.0);
  EXPECT_NEAR(last, 256 - 20 * 512.0 / 360, 1.0);
  EXPECT_NEAR(unwarper->ColumnOfBaseAzimuth(30 * kDeg), 256 - 30 * 512.0 / 360, 1e-9);
  // Green above the horizon row, blue below (away from the red band).
  const double horizon = unwarper->HorizonRow();
  int boundary = -1;
  for (int r = 0; r < 127; ++r) {
    const uint8_t* a = &pano->pixels[(static_cast<size_t>(r) * 512 + 400) * 3];
    const uint8_t* b = &pano->pixels[(static_cast<size_t>(r + 1) * 512 + 400) * 3];
    if (a[1] > a[2] && b[2] > b[1]) boundary = r;
  }
  EXPECT_NEAR(boundary + 0.5, horizon, 1.0);
  // The horizon of the default mirror: 28 deg of the ring's span lies above it.
  const double span = unwarper->ElevationOfRow(-0.5) - unwarper->ElevationOfRow(127.5);
  EXPECT_NEAR(horizon + 0.5, 128 * (28 * kDeg) / span, 1e-6);
}

TEST(Panorama, ColumnAndAzimuthAreInverse) {
  auto unwarper = PanoramaUnwarper::Create(DefaultMirrorCalibration(), 640, 512);
  ASSERT_TRUE(unwarper.ok());
  for (double c : {0.0, 10.5, 128.0, 256.0, 300.25, 511.0}) {
    EXPECT_NEAR(unwarper->ColumnOfBaseAzimuth(unwarper->BaseAzimuthOfColumn(c)), c, 1e-9);
  }
  EXPECT_NEAR(unwarper->BaseAzimuthOfColumn(128), 90 * kDeg, 1e-12);  // robot's left
  EXPECT_NEAR(unwarper->BaseAzimuthOfColumn(256), 0, 1e-12);         // heading
}

TEST(Panorama, GreyOptionGivesOneChannel) {
  const MirrorCalibration c = DefaultMirrorCalibration(160, 128);
  auto unwarper = PanoramaUnwarper::Create(c, 160, 128, {.width = 128, .height = 32, .grey = true});
  ASSERT_TRUE(unwarper.ok());
  auto pano = unwarper->Unwarp(PaintedImage(c, 160, 128));
  ASSERT_TRUE(pano.ok());
  EXPECT_EQ(pano->channels, 1);
  EXPECT_EQ(pano->pixels.size(), 128u * 32u);
}

TEST(Panorama, BadImagesGiveClearErrors) {
  const MirrorCalibration c = DefaultMirrorCalibration(160, 128);
  auto unwarper = PanoramaUnwarper::Create(c, 160, 128);
  ASSERT_TRUE(unwarper.ok());
  OmniImage img = PaintedImage(c, 160, 128);
  OmniImage truncated = img;
  truncated.pixels.resize(100);
  EXPECT_NE(unwarper->Unwarp(truncated).status().message().find("bytes"), std::string::npos);
  OmniImage two = img;
  two.channels = 2;
  EXPECT_FALSE(unwarper->Unwarp(two).ok());
  OmniImage other = img;
  other.calibration.alpha = 4;
  EXPECT_NE(unwarper->Unwarp(other).status().message().find("calibration"), std::string::npos);
  auto big = PanoramaUnwarper::Create(DefaultMirrorCalibration(320, 256), 320, 256);
  ASSERT_TRUE(big.ok());
  OmniImage wrong_size = PaintedImage(DefaultMirrorCalibration(320, 256), 320, 256);
  wrong_size.calibration = c;
  EXPECT_FALSE(unwarper->Unwarp(wrong_size).ok());
  MirrorCalibration bad = c;
  bad.alpha = -1;
  EXPECT_FALSE(PanoramaUnwarper::Create(bad, 160, 128).ok());
  EXPECT_FALSE(PanoramaUnwarper::Create(c, 160, 128, {.width = 0}).ok());
}

}  // namespace
}  // namespace omnimerge::nav
