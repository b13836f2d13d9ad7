// The simulated catadioptric camera (render/) through the navigation side's
// unwarping (nav/omni): rotation equivariance of the panorama and wall
// colours at the columns the geometry predicts.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nav/omni/panorama.h"
#include "render/omni_camera.h"
#include "render/test_scenes.h"
#include "render/world_scene.h"
#include "worlds/world_loader.h"

namespace omnimerge {
namespace {

constexpr double kPi = std::numbers::pi;

std::shared_ptr<render::EglContext> Context() {
  static std::shared_ptr<render::EglContext> ctx = [] {
    auto made = render::EglContext::Create();
    if (!made.ok()) {
      ADD_FAILURE() << made.status().message();
      return std::shared_ptr<render::EglContext>();
    }
    return std::shared_ptr<render::EglContext>(std::move(made).value());
  }();
  return ctx;
}

render::OmniCameraOptions Small() {
  render::OmniCameraOptions o;
  o.width_px = 320;
  o.height_px = 256;
  o.heading_offset_rad = -0.8;  // the unwarper must undo it
  return o;
}

nav::Panorama Unwarp(const OmniImage& img, const nav::PanoramaOptions& po = {}) {
  auto u = nav::PanoramaUnwarper::Create(img.calibration, img.width, img.height, po);
  OM_CHECK(u.ok());
  auto p = u->Unwarp(img);
  OM_CHECK(p.ok());
  return std::move(p).value();
}

// Column shift s (sub-column, parabolic peak) maximising the circular
// correlation sum_r,c a(r, c - s) b(r, c) of the zero-mean grey panoramas.
double EstimateShift(const nav::Panorama& a, const nav::Panorama& b) {
  const int w = a.width, h = a.height;
  auto grey = [&](const nav::Panorama& p) {
    std::vector<double> g(static_cast<size_t>(w) * h);
    double mean = 0;
    for (size_t i = 0; i < g.size(); ++i) {
      g[i] = p.pixels[i * 3] + p.pixels[i * 3 + 1] + p.pixels[i * 3 + 2];
      mean += g[i];
    }
    mean /= g.size();
    for (double& v : g) v -= mean;
    return g;
  };
  const std::vector<double> ga = grey(a), gb = grey(b);
  std::vector<double> score(w, 0);
  for (int s = 0; s < w; ++s) {
    double sum = 0;
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) sum += ga[r * w + ((c - s) % w + w) % w] * gb[r * w + c];
    }
    score[s] = sum;
  }
  const int best = static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
  const double l = score[(best + w - 1) % w], m = score[best], rr = score[(best + 1) % w];
  const double denom = l - 2 * m + rr;
  return best + (denom < 0 ? 0.5 * (l - rr) / denom : 0.0);
}

TEST(RenderPanorama, TurningInPlaceShiftsThePanoramaByTheTurn) {
  auto cam = render::OmniCamera::Create(render::TexturedBoxRoom(), Small(), Context());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  const Pose2 X0{0.4, 0.3, 0.2};
  auto a = (*cam)->Capture(X0, Time());
  ASSERT_TRUE(a.ok());
  const nav::Panorama pa = Unwarp(*a);
  for (double deg : {90.0, 10.0}) {
    auto b = (*cam)->Capture({X0.x, X0.y, X0.theta + deg * kPi / 180}, Time());
    ASSERT_TRUE(b.ok());
    const double shift = EstimateShift(pa, Unwarp(*b));
    const double expected = deg / 360 * 512;  // 128 and 14.22 columns
    std::printf("turn %.0f deg: panorama shift %.3f columns (expected %.3f)\n", deg, shift, expected);
    EXPECT_NEAR(shift, expected, 1.0) << deg << " deg";
  }
}

