#include "render/omni_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "render/ray_tracer.h"
#include "render/test_scenes.h"

namespace omnimerge::render {
namespace {

constexpr double kPi = std::numbers::pi;

// One EGL context for the whole test program (contexts are cheap to share).
std::shared_ptr<EglContext> SharedContext() {
  static std::shared_ptr<EglContext> ctx = [] {
    auto made = EglContext::Create();
    if (!made.ok()) {
      ADD_FAILURE() << made.status().message();
      return std::shared_ptr<EglContext>();
    }
    return std::shared_ptr<EglContext>(std::move(made).value());
  }();
  return ctx;
}

OmniCameraOptions SmallOptions() {
  OmniCameraOptions o;
  o.width_px = 320;
  o.height_px = 256;
  return o;
}

const uint8_t* Pixel(const OmniImage& img, int i, int j) {
  return &img.pixels[(static_cast<size_t>(j) * img.width + i) * 3];
}

TEST(EglContext, HeadlessContextReportsItsRenderer) {
  auto ctx = SharedContext();
  ASSERT_TRUE(ctx);
  EXPECT_FALSE(ctx->renderer().empty());
  EXPECT_NE(ctx->version().find("OpenGL ES 3"), std::string::npos) << ctx->version();
  // Asking only for a GPU either gets one or says clearly why not.
  auto gpu = EglContext::Create({.kind = "gpu"});
  if (gpu.ok()) {
    EXPECT_FALSE((*gpu)->is_software()) << (*gpu)->renderer();
  } else {
    EXPECT_EQ(gpu.status().code(), StatusCode::kUnavailable);
    EXPECT_NE(gpu.status().message().find("EGL"), std::string::npos) << gpu.status().message();
  }
  EXPECT_FALSE(EglContext::Create({.kind = "x11"}).ok());
}

// The cube-map image against the exact per-pixel ray trace. The bound is the
// first-order effect of what the cube map changes, per pixel x:
//   |I_gl - I_ref| <= G(x) * delta_px(x) + 1 DN
// G(x): the largest difference between the reference pixel and its 8
// neighbours (DN per pixel of displacement); delta_px: the angular error
// times the pixels per radian J(x) = max(f sec^2(theta) / alpha, rho / sin(phi));
// angular error = 1/N (half a texel of an N-px cube face, at most) + parallax
// |z_cross(theta) - z_c| sin(phi) / D(x) (the ray's axis crossing against the
// single viewpoint, at hit distance D); 1 DN = the two 8-bit roundings.
TEST(OmniCamera, CubeMapAgreesWithExactRayTracing) {
  const Scene scene = TexturedBoxRoom();
  OmniCameraOptions o = SmallOptions();
  o.mipmaps = false;  // the reference samples texture level 0
  auto cam = OmniCamera::Create(scene, o, SharedContext());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  const Pose2 X_WB{0.4, 0.3, 0.7};
  auto gl = (*cam)->Capture(X_WB, Time());
  auto ref = (*cam)->CaptureReference(X_WB, Time());
  ASSERT_TRUE(gl.ok() && ref.ok());
  auto tracer = RayTracer::Create(scene, o.lighting);
  ASSERT_TRUE(tracer.ok());
  const MirrorModel& m = (*cam)->model();
  const MirrorCalibration& c = m.calibration();
  const double zc = (*cam)->viewpoint_height_K_m();
  const double yaw = X_WB.theta - c.heading_offset_rad;
  const float pin_z = static_cast<float>(o.mirror_height_m - o.r0_m);
  double sum_diff = 0, sum_bound = 0;
  int64_t n = 0;
  for (int j = 1; j + 1 < ref->height; ++j) {
    for (int i = 1; i + 1 < ref->width; ++i) {
      if (!m.InRing(i, j)) continue;
      // Skip the ring's rim, where the reference and GL masks are the same
      // but the neighbourhood leaves the ring.
      bool interior = true;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) interior &= m.InRing(i + di, j + dj);
      if (!interior) continue;
      const MirrorRay ray = m.PixelRay(i, j);
      const Vec3f origin{static_cast<float>(X_WB.x + std::cos(yaw) * ray.origin_K.x - std::sin(yaw) * ray.origin_K.y),
                         static_cast<float>(X_WB.y + std::sin(yaw) * ray.origin_K.x + std::cos(yaw) * ray.origin_K.y),
                         static_cast<float>(pin_z + ray.origin_K.z)};
      const Vec3f dir{static_cast<float>(std::cos(yaw) * ray.direction_K.x - std::sin(yaw) * ray.direction_K.y),
                      static_cast<float>(std::sin(yaw) * ray.direction_K.x + std::cos(yaw) * ray.direction_K.y),
                      static_cast<float>(ray.direction_K.z)};
      RayTracer::Hit hit;
      ASSERT_TRUE(tracer->Intersect(origin, dir, &hit));  // closed room
      const double rho = std::hypot(i - c.center_u_px, j - c.center_v_px);
      const double J = std::max(c.focal_px / std::pow(std::cos(ray.theta), 2) / c.alpha,
                                rho / std::sin(ray.phi));
      const double angle = 1.0 / o.cube_face_px +
                           std::fabs(m.AxisCrossingHeight(ray.theta) - zc) * std::sin(ray.phi) / hit.t;
      for (int k = 0; k < 3; ++k) {
        int g = 0;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
            g = std::max(g, std::abs(Pixel(*ref, i + di, j + dj)[k] - Pixel(*ref, i, j)[k]));
        sum_diff += std::abs(Pixel(*gl, i, j)[k] - Pixel(*ref, i, j)[k]);
        sum_bound += g * angle * J + 1.0;
        ++n;
      }
    }
  }
  ASSERT_GT(n, 10000);
  const double mad = sum_diff / n, bound = sum_bound / n;
  RecordProperty("mean_abs_diff_dn", std::to_string(mad));
  RecordProperty("bound_dn", std::to_string(bound));
  std::printf("cube map vs ray trace: mean |diff| %.3f DN, derived bound %.3f DN (%s)\n", mad, bound,
              (*cam)->renderer().c_str());
  EXPECT_LT(mad, bound);
  EXPECT_GT(mad, 0.0);  // two different renderers: identical images would mean one ran twice
}

// Each wall's colour appears at the raw-image azimuths its corners bound. A
// vertical edge images along a radial line at exactly its base-frame azimuth:
// every reflected ray lies in a vertical plane through the mirror axis.
TEST(OmniCamera, BoxRoomWallColoursAtPredictedAzimuths) {
  OmniCameraOptions o = SmallOptions();
  o.heading_offset_rad = 0.3;
  auto cam = OmniCamera::Create(ColouredBoxRoom(), o, SharedContext());
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  const Pose2 X_WB{0.5, 0.25, -0.6};
  auto img = (*cam)->Capture(X_WB, Time());
  ASSERT_TRUE(img.ok());
  const MirrorModel& m = (*cam)->model();
  const Point2 corners[4] = {{3, -1.5}, {3, 2.5}, {-2, 2.5}, {-2, -1.5}};  // SE, NE, NW, SW
  const Vec3f colors[4] = {kEastColor, kNorthColor, kWestColor, kSouthColor};
  auto azimuth_B = [&](const Point2& p_W) {
    const Point2 p_B = X_WB.Inverse() * p_W;
    return std::atan2(p_B.y, p_B.x);
  };
  for (int w = 0; w < 4; ++w) {
    const double a0 = azimuth_B(corners[w]);
    const double span = NormalizeAngle(azimuth_B(corners[(w + 1) % 4]) - a0);
    ASSERT_GT(span, 0);
    int checked = 0;
    for (double f = 0.05; f < 0.96; f += 0.05) {
      const double psi = a0 + f * span;
      for (double el : {-0.1, 0.0, 0.2}) {  // walls, not floor or ceiling, in this room
        double u, v;
        m.PixelFromDirection(psi, el, &u, &v);
        const uint8_t* p = Pixel(*img, static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
        for (int k = 0; k < 3; ++k) {
          if (colors[w][k] > 0.5f) {
            EXPECT_GT(p[k], 60) << "wall " << w << " psi " << psi << " el " << el;
          } else {
            EXPECT_LT(p[k], 10) << "wall " << w << " psi " << psi << " el " << el;
          }
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 40);
  }
}

TEST(OmniCamera, PixelsOutsideTheRingAreBlackAndTheImageIsStamped) {
  OmniCameraOptions o = SmallOptions();
  auto cam = OmniCamera::Create(ColouredBoxRoom(), o, SharedContext());
  ASSERT_TRUE(cam.ok());
  auto img = (*cam)->Capture({0, 0, 0}, Time::FromSeconds(2.5));
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->stamp, Time::FromSeconds(2.5));
  EXPECT_EQ(img->calibration, (*cam)->calibration());
  EXPECT_EQ(img->width, 320);
  EXPECT_EQ(img->channels, 3);
  const MirrorModel& m = (*cam)->model();
  int64_t inside_lit = 0, outside_lit = 0;
  for (int j = 0; j < img->height; ++j) {
    for (int i = 0; i < img->width; ++i) {
      const uint8_t* p = Pixel(*img, i, j);
      const bool lit = p[0] + p[1] + p[2] > 0;
      (m.InRing(i, j) ? inside_lit : outside_lit) += lit ? 1 : 0;
    }
  }
  EXPECT_EQ(outside_lit, 0);
  EXPECT_GT(inside_lit, 20000);
  // The same pose twice gives the same bytes (no state leaks between captures).
  auto again = (*cam)->Capture({0, 0, 0}, Time::FromSeconds(2.5));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->pixels, img->pixels);
}

double MeanInRing(const OmniImage& img, const MirrorModel& m, int channel) {
  double sum = 0;
  int64_t n = 0;
  for (int j = 0; j < img.height; ++j)
    for (int i = 0; i < img.width; ++i)
      if (m.InRing(i, j)) {
        sum += Pixel(img, i, j)[channel];
        ++n;
      }
  return sum / n;
}

TEST(OmniCamera, LightingOptionsChangeBrightnessAndColour) {
  const Scene scene = ColouredBoxRoom();
  OmniCameraOptions o = SmallOptions();
  o.lighting.exposure = 0.5;  // nothing saturates: values scale linearly
  auto base = OmniCamera::Create(scene, o, SharedContext());
  ASSERT_TRUE(base.ok());
  const MirrorModel& m = (*base)->model();
  auto a = (*base)->Capture({0, 0, 0.2}, Time());
  ASSERT_TRUE(a.ok());

  OmniCameraOptions bright = o;
  bright.lighting.exposure = 0.25;
  auto half = OmniCamera::Create(scene, bright, SharedContext());
  ASSERT_TRUE(half.ok());
  auto b = (*half)->Capture({0, 0, 0.2}, Time());
  ASSERT_TRUE(b.ok());
  for (int k = 0; k < 3; ++k) {
    // Half the exposure halves every value, up to one 8-bit rounding per step.
    EXPECT_NEAR(MeanInRing(*b, m, k), MeanInRing(*a, m, k) / 2, 1.0) << "channel " << k;
  }

  OmniCameraOptions dark = o;
  dark.lighting.lamps_off = true;
  auto off = OmniCamera::Create(scene, dark, SharedContext());
  ASSERT_TRUE(off.ok());
  auto d = (*off)->Capture({0, 0, 0.2}, Time());
  ASSERT_TRUE(d.ok());
  // Ambient 0.6 of the 0.6 + lamp light remains: darker, but not black.
  EXPECT_LT(MeanInRing(*d, m, 0), MeanInRing(*a, m, 0) * 0.95);
  EXPECT_GT(MeanInRing(*d, m, 0), MeanInRing(*a, m, 0) * 0.4);

  OmniCameraOptions red = o;
  red.lighting.tint = {1, 0, 0};
  auto tinted = OmniCamera::Create(scene, red, SharedContext());
  ASSERT_TRUE(tinted.ok());
  auto t = (*tinted)->Capture({0, 0, 0.2}, Time());
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(MeanInRing(*t, m, 0), MeanInRing(*a, m, 0), 0.5);
  EXPECT_EQ(MeanInRing(*t, m, 1), 0.0);
  EXPECT_EQ(MeanInRing(*t, m, 2), 0.0);
}

TEST(OmniCamera, SensorNoiseIsSeededWithTheConfiguredSigma) {
  const Scene scene = ColouredBoxRoom();
  OmniCameraOptions o = SmallOptions();
  o.lighting.exposure = 0.5;
  auto clean_cam = OmniCamera::Create(scene, o, SharedContext());
  ASSERT_TRUE(clean_cam.ok());
  auto clean = (*clean_cam)->Capture({0, 0, 0}, Time());
  o.noise_sigma = 4.0;
  o.noise_seed = 7;
  auto cam1 = OmniCamera::Create(scene, o, SharedContext());
  auto cam2 = OmniCamera::Create(scene, o, SharedContext());
  ASSERT_TRUE(cam1.ok() && cam2.ok() && clean.ok());
  auto n1 = (*cam1)->Capture({0, 0, 0}, Time());
  auto n2 = (*cam2)->Capture({0, 0, 0}, Time());
  auto n1b = (*cam1)->Capture({0, 0, 0}, Time());
  ASSERT_TRUE(n1.ok() && n2.ok() && n1b.ok());
  EXPECT_EQ(n1->pixels, n2->pixels);   // same seed, same bytes
  EXPECT_NE(n1->pixels, n1b->pixels);  // the next capture draws new noise
  // Residual statistics over pixels far from 0 and 255 (no clipping): mean 0
  // and sd sigma, +-3 standard errors (sd of the sd ~ sigma / sqrt(2n)),
  // plus the 1/12 DN^2 of 8-bit rounding.
  double sum = 0, sum2 = 0;
  int64_t n = 0;
  for (size_t i = 0; i < clean->pixels.size(); ++i) {
    const int c = clean->pixels[i];
    if (c < 30 || c > 225) continue;
    const double r = static_cast<double>(n1->pixels[i]) - c;
    sum += r;
    sum2 += r * r;
    ++n;
  }
  ASSERT_GT(n, 20000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double expected_sd = std::sqrt(16.0 + 1.0 / 12);
  EXPECT_NEAR(mean, 0, 3 * 4.0 / std::sqrt(n) + 0.05);
  EXPECT_NEAR(sd, expected_sd, 3 * expected_sd / std::sqrt(2.0 * n) + 0.05);
}

TEST(OmniCamera, BlurSmoothsEdges) {
  const Scene scene = ColouredBoxRoom();
  OmniCameraOptions o = SmallOptions();
  auto sharp_cam = OmniCamera::Create(scene, o, SharedContext());
  o.blur_sigma_px = 2.0;
  auto blur_cam = OmniCamera::Create(scene, o, SharedContext());
  ASSERT_TRUE(sharp_cam.ok() && blur_cam.ok());
  auto sharp = (*sharp_cam)->Capture({0, 0, 0}, Time());
  auto blur = (*blur_cam)->Capture({0, 0, 0}, Time());
  ASSERT_TRUE(sharp.ok() && blur.ok());
  // Squared-gradient energy: a step of height h blurred over sigma px keeps
  // about h^2 / (2 sigma sqrt(pi)) of its h^2, i.e. 14% at sigma = 2.
  auto energy = [](const OmniImage& img) {
    double e = 0;
    for (int j = 0; j < img.height; ++j)
      for (int i = 1; i < img.width; ++i)
        for (int k = 0; k < 3; ++k) e += std::pow(Pixel(img, i, j)[k] - Pixel(img, i - 1, j)[k], 2);
    return e;
  };
  EXPECT_LT(energy(*blur), 0.5 * energy(*sharp));
}

TEST(OmniCamera, BadScenesAndMirrorsGiveClearErrors) {
  Scene missing = ColouredBoxRoom();
  missing.materials[0].texture = "bricks_that_are_not_there";
  auto r = OmniCamera::Create(missing, SmallOptions(), SharedContext());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_NE(r.status().message().find("bricks_that_are_not_there"), std::string::npos) << r.status().message();

  Scene no_normals = ColouredBoxRoom();
  no_normals.mesh.normals.clear();
  r = OmniCamera::Create(no_normals, SmallOptions(), SharedContext());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("normals"), std::string::npos) << r.status().message();

  Scene no_uvs = ColouredBoxRoom();
  no_uvs.mesh.uvs.pop_back();
  r = OmniCamera::Create(no_uvs, SmallOptions(), SharedContext());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("texture coordinates"), std::string::npos) << r.status().message();

  Scene bad_texture = ColouredBoxRoom();
  bad_texture.textures[0].rgb.resize(5);
  EXPECT_FALSE(OmniCamera::Create(bad_texture, SmallOptions(), SharedContext()).ok());

  for (double alpha : {0.0, -1.0}) {
    OmniCameraOptions o = SmallOptions();
    o.alpha = alpha;
    r = OmniCamera::Create(ColouredBoxRoom(), o, SharedContext());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("alpha"), std::string::npos) << r.status().message();
  }
  OmniCameraOptions o = SmallOptions();
  o.backend = "vulkan";
  EXPECT_FALSE(OmniCamera::Create(ColouredBoxRoom(), o, SharedContext()).ok());

  auto cam = OmniCamera::Create(ColouredBoxRoom(), SmallOptions(), SharedContext());
  ASSERT_TRUE(cam.ok());
  EXPECT_FALSE((*cam)->Capture({std::nan(""), 0, 0}, Time()).ok());
}

TEST(OmniCamera, RaytraceBackendNeedsNoEgl) {
  OmniCameraOptions o = SmallOptions();
  o.width_px = 160;
  o.height_px = 128;
  o.backend = "raytrace";
  auto cam = OmniCamera::Create(ColouredBoxRoom(), o);
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  EXPECT_EQ((*cam)->renderer(), "cpu ray tracer");
  auto img = (*cam)->Capture({0, 0, 0}, Time());
  ASSERT_TRUE(img.ok());
  EXPECT_GT(MeanInRing(*img, (*cam)->model(), 0), 10);
}

}  // namespace
}  // namespace omnimerge::render
