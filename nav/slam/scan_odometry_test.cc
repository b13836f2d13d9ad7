#include "nav/slam/scan_odometry.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <numbers>
#include <random>

#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

using testing::CastCombinedScan;
using testing::DoorCorridor;
using testing::PolygonRoom;

const Eigen::Matrix3d kOdomCov = Eigen::Vector3d(0.05 * 0.05, 0.02 * 0.02, 0.01 * 0.01).asDiagonal();

TEST(ScanStepMatcher, AnAliasTheTrustedOdometryRulesOutIsNotTaken) {
  // Steps of exactly one door period: "no motion" fits as well as the true
  // step. The odometry (4 cm long) decides.
  const double period = 1.0;
  const PolygonRoom room = DoorCorridor(period);
  std::mt19937 rng(11);
  ScanStepMatcher steps{ScanOdometryOptions{}};
  const Pose2 odom{period + 0.04, 0.01, 0.005};
  PolarScan prev = CastCombinedScan(room, {-5, 0, 0}, rng);
  for (int k = 1; k <= 4; ++k) {
    const PolarScan cur = CastCombinedScan(room, {-5 + k * period, 0, 0}, rng);
    const ScanStep s = steps.Step(prev, cur, odom, kOdomCov);
    EXPECT_TRUE(s.odometry_trusted);
    // Either PSM's answer from the odometry (the alias is 1 m away) or the
    // odometry itself; never the 1 m alias.
    EXPECT_NEAR(s.X_PC.x, period, 0.1) << "step " << k;
    prev = cur;
  }
}

TEST(ScanStepMatcher, OdometryThatWentAstrayIsOverruledByTheScans) {
  // Every guess converges to the true 0.2 m step, 0.5 m from the odometry:
  // then the odometry was wrong, not the scans.
  std::mt19937 rng(5);
  const PolygonRoom room = testing::RandomRoom(rng);
  ScanStepMatcher steps{ScanOdometryOptions{}};
  const Pose2 X_WA{0, 0, 0}, X_WB{0.2, 0.02, 0.05};
  const PolarScan a = CastCombinedScan(room, X_WA, rng), b = CastCombinedScan(room, X_WB, rng);
  const ScanStep s = steps.Step(a, b, Pose2{0.7, 0.02, 0.05}, kOdomCov);
  ASSERT_TRUE(s.matched);
  EXPECT_NEAR(s.X_PC.x, 0.2, 0.02);
  EXPECT_NEAR(s.X_PC.y, 0.02, 0.02);
}

TEST(ScanStepMatcher, StaleOdometryAndTheJumpAfterItAreNotTrusted) {
  std::mt19937 rng(7);
  const PolygonRoom room = testing::RandomRoom(rng);
  ScanStepMatcher steps{ScanOdometryOptions{}};
  const PolarScan a = CastCombinedScan(room, {0, 0, 0}, rng), b = CastCombinedScan(room, {0.2, 0, 0}, rng),
                  c = CastCombinedScan(room, {0.4, 0, 0}, rng);
  // The odometry pose did not change over the first step, then jumped by both.
  const ScanStep s1 = steps.Step(a, b, Pose2::Identity(), kOdomCov);
  const ScanStep s2 = steps.Step(b, c, Pose2{0.4, 0, 0}, kOdomCov);
  EXPECT_FALSE(s1.odometry_trusted);
  EXPECT_FALSE(s2.odometry_trusted);
  ASSERT_TRUE(s1.matched && s2.matched);
  EXPECT_NEAR(s1.X_PC.x, 0.2, 0.02);
  EXPECT_NEAR(s2.X_PC.x, 0.2, 0.02);
  const ScanStep s3 = steps.Step(b, c, Pose2{0.2, 0, 0}, kOdomCov);
  EXPECT_TRUE(s3.odometry_trusted);
}