TEST(RenderPanorama, BoxRoomWallsAtPredictedColumns) {
  auto cam = render::OmniCamera::Create(render::ColouredBoxRoom(), Small(), Context());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  const Pose2 X_WB{-0.5, 0.6, 2.2};
  auto img = (*cam)->Capture(X_WB, Time());
  ASSERT_TRUE(img.ok());
  auto unwarper = nav::PanoramaUnwarper::Create(img->calibration, img->width, img->height);
  ASSERT_TRUE(unwarper.ok());
  auto pano = unwarper->Unwarp(*img);
  ASSERT_TRUE(pano.ok());
  const Point2 corners[4] = {{3, -1.5}, {3, 2.5}, {-2, 2.5}, {-2, -1.5}};  // SE, NE, NW, SW
  const render::Vec3f colors[4] = {render::kEastColor, render::kNorthColor, render::kWestColor,
                                   render::kSouthColor};
  auto column_of = [&](const Point2& p_W) {
    const Point2 p_B = X_WB.Inverse() * p_W;
    return unwarper->ColumnOfBaseAzimuth(std::atan2(p_B.y, p_B.x));
  };
  const int row = static_cast<int>(std::lround(unwarper->HorizonRow()));
  auto wall_at = [&](int col) {
    const uint8_t* p = &pano->pixels[(static_cast<size_t>(row) * 512 + ((col % 512) + 512) % 512) * 3];
    for (int w = 0; w < 4; ++w) {
      bool match = true;
      for (int k = 0; k < 3; ++k) match &= (colors[w][k] > 0.5f) ? p[k] > 60 : p[k] < 15;
      if (match) return w;
    }
    return -1;
  };
  for (int w = 0; w < 4; ++w) {
    // Counter-clockwise azimuth runs to decreasing columns: wall w spans from
    // its first corner's column down to the next corner's.
    const double c_start = column_of(corners[w]);
    double c_end = column_of(corners[(w + 1) % 4]);
    if (c_end > c_start) c_end -= 512;
    int inside = 0;
    for (int c = static_cast<int>(std::ceil(c_end + 1.5)); c <= c_start - 1.5; ++c, ++inside) {
      EXPECT_EQ(wall_at(c), w) << "column " << c << " of wall " << w;
    }
    EXPECT_GT(inside, 30);
    // The corner where wall w-1 turns into wall w, found in the image.
    const int prev = (w + 3) % 4;
    double found = -1;
    for (int c = static_cast<int>(c_start) - 4; c <= static_cast<int>(c_start) + 4; ++c) {
      if (wall_at(c) == w && wall_at(c + 1) != w && wall_at(c + 2) == prev) found = c + 1;
      if (wall_at(c) == w && wall_at(c + 1) == prev) found = c + 0.5;
    }
    ASSERT_GE(found, 0) << "no corner between walls " << prev << " and " << w;
    EXPECT_NEAR(found, c_start, 1.0) << "corner of walls " << prev << " and " << w;
  }
}

TEST(RenderPanorama, BuiltInWorldRendersThroughTheAdapter) {
  const std::vector<std::string> names = worlds::BuiltinWorldNames();
  ASSERT_FALSE(names.empty());
  auto world = worlds::LoadWorld(names.front());
  ASSERT_TRUE(world.ok()) << world.status().message();
  auto scene = render::SceneFromWorld(*world, {.texture_px = 64});
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  EXPECT_GT(scene->mesh.triangles.size(), 10u);
  auto cam = render::OmniCamera::Create(*scene, Small(), Context());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  Pose2 start{};
  if (!world->start_poses.empty()) start = world->start_poses.front().X_WB;
  auto img = (*cam)->Capture(start, Time());
  ASSERT_TRUE(img.ok());
  const nav::Panorama pano = Unwarp(*img);
  // A textured world is not one flat colour: the panorama varies.
  int lo = 255, hi = 0;
  for (uint8_t v : pano.pixels) {
    lo = std::min<int>(lo, v);
    hi = std::max<int>(hi, v);
  }
  EXPECT_GT(hi - lo, 40);
}

}  // namespace
}  // namespace omnimerge
