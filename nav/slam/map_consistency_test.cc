#include "nav/slam/map_consistency.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

// Eight scans of one room from poses within 0.4 m and 0.35 rad of its
// middle: every two overlap.
struct RoomScans {
  std::vector<PolarScan> scans;
  std::vector<Pose2> X_MB;  // the true poses
  std::vector<const PolarScan*> Pointers() const {
    std::vector<const PolarScan*> p;
    for (const PolarScan& s : scans) p.push_back(&s);
    return p;
  }
};

RoomScans ScansOfARoom(uint32_t seed, double sigma_m) {
  std::mt19937 rng(seed);
  const testing::PolygonRoom room = testing::RandomRoom(rng);
  std::uniform_real_distribution<double> U(-1, 1);
  testing::LaserModel urg = testing::UrgFront();
  urg.sigma = sigma_m;
  RoomScans out;
  for (int k = 0; k < 8; ++k) {
    const Pose2 X_MB{0.4 * U(rng), 0.4 * U(rng), 0.35 * U(rng)};
    ScanPrepOptions prep;
    prep.median_window = 1;  // the ranges' noise as cast
    out.scans.push_back(PrepareScan(testing::CastScan(room, X_MB, urg, rng), prep).value());
    out.X_MB.push_back(X_MB);
  }
  return out;
}

TEST(MapConsistency, ExactPosesScoreTheRangeNoise) {
  // Gaussian range noise sigma on both scans: a point's distance to an exact
  // surface would be |N(0, sigma^2)|, median 0.674 sigma; to a line through
  // two noisy points about |N(0, 1.5 sigma^2)|, median 0.826 sigma (the
  // line's noise halves between its ends). The nearer of the two lines at
  // the nearest point is taken, which pulls it lower: between 0.8 times the
  // first and the second.
  for (const uint32_t seed : {1u, 2u, 3u}) {
    const double sigma = 0.01;
    const RoomScans r = ScansOfARoom(seed, sigma);
    const auto pairs = OverlappingScanPairs(r.Pointers(), r.X_MB).value();
    ASSERT_EQ(pairs.size(), 28u) << "every two of the 8 poses overlap";
    auto c = EvaluateMapConsistency(r.Pointers(), r.X_MB, pairs);
    ASSERT_TRUE(c.ok()) << c.status().message();
    ASSERT_EQ(c->pairs.size(), 28u);
    EXPECT_GT(c->mean_median_m, 0.8 * 0.674 * sigma) << "seed " << seed;
    EXPECT_LT(c->mean_median_m, 0.826 * sigma) << "seed " << seed;
    // Without noise only the lines' chords across corners remain.
    const RoomScans exact = ScansOfARoom(seed, 0);
    auto e = EvaluateMapConsistency(exact.Pointers(), exact.X_MB, pairs);
    ASSERT_TRUE(e.ok());
    EXPECT_LT(e->mean_median_m, 0.001) << "seed " << seed;
  }
}

TEST(MapConsistency, AWrongPoseShowsInItsPairsOnly) {
  const RoomScans r = ScansOfARoom(4, 0.01);
  const auto pairs = OverlappingScanPairs(r.Pointers(), r.X_MB).value();
  std::vector<Pose2> moved = r.X_MB;
  moved[3] = moved[3] * Pose2{0.04, 0.04, 0};  // 5.7 cm off, diagonally in the base frame
  auto c = EvaluateMapConsistency(r.Pointers(), moved, pairs);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->pairs.size(), 28u);
  for (const PairConsistency& p : c->pairs) {
    if (p.a == 3 || p.b == 3) {
      // The offset's component along each surface normal: 4 cm on walls at
      // right angles to the base's axes, more or less on the boxes.
      EXPECT_GT(p.median_m, 0.025) << p.a << "-" << p.b;
    } else {
      EXPECT_LT(p.median_m, 0.015) << p.a << "-" << p.b;
    }
  }
  // A turn of 2 degrees moves points 3.5 cm per metre of range, across the
  // beams: surfaces seen obliquely show it, those seen head-on hardly.
  moved = r.X_MB;
  moved[5].theta += 2 * std::numbers::pi / 180;
  auto t = EvaluateMapConsistency(r.Pointers(), moved, pairs);
  auto exact = EvaluateMapConsistency(r.Pointers(), r.X_MB, pairs);
  ASSERT_TRUE(t.ok() && exact.ok());
  ASSERT_EQ(t->pairs.size(), exact->pairs.size());
  for (size_t k = 0; k < t->pairs.size(); ++k) {
    const PairConsistency &p = t->pairs[k], &q = exact->pairs[k];
    if (p.a == 5 || p.b == 5) {
      EXPECT_GT(p.median_m, 2 * q.median_m) << p.a << "-" << p.b;
    } else {
      EXPECT_EQ(p.median_m, q.median_m) << p.a << "-" << p.b;
    }
  }
}