TEST(ScanStepMatcher, AScanThatFitsNeitherNeighbourIsBridged) {
  // Scan b is corrupt (as FR079 scan 4089, which fits both neighbours at a
  // mean residual of 0.047 m): 8 cm of range noise, and its rear laser read
  // 0.25 rad turned. It fits neither a nor c (about 0.04 m) while a and c fit
  // well. Chained, a -> b -> c carries b's error into c, unless c is matched
  // across b.
  std::mt19937 rng(3);
  const PolygonRoom room = testing::RandomRoom(rng);
  const Pose2 X_WA{0, 0, 0}, X_WB{0.1, 0, 0.02}, X_WC{0.2, 0, 0.04};
  testing::LaserModel front = testing::UrgFront(), rear = testing::UrgRear();
  front.sigma = rear.sigma = 0.08;
  const LaserScan bf = testing::CastScan(room, X_WB, front, rng);
  const LaserScan br = testing::CastScan(room, X_WB * Pose2{0, 0, 0.25}, rear, rng);
  const PolarScan a = CastCombinedScan(room, X_WA, rng), b = CombineScans({&bf, &br}).value(),
                  c = CastCombinedScan(room, X_WC, rng);
  const Pose2 odom{0.1, 0, 0.02};
  for (const bool bridge : {true, false}) {
    ScanOdometryOptions o;
    o.bridge_outliers = bridge;
    ScanStepMatcher steps(o);
    const ScanStep s1 = steps.Step(a, b, odom, kOdomCov);
    const ScanStep s2 = steps.Step(b, c, odom, kOdomCov);
    const Pose2 X_AC = s1.X_PC * s2.X_PC, truth = X_WA.Between(X_WC);
    ASSERT_TRUE(s1.matched && s2.matched);
    EXPECT_EQ(s2.bridged, bridge);
    if (bridge) {  // a to c matched directly: PSM's accuracy on clean scans
      EXPECT_LT(TranslationDistance(X_AC, truth), 0.02);
      EXPECT_LT(RotationDistance(X_AC, truth), 0.01);
    } else {  // b's half-turn stays in the chain (measured 0.25 rad)
      EXPECT_GT(RotationDistance(X_AC, truth), 0.1);
    }
  }
}

// The selection inside the gate is a residual likelihood times a weak
// odometry prior. With the numbers of an ACES corridor step (1 m odometry,
// 4 cm from the truth): a match 0.46 m short fitting with 0.033 m loses to the
// true step at 0.045 m; where two matches lie equally near the odometry, the
// better fit wins; a match far off wins only by fitting much better.
TEST(ScanStepMatcher, SelectionWeighsTheFitAgainstTheDistanceFromTheOdometry) {
  const ScanOdometryOptions o;
  const Pose2 odom{0.91, 0.08, 0.177};
  const auto match = [](Pose2 X_PC, double residual_m) {
    ScanStep s;
    s.X_PC = X_PC;
    s.residual_m = residual_m;
    s.matched = true;
    return s;
  };
  const ScanStep short_alias = match({0.43, 0.25, 0.174}, 0.0334), truth = match({0.89, 0.20, 0.186}, 0.0448);
  EXPECT_LT(StepSelectionScore(truth, odom, o), StepSelectionScore(short_alias, odom, o));
  EXPECT_LT(StepSelectionScore(match({0.95, 0.1, 0.18}, 0.02), odom, o),
            StepSelectionScore(match({0.87, 0.06, 0.18}, 0.03), odom, o));
  EXPECT_LT(StepSelectionScore(match({0.61, 0.08, 0.18}, 0.005), odom, o),
            StepSelectionScore(match({0.91, 0.08, 0.18}, 0.06), odom, o));
}

TEST(ScanOdometryOptions, RejectsBadGates) {
  ScanOdometryOptions o;
  o.odometry_gate_m = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.odometry_gate_fraction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.select_residual_sigma_m = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.wide_turns = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.wide_turn_rad = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.sparse_min_points = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.sparse_min_overlap = 1.5;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.sparse_max_residual_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.free_space_margin_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.free_space_min_bins = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.sparse_min_points = 0;  // off
  EXPECT_TRUE(o.Validate().ok());
  EXPECT_TRUE(ScanOdometryOptions{}.Validate().ok());
}

