#include "robot/mirror_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace omnimerge {
namespace {

constexpr double kPi = std::numbers::pi;

MirrorVec3 Sub(MirrorVec3 a, MirrorVec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double Dot(MirrorVec3 a, MirrorVec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
MirrorVec3 Scale(MirrorVec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
MirrorVec3 Unit(MirrorVec3 a) { return Scale(a, 1 / std::sqrt(Dot(a, a))); }

// The reflection law applied with a numerically differentiated surface normal
// (independent of the closed form phi = alpha theta used by PixelRay).
TEST(MirrorModel, ReflectionLawGivesPhiEqualsAlphaTheta) {
  for (double alpha : {3.0, 5.0, 7.0}) {
    MirrorCalibration c = DefaultMirrorCalibration();
    c.alpha = alpha;
    c.focal_px = c.radius_max_px / std::tan(0.9 * kPi / 2 / ((1 + alpha) / 2));
    auto model = MirrorModel::Create(c);
    ASSERT_TRUE(model.ok()) << model.status().message();
    for (double rho : {20.0, 80.0, 150.0, 240.0}) {
      const double beta = 0.7;
      const double u = c.center_u_px + rho * std::cos(beta), v = c.center_v_px + rho * std::sin(beta);
      const MirrorRay ray = model->PixelRay(u, v);
      // Profile in the vertical plane (s = horizontal distance, z = height).
      auto point = [&](double th) {
        const double r = model->MirrorRange(th);
        return MirrorVec3{r * std::sin(th), 0, r * std::cos(th)};
      };
      const double h = 1e-6;
      const MirrorVec3 tangent = Unit(Sub(point(ray.theta + h), point(ray.theta - h)));
      const MirrorVec3 normal{tangent.z, 0, -tangent.x};
      const MirrorVec3 d_in{std::sin(ray.theta), 0, std::cos(ray.theta)};
      const MirrorVec3 d_out = Sub(d_in, Scale(normal, 2 * Dot(d_in, normal)));
      const double phi_numeric = std::atan2(d_out.x, -d_out.z);
      EXPECT_NEAR(phi_numeric, alpha * ray.theta, 1e-6) << "alpha " << alpha << " rho " << rho;
      // PixelRay's direction is that ray turned to the pixel's azimuth.
      EXPECT_NEAR(ray.direction_K.x, d_out.x * std::cos(beta), 1e-6);
      EXPECT_NEAR(ray.direction_K.y, d_out.x * std::sin(beta), 1e-6);
      EXPECT_NEAR(ray.direction_K.z, d_out.z, 1e-6);
      // The origin lies on the pinhole ray at distance r(theta).
      const MirrorVec3 o = ray.origin_K;
      EXPECT_NEAR(std::sqrt(Dot(o, o)), model->MirrorRange(ray.theta), 1e-12);
      EXPECT_NEAR(std::atan2(std::hypot(o.x, o.y), o.z), ray.theta, 1e-12);
    }
  }
}

TEST(MirrorModel, ApexAtR0AndProfileGrowsOutwards) {
  auto model = MirrorModel::Create(DefaultMirrorCalibration());
  ASSERT_TRUE(model.ok());
  EXPECT_DOUBLE_EQ(model->MirrorRange(0), 0.10);
  EXPECT_GT(model->MirrorRange(0.3), model->MirrorRange(0.2));
}

TEST(MirrorModel, PixelFromDirectionInvertsPixelRay) {
  MirrorCalibration c = DefaultMirrorCalibration();
  c.heading_offset_rad = 0.4;
  auto model = MirrorModel::Create(c);
  ASSERT_TRUE(model.ok());
  for (double psi : {-3.0, -1.0, 0.0, 0.5, 2.9}) {
    for (double el : {-0.9, -0.3, 0.0, 0.4}) {
      double u, v;
      model->PixelFromDirection(psi, el, &u, &v);
      const MirrorRay ray = model->PixelRay(u, v);
      EXPECT_NEAR(ray.phi - kPi / 2, el, 1e-9);
      EXPECT_NEAR(NormalizeAngle(model->BaseAzimuthFromImage(ray.image_azimuth) - psi), 0, 1e-9);
      // Base azimuth of the direction vector itself, undoing the heading offset.
      const double az_K = std::atan2(ray.direction_K.y, ray.direction_K.x);
      EXPECT_NEAR(NormalizeAngle(az_K - c.heading_offset_rad - psi), 0, 1e-9);
    }
  }
}

TEST(MirrorModel, DefaultRingSpansTheHorizon) {
  auto model = MirrorModel::Create(DefaultMirrorCalibration(640, 512));
  ASSERT_TRUE(model.ok());
  EXPECT_NEAR(model->MaxElevation(), 28 * kPi / 180, 1e-9);  // the design value
  EXPECT_LT(model->MinElevation(), -0.5);
  // Scaled images keep the same angles.
  auto small = MirrorModel::Create(DefaultMirrorCalibration(160, 128));
  ASSERT_TRUE(small.ok());
  EXPECT_NEAR(small->MaxElevation(), model->MaxElevation(), 1e-12);
  EXPECT_NEAR(small->MinElevation(), model->MinElevation(), 1e-12);
}

TEST(MirrorModel, AxisCrossingLiesOnTheReflectedLine) {
  auto model = MirrorModel::Create(DefaultMirrorCalibration());
  ASSERT_TRUE(model.ok());
  const MirrorRay ray = model->PixelRay(400, 300);
  const double z = model->AxisCrossingHeight(ray.theta);
  // Walk back along the ray to the axis (horizontal distance 0).
  const double s = std::hypot(ray.origin_K.x, ray.origin_K.y);
  const double t = -s / std::hypot(ray.direction_K.x, ray.direction_K.y);
  EXPECT_NEAR(ray.origin_K.x + t * ray.direction_K.x, 0, 1e-12);
  EXPECT_NEAR(ray.origin_K.z + t * ray.direction_K.z, z, 1e-12);
}

TEST(MirrorModel, ImpossibleMirrorsAreRejectedWithAReason) {
  MirrorCalibration c = DefaultMirrorCalibration();
  c.alpha = 0;
  auto r = MirrorModel::Create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("alpha"), std::string::npos) << r.status().message();
  c.alpha = -2;
  EXPECT_FALSE(MirrorModel::Create(c).ok());
  c.alpha = std::nan("");
  EXPECT_FALSE(MirrorModel::Create(c).ok());

  c = DefaultMirrorCalibration();
  c.focal_px = 50;  // outer radius far beyond the mirror's domain
  r = MirrorModel::Create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("beyond the mirror"), std::string::npos) << r.status().message();

  c = DefaultMirrorCalibration();
  c.radius_min_px = c.radius_max_px + 1;
  EXPECT_FALSE(MirrorModel::Create(c).ok());
  c = DefaultMirrorCalibration();
  c.r0_m = 0;
  EXPECT_FALSE(MirrorModel::Create(c).ok());
}

TEST(MirrorCalibrationFile, RoundTripsTheCalibration) {
  MirrorCalibration c = DefaultMirrorCalibration(320, 256);
  c.heading_offset_rad = -0.25;
  const MirrorCalibrationFile f = MirrorCalibrationFile::From(c, 320, 256, 0.8);
  EXPECT_TRUE(f.Validate().ok());
  EXPECT_EQ(f.ToCalibration(), c);
  const std::string yaml = MirrorCalibrationToYaml(f);
  EXPECT_NE(yaml.find("version: 1"), std::string::npos);
  EXPECT_NE(yaml.find("heading_offset: -0.25"), std::string::npos);
  MirrorCalibrationFile bad = f;
  bad.version = 2;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace omnimerge
