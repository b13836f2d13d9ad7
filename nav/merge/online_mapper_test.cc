#include "nav/merge/online_mapper.h"

#include <gtest/gtest.h>

#include <numbers>

#include "nav/place/signature_database.h"

namespace omnimerge::nav {
namespace {

SavedMap TinyMap() {
  SavedMap m;
  m.name = "tiny";
  for (int i = 0; i < 2; ++i) {
    SavedReference r;
    r.X_MR = {0.7 * i, 0, 0};
    LaserScan s;
    s.angle_min = static_cast<float>(-std::numbers::pi);
    s.angle_increment = static_cast<float>(2 * std::numbers::pi / 360);
    s.range_max = 4;
    for (int k = 0; k < 360; ++k) s.ranges.push_back(2.0f + 0.5f * std::sin(k * 0.05f));
    r.sensor_ids = {"laser_front"};
    r.scans = {s};
    m.references.push_back(r);
  }
  m.state = Eigen::VectorXd::Zero(9);
  m.covariance = 1e-4 * Eigen::MatrixXd::Identity(9, 9);
  m.edges = {{0, 1}};
  m.place_database = SignatureDatabase().Serialize();
  return m;
}

TEST(OnlineMapper, LoadsAValidMapAndRejectsDamagedOnes) {
  auto mapper = OnlineMapper::Create(RobotDescription{}, {});
  ASSERT_TRUE(mapper.ok()) << mapper.status().message();
  EXPECT_TRUE((*mapper)->AddLoadedMap(TinyMap()).ok());

  SavedMap bad_db = TinyMap();
  bad_db.place_database = {1, 2, 3};
  const Status s = (*mapper)->AddLoadedMap(bad_db);
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s.message();

  SavedMap inconsistent = TinyMap();
  inconsistent.state.conservativeResize(6);
  EXPECT_FALSE((*mapper)->AddLoadedMap(inconsistent).ok());

  SavedMap wrong_label = TinyMap();
  SignatureDatabase db;
  db.Add(HaarSignature{}, 7);  // names reference 7 of 2
  wrong_label.place_database = db.Serialize();
  EXPECT_NE((*mapper)->AddLoadedMap(wrong_label).message().find("names reference 7"), std::string::npos);
}

TEST(OnlineMapper, ImagesWithoutAPendingReferenceAreIgnoredAndOptionsAreChecked) {
  auto mapper = OnlineMapper::Create(RobotDescription{}, {});
  ASSERT_TRUE(mapper.ok());
  EXPECT_FALSE((*mapper)->WantsImage());
  OmniImage black;
  black.width = 64;
  black.height = 48;
  black.channels = 3;
  black.pixels.assign(64 * 48 * 3, 0);
  (*mapper)->AddImage("omnicam", black);  // nothing waits for it: no event, no crash
  EXPECT_TRUE((*mapper)->events().empty());
  EXPECT_FALSE(OnlineMapper::Create(RobotDescription{}, {.accept_posterior = 0}).ok());
  EXPECT_FALSE(OnlineMapper::Create(RobotDescription{}, {.merge_confirmations = 0}).ok());
}

TEST(PanoramaHeading, IsTheOppositeOfTheSignatureConventionAndWraps) {
  EXPECT_NEAR(PanoramaHeadingRad(0), 0.0, 1e-12);
  EXPECT_NEAR(PanoramaHeadingRad(9), std::numbers::pi / 2, 1e-12);   // 9 x 10 deg
  EXPECT_NEAR(PanoramaHeadingRad(27), -std::numbers::pi / 2, 1e-12);  // 270 deg = -90 deg
}

}  // namespace
}  // namespace omnimerge::nav
