// The heading that place recognition reports must be the relative heading the
// merge and loop-closure code hand to PSM as its initial guess: render the
// same place twice with the robot turned, unwarp, and compare.
#include <gtest/gtest.h>

#include <numbers>

#include "nav/merge/online_mapper.h"
#include "nav/omni/panorama.h"
#include "nav/place/haar_score.h"
#include "nav/place/haar_signature.h"
#include "nav/place/signature_database.h"
#include "render/omni_camera.h"
#include "render/world_scene.h"
#include "worlds/world_loader.h"

namespace omnimerge {
namespace {

TEST(PlaceHeading, BestShiftGivesTheCurrentRobotsHeadingInTheReferenceFrame) {
  auto world = worlds::LoadWorld("floor");
  ASSERT_TRUE(world.ok()) << world.status().message();
  auto scene = render::SceneFromWorld(*world);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  auto camera = render::OmniCamera::Create(*scene, {});
  if (!camera.ok()) GTEST_SKIP() << "no EGL here: " << camera.status().message();
  const Pose2 target{6, 5.8, 0.3};
  auto unwarper = nav::PanoramaUnwarper::Create((*camera)->calibration(), 640, 512);
  ASSERT_TRUE(unwarper.ok());
  auto signatures = [&](const Pose2& X_WB) {
    auto image = (*camera)->Capture(X_WB, Time());
    EXPECT_TRUE(image.ok());
    auto pano = unwarper->Unwarp(*image);
    EXPECT_TRUE(pano.ok());
    nav::PanoramaView view{pano->pixels, pano->width, pano->height, pano->channels,
                           nav::PixelOrder::kRgb};
    return *nav::ComputeShiftedSignatures(view);
  };
  nav::SignatureDatabase db;
  db.Add(signatures(target).shifted[0]);
  for (double turn_deg : {40.0, -70.0, 150.0}) {
    const double turn = turn_deg * std::numbers::pi / 180;
    const Pose2 query{target.x, target.y, target.theta + turn};
    const auto matches = db.Query(signatures(query), nav::HaarWeights::Table1());
    ASSERT_EQ(matches.size(), 1u);
    const double heading = nav::PanoramaHeadingRad(matches[0].shift);
    // One shift is 10 degrees: the estimate is within half a shift plus a
    // little for the unwarping's interpolation.
    EXPECT_NEAR(NormalizeAngle(heading - turn), 0.0, 7.0 * std::numbers::pi / 180) << turn_deg;
  }
}

}  // namespace
}  // namespace omnimerge