TEST(MapConsistency, PairsAreTheOverlappingPosesAndLoopsAreFarAlongThePath) {
  // 21 poses 1 m apart along x, then back 0.5 m to the side, facing the same way.
  std::vector<Pose2> X_MB;
  for (int k = 0; k <= 20; ++k) X_MB.push_back({1.0 * k, 0, 0});
  for (int k = 20; k >= 0; --k) X_MB.push_back({1.0 * k, 0.5, 0.1});
  X_MB.push_back({0, 0, std::numbers::pi});  // turned around: paired with nothing
  X_MB.push_back({0.2, 0, std::nan("")});    // not finite: paired with nothing
  const std::vector<PolarScan> no_readings(X_MB.size());  // nothing blocks
  std::vector<const PolarScan*> scans;
  for (const PolarScan& s : no_readings) scans.push_back(&s);
  const auto pairs = OverlappingScanPairs(scans, X_MB).value();
  int loops = 0;
  for (const OverlappingPair& p : pairs) {
    ASSERT_LT(p.a, p.b);
    EXPECT_LE(TranslationDistance(X_MB[p.a], X_MB[p.b]), 2.5);
    EXPECT_LT(p.b, 42);
    // Path between them: |a - b| m on one pass; 20 - a + 0.5 + (20 - x_b) across.
    const double path = p.b <= 20 ? p.b - p.a : (p.a <= 20 ? (20 - p.a) + 0.5 + (p.b - 21) : p.b - p.a);
    EXPECT_EQ(p.loop, path >= 10) << p.a << "-" << p.b;
    loops += p.loop;
  }
  EXPECT_GT(loops, 0);
  // Sorted by a, then b.
  for (size_t k = 1; k < pairs.size(); ++k) {
    EXPECT_TRUE(pairs[k - 1].a < pairs[k].a || (pairs[k - 1].a == pairs[k].a && pairs[k - 1].b < pairs[k].b));
  }
}

TEST(MapConsistency, ScansOnTwoSidesOfAWallAreNotPaired) {
  // Two poses 1 m apart facing +x, a wall half-way between them; the same
  // without the wall (only the room around them).
  std::mt19937 rng(6);
  testing::PolygonRoom room = testing::Corridor(8, 3);
  const Pose2 X_MA{-0.5, 0, 0}, X_MC{0.5, 0, 0};
  const auto pairs_in = [&](const testing::PolygonRoom& world) {
    const PolarScan a = PrepareScan(testing::CastScan(world, X_MA, testing::UrgFront(), rng)).value();
    const PolarScan c = PrepareScan(testing::CastScan(world, X_MC, testing::UrgFront(), rng)).value();
    return OverlappingScanPairs({&a, &c}, {X_MA, X_MC}).value().size();
  };
  EXPECT_EQ(pairs_in(room), 1u);
  room.walls.push_back({{0, -1.5}, {0, 1.5}});
  EXPECT_EQ(pairs_in(room), 0u);
}

TEST(MapConsistency, BadInputIsAnErrorThatSaysWhat) {
  const RoomScans r = ScansOfARoom(5, 0.01);
  auto scans = r.Pointers();
  const auto pairs = OverlappingScanPairs(r.Pointers(), r.X_MB).value();
  std::vector<Pose2> short_poses(r.X_MB.begin(), r.X_MB.end() - 1);
  auto e = EvaluateMapConsistency(scans, short_poses, pairs);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("8 scans but 7 poses"), std::string::npos);
  scans[2] = nullptr;
  EXPECT_FALSE(EvaluateMapConsistency(scans, r.X_MB, pairs).ok());
  EXPECT_FALSE(OverlappingScanPairs(scans, r.X_MB).ok());
  EXPECT_FALSE(OverlappingScanPairs(r.Pointers(), short_poses).ok());
  EXPECT_FALSE(EvaluateMapConsistency(r.Pointers(), r.X_MB, {{0, 8}}).ok());
  MapConsistencyOptions bad;
  bad.max_point_distance_m = std::nan("");
  EXPECT_FALSE(EvaluateMapConsistency(r.Pointers(), r.X_MB, pairs, bad).ok());
  // Scans without a reading score nothing: their pairs are left out.
  const std::vector<PolarScan> empty(2);
  auto none = EvaluateMapConsistency({&empty[0], &empty[1]}, {Pose2{}, Pose2{}}, {{0, 1}});
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_EQ(none->pairs_left_out, 1);
  EXPECT_EQ(none->mean_median_m, 0);
  // A pose that is not finite leaves its pairs out, without an error.
  std::vector<Pose2> nan_pose = r.X_MB;
  nan_pose[0].x = std::nan("");
  auto n = EvaluateMapConsistency(r.Pointers(), nan_pose, pairs);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->pairs_left_out, 7);
  EXPECT_EQ(n->pairs.size(), 21u);
}

}  // namespace
}  // namespace omnimerge::nav
