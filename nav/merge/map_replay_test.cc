#include "nav/merge/map_replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nav/place/signature_database.h"
#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

// A URG-04LX-like scan (682 beams over +-2.09 rad) of `room` from the laser
// mounted at X_BL on a base at X_WB.
LaserScan UrgScan(const testing::PolygonRoom& room, const Pose2& X_WB, const Pose2& X_BL, Time stamp) {
  LaserScan s;
  s.stamp = stamp;
  s.X_BL = X_BL;
  s.angle_min = -2.0862f;
  s.angle_increment = 0.0061359f;
  s.range_min = 0.02f;
  s.range_max = 5.6f;
  const Pose2 X_WL = X_WB * X_BL;
  for (int k = 0; k < 682; ++k) {
    const double r = room.Cast({X_WL.x, X_WL.y}, X_WL.theta + s.BeamAngle(k));
    s.ranges.push_back(r <= s.range_max ? static_cast<float>(r) : LaserScan::kNoReturn);
  }
  return s;
}

// A map of a 7 x 5 m room with boxes, references 0.5 m apart along an arc,
// with ground-truth poses as its estimates, and random place signatures.
SavedMap RoomMap(int n, uint64_t seed) {
  std::mt19937 room_rng(static_cast<unsigned>(seed));
  testing::PolygonRoom room = testing::RandomRoom(room_rng);
  std::mt19937_64 rng(seed);
  SavedMap m;
  m.name = "room " + std::to_string(seed);
  m.state = Eigen::VectorXd::Zero(3 + 3 * n);
  m.covariance = 1e-6 * Eigen::MatrixXd::Identity(3 + 3 * n, 3 + 3 * n);
  SignatureDatabase places, shifted;
  for (int i = 0; i < n; ++i) {
    SavedReference r;
    r.stamp = Time::FromSeconds(2.0 * i);
    const double a = 0.25 * i;
    r.X_MR = {0.8 * std::sin(a), 0.8 * (1 - std::cos(a)) - 0.4, a};
    for (const auto& [id, X_BL] : {std::pair{"laser_front", Pose2{0.17, 0, 0}},
                                   std::pair{"laser_rear", Pose2{-0.17, 0, std::numbers::pi}}}) {
      r.sensor_ids.push_back(id);
      r.scans.push_back(UrgScan(room, r.X_MR, X_BL, r.stamp));
    }
    m.state.segment<3>(3 + 3 * i) << r.X_MR.x, r.X_MR.y, r.X_MR.theta;
    m.references.push_back(r);
    if (i > 0) m.edges.emplace_back(i - 1, i);
    for (int s = 0; s < kNumShifts; ++s) {
      const HaarSignature sig = RandomSignature(rng);
      if (s == 0) places.Add(sig, i);
      shifted.Add(sig, int64_t{kNumShifts} * i + s);
    }
  }
  m.place_database = places.Serialize();
  m.shifted_signatures = shifted.Serialize();
  return m;
}

// Replayed alone, a map comes back as itself: one reference per saved one, at
// the saved poses (relative to the first) to PSM's accuracy on exact scans
// (1 cm, 0.5 degrees, the PSM target of docs/slam.md), and its signatures
// travel into the snapshot so it can be replayed again.
TEST(MapReplay, AMapReplayedAloneComesBackAsItself) {
  const SavedMap map = RoomMap(8, 3);
  const RobotDescription robot;
  auto mapper = OnlineMapper::Create(robot, ReplayMapperOptions());
  ASSERT_TRUE(mapper.ok()) << mapper.status().message();
  ASSERT_TRUE(ReplayMap(map, robot, mapper->get()).ok());
  ASSERT_EQ((*mapper)->references(), 8);
  auto snap = (*mapper)->Snapshot("again");
  ASSERT_TRUE(snap.ok()) << snap.status().message();
  const Pose2 X_M0 = map.references[0].X_MR;
  for (int i = 0; i < 8; ++i) {
    const Pose2 want = X_M0.Between(map.references[i].X_MR);
    const Pose2 got = snap->references[i].X_MR;
    EXPECT_LT(TranslationDistance(want, got), 0.01) << i;
    EXPECT_LT(RotationDistance(want, got), 0.5 * std::numbers::pi / 180) << i;
  }
  auto db = SignatureDatabase::Deserialize(snap->shifted_signatures, "snapshot");
  ASSERT_TRUE(db.ok());
  EXPECT_EQ(db->size(), size_t{8} * kNumShifts);
}

TEST(MapReplay, MapsWithoutOrWithBrokenSignaturesAreClearErrors) {
  const RobotDescription robot;
  auto mapper = OnlineMapper::Create(robot, ReplayMapperOptions());
  ASSERT_TRUE(mapper.ok());
  SavedMap none = RoomMap(3, 5);
  none.shifted_signatures.clear();
  Status s = ReplayMap(none, robot, mapper->get());
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("room 5"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("SHFT"), std::string::npos) << s.message();

  SavedMap beyond = RoomMap(3, 6);
  SignatureDatabase db;
  std::mt19937_64 rng(1);
  db.Add(RandomSignature(rng), int64_t{kNumShifts} * 3);  // reference 3 of 3
  beyond.shifted_signatures = db.Serialize();
  s = ReplayMap(beyond, robot, mapper->get());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("beyond"), std::string::npos) << s.message();

  SavedMap garbage = RoomMap(3, 7);
  garbage.shifted_signatures = {1, 2, 3};
  EXPECT_FALSE(ReplayMap(garbage, robot, mapper->get()).ok());
  // Loading such a map is refused the same way.
  EXPECT_FALSE((*mapper)->AddLoadedMap(beyond).ok());
}

}  // namespace
}  // namespace omnimerge::nav
