// Seed 000 Fig. 2 on rendered panoramas of the built-in floor: 57 query
// places against a database of 57 images x 36 shifts (2,052 signatures). The
// paper reports the correct image in the top 1 % for 98.2 % of queries; here
// every query is taken up to 0.1 m from its database image with a new
// heading and sensor noise, and must meet the same figure.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "nav/omni/panorama.h"
#include "nav/place/haar_score.h"
#include "nav/place/haar_signature.h"
#include "nav/place/signature_database.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"
#include "worlds/world_loader.h"
#include "worlds/world_mesh.h"

namespace omnimerge {
namespace {

double Clearance(const std::vector<worlds::Segment2>& segments, const Point2& p) {
  double best = 1e9;
  for (const worlds::Segment2& s : segments) {
    const double dx = s.b.x - s.a.x, dy = s.b.y - s.a.y, len2 = dx * dx + dy * dy;
    const double t = len2 > 0 ? std::clamp(((p.x - s.a.x) * dx + (p.y - s.a.y) * dy) / len2, 0.0, 1.0) : 0;
    best = std::min(best, std::hypot(s.a.x + t * dx - p.x, s.a.y + t * dy - p.y));
  }
  return best;
}

TEST(PlaceFig2, CorrectImageInTheTopOnePercentFor98PercentOfQueries) {
  auto world = worlds::LoadWorld("floor");
  ASSERT_TRUE(world.ok()) << world.status().message();
  auto scene = render::SceneFromWorld(*world);
  ASSERT_TRUE(scene.ok());
  render::OmniCameraOptions plain, noisy;
  noisy.noise_sigma = 2.0;  // DN
  noisy.noise_seed = 7;
  auto db_camera = render::OmniCamera::Create(*scene, plain);
  if (!db_camera.ok()) GTEST_SKIP() << "no EGL here: " << db_camera.status().message();
  auto query_camera = render::OmniCamera::Create(*scene, noisy, (*db_camera)->context());
  ASSERT_TRUE(query_camera.ok());
  auto unwarper = nav::PanoramaUnwarper::Create((*db_camera)->calibration(), 640, 512);
  ASSERT_TRUE(unwarper.ok());
  auto signatures = [&](render::OmniCamera& camera, const Pose2& X_WB) {
    auto image = camera.Capture(X_WB, Time());
    EXPECT_TRUE(image.ok());
    auto pano = unwarper->Unwarp(*image);
    EXPECT_TRUE(pano.ok());
    nav::PanoramaView view{pano->pixels, pano->width, pano->height, pano->channels, nav::PixelOrder::kRgb};
    return *nav::ComputeShiftedSignatures(view);
  };

  // 57 places with 0.5 m clearance in the reachable rooms and corridors.
  const std::vector<worlds::Segment2> solids = worlds::SliceAtHeight(*world, 0.2);
  std::mt19937_64 rng(2009);
  std::uniform_real_distribution<double> ux(0.3, 25.7), uy(-5.7, 9.7), ut(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> offset(0.0, 0.1);
  std::vector<Pose2> places;
  while (places.size() < 57) {
    const Point2 p{ux(rng), uy(rng)};
    const worlds::Region* r = world->RegionAt(p);
    if (!r || r->name == "high-voltage lab" || Clearance(solids, p) < 0.5) continue;
    places.push_back({p.x, p.y, ut(rng)});
  }
  nav::SignatureDatabase db;
  for (const Pose2& p : places) db.Add(signatures(**db_camera, p).shifted[0]);
  const nav::HaarWeights w = nav::HaarWeights::Table1();

  int in_top = 0;
  const int signatures_total = 57 * nav::kNumShifts;  // 2,052
  const int top = signatures_total / 100;              // 1 % = 20 signatures
  for (size_t q = 0; q < places.size(); ++q) {
    const double a = ut(rng), d = offset(rng);
    const Pose2 query{places[q].x + d * std::cos(a), places[q].y + d * std::sin(a), ut(rng)};
    const nav::ShiftedSignatures sig = signatures(**query_camera, query);
    // Every (image, shift) score: one single-shift query per shift.
    std::vector<float> correct(nav::kNumShifts), others;
    for (int s = 0; s < nav::kNumShifts; ++s) {
      const nav::ShiftedSignatures one{{sig.shifted[s]}};
      for (const nav::PlaceMatch& m : db.Query(one, w)) {
        (static_cast<size_t>(m.index) == q ? correct[s] : others.emplace_back()) = m.score;
      }
    }
    const float best = *std::min_element(correct.begin(), correct.end());
    const int better = static_cast<int>(std::count_if(others.begin(), others.end(), [&](float o) { return o < best; }));
    in_top += better < top;
  }
  const double rate = static_cast<double>(in_top) / places.size();
  RecordProperty("top_one_percent_rate", std::to_string(rate));
  std::printf("Fig. 2: correct image in the top 1 %% for %d of 57 queries (%.1f %%)\n", in_top, 100 * rate);
  EXPECT_GE(rate, 0.982);
}

}  // namespace
}  // namespace omnimerge