// One 180-degree laser at the base (as in the CARMEN logs) sees `room` from
// X_WA and X_WB with a person (a 0.4 x 0.5 m box) at X_BP from the robot at
// both; the step matched with the odometry 5 cm off, without and with the
// free-space re-match, and the true step.
struct PersonAheadSteps {
  ScanStep without, with;
  Pose2 truth;
};
PersonAheadSteps StepsWithAPersonAhead(const PolygonRoom& room, const Pose2& X_WA, const Pose2& X_WB,
                                       const Pose2& X_BP, std::mt19937& rng) {
  const testing::LaserModel sick{.beams = 361, .angle_min = -std::numbers::pi / 2,
                                 .angle_increment = std::numbers::pi / 360, .range_max = 8.0};
  PolygonRoom ra = room, rb = room;
  const Pose2 pa = X_WA * X_BP, pb = X_WB * X_BP;
  ra.AddBox(pa.x, pa.y, 0.2, 0.25);
  rb.AddBox(pb.x, pb.y, 0.2, 0.25);
  const PolarScan a = PrepareScan(testing::CastScan(ra, X_WA, sick, rng)).value();
  const PolarScan b = PrepareScan(testing::CastScan(rb, X_WB, sick, rng)).value();
  const Pose2 truth = X_WA.Between(X_WB), odom = truth * Pose2{0.05, 0.02, 0.02};
  ScanOdometryOptions without;
  without.free_space_filter = false;
  return {ScanStepMatcher{without}.Step(a, b, odom, kOdomCov),
          ScanStepMatcher{ScanOdometryOptions{}}.Step(a, b, odom, kOdomCov), truth};
}

TEST(ScanStepMatcher, AWalkingPersonIsDroppedWithoutHarmWhereTheRoomFixesTheStep) {
  // One 180-degree laser at the base (as in the CARMEN logs), a random room,
  // a person 1.2 m ahead of the robot at both scans (so 0.2-0.4 m moved).
  // PSM's robust weights already keep such a room's steps to millimetres:
  // the free-space re-match must find the person and change nothing that
  // matters (within 2 mm of the step without it).
  int rematched = 0;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    const PolygonRoom room = testing::RandomRoom(rng);
    std::uniform_real_distribution<double> U(-1, 1);
    const Pose2 X_WA{0, 0, 0}, X_WB{0.3 + 0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng)};
    const PersonAheadSteps s = StepsWithAPersonAhead(room, X_WA, X_WB, {1.2, 0.4, 0}, rng);
    ASSERT_TRUE(s.without.matched && s.with.matched) << "seed " << seed;
    EXPECT_LT(TranslationDistance(s.with.X_PC, s.truth), TranslationDistance(s.without.X_PC, s.truth) + 0.002)
        << "seed " << seed;
    EXPECT_EQ(s.without.seen_through, 0);
    rematched += s.with.seen_through > 0;
  }
  EXPECT_GE(rematched, 15);  // measured 18 of 20 (the person out of view or hidden on the others)
}

// The free-space re-match's known risk (scan_odometry.h), measured: a door
// corridor (a recess every 2, 3 or 5 m; the laser sees one recess or two
// alike), one 180-degree laser, a person keeping pace 1.2 or 1.8 m ahead,
// 0.4 m to either side, steps of 0.5 or 1 m, the odometry 5 cm off: 24
// layouts. Where the person hides what fixes the step, dropping the points
// seen through mends it (measured: 7 layouts more than 1 cm closer to the
// truth, 0.03-0.14 m -> 2-8 mm). Where the chosen step is already wrong, the
// points seen through are the structure that says so, and the re-match
// settles deeper into it (measured: 1 layout, 0.19 -> 0.29 m). The test
// holds both counts: the gain, and the risk staying that rare.
TEST(ScanStepMatcher, APersonKeepingPaceDownADoorCorridorIsMostlyDroppedForTheBetter) {
  int layout = 0, better = 0, worse = 0;
  for (const double period : {2.0, 3.0, 5.0}) {
    for (const double ahead : {1.2, 1.8}) {
      for (const double step : {0.5, 1.0}) {
        for (const double side : {-0.4, 0.4}) {
          std::mt19937 rng(++layout);
          std::uniform_real_distribution<double> U(-1, 1);
          const Pose2 X_WA{-5 + 2 * U(rng), 0.2 * U(rng), 0.05 * U(rng)};
          const Pose2 X_WB = X_WA * Pose2{step + 0.05 * U(rng), 0.03 * U(rng), 0.03 * U(rng)};
          const PersonAheadSteps s = StepsWithAPersonAhead(DoorCorridor(period), X_WA, X_WB, {ahead, side, 0}, rng);
          ASSERT_TRUE(s.without.matched && s.with.matched) << "layout " << layout;
          const double e0 = TranslationDistance(s.without.X_PC, s.truth);
          const double e1 = TranslationDistance(s.with.X_PC, s.truth);
          better += e1 < e0 - 0.01;
          worse += e1 > e0 + 0.01;
        }
      }
    }
  }
  EXPECT_GE(better, 5);  // measured 7 of 24
  EXPECT_LE(worse, 2);   // measured 1 of 24 (the known risk)
}

}  // namespace
}  // namespace omnimerge::nav
