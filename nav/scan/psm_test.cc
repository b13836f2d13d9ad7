#include "nav/scan/psm.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

using testing::CastCombinedScan;
using testing::CastScan;
using testing::LaserModel;
using testing::PolygonRoom;

constexpr double kDeg = std::numbers::pi / 180;

LaserScan FlatScan(int n, float r) {
  LaserScan s;
  s.angle_min = -1.0f;
  s.angle_increment = 2.0f / n;
  s.range_max = 10;
  s.ranges.assign(n, r);
  return s;
}

TEST(PrepareScan, MedianRemovesSpikeAndFillsDropout) {
  LaserScan s = FlatScan(100, 2.0f);
  s.ranges[40] = 0.5f;                  // spike
  s.ranges[60] = LaserScan::kNoReturn;  // dropout
  auto p = PrepareScan(s);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_FLOAT_EQ(p->range[40], 2.0f);
  EXPECT_FLOAT_EQ(p->range[60], 2.0f);
  EXPECT_EQ(p->valid, 100);
}

TEST(PrepareScan, GatesRangesAndSegmentsAtJumps) {
  LaserScan s = FlatScan(100, 2.0f);
  for (int i = 50; i < 100; ++i) s.ranges[i] = 3.0f;  // depth jump at 50
  for (int i = 0; i < 10; ++i) s.ranges[i] = 50.0f;   // beyond max_range 30 m
  auto p = PrepareScan(s, ScanPrepOptions{.median_window = 1});
  ASSERT_TRUE(p.ok());
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(p->Valid(i));
  EXPECT_NE(p->segment[49], p->segment[50]);
  EXPECT_EQ(p->segment[20], p->segment[49]);
  EXPECT_EQ(p->valid, 90);
}

TEST(PrepareScan, DropsShortSegmentsAndRejectsBadInput) {
  LaserScan s = FlatScan(100, LaserScan::kNoReturn);
  s.ranges[10] = s.ranges[11] = 1.0f;  // a 2-point segment
  auto p = PrepareScan(s, ScanPrepOptions{.median_window = 1});
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->valid, 0);
  LaserScan bad = FlatScan(10, 1.0f);
  bad.angle_increment = 0;
  EXPECT_FALSE(PrepareScan(bad).ok());
  EXPECT_FALSE(PrepareScan(LaserScan{}).ok());
  bad = FlatScan(10, 1.0f);
  bad.ranges[3] = std::nanf("");  // never produced by robot/, still no crash
  EXPECT_TRUE(PrepareScan(bad).ok());
  EXPECT_FALSE(PrepareScan(FlatScan(10, 1.0f), ScanPrepOptions{.median_window = 4}).ok());
}

TEST(CombineScans, FrontAndRearGiveOne360ScanAboutTheBase) {
  std::mt19937 rng(7);
  const PolygonRoom room = testing::RandomRoom(rng);
  LaserModel f = testing::UrgFront(), r = testing::UrgRear();
  f.sigma = r.sigma = 0;
  const Pose2 X_WB{0.2, -0.1, 0.3};
  const LaserScan sf = CastScan(room, X_WB, f, rng), sr = CastScan(room, X_WB, r, rng);
  auto c = CombineScans({&sf, &sr});
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->size(), 1364);
  EXPECT_TRUE(c->full_circle);
  EXPECT_GT(c->valid, 1100);
  // Every combined range is the room's range from the base centre (walls are
  // straight, so the resampling is exact up to float rounding).
  int checked = 0, bad = 0;
  for (int j = 0; j < c->size(); ++j) {
    if (!c->Valid(j)) continue;
    const double truth = room.Cast({X_WB.x, X_WB.y}, X_WB.theta + c->Bearing(j));
    ++checked;
    if (std::abs(truth - c->range[j]) > 0.005) ++bad;
  }
  EXPECT_GT(checked, 1100);
  // Bins behind an occluding corner may see the far wall from one laser only.
  EXPECT_LT(bad, checked / 50);
}

// Counts the valid bins of `s` (origin at X_WB X_BS) whose range is off the
// room's range on that bearing by more than `tol_m`.
std::pair<int, int> OffBins(const PolarScan& s, const PolygonRoom& room, const Pose2& X_WB, double tol_m) {
  const Pose2 X_WS = X_WB * s.X_BS;
  int checked = 0, off = 0;
  for (int j = 0; j < s.size(); ++j) {
    if (!s.Valid(j)) continue;
    ++checked;
    off += std::abs(room.Cast({X_WS.x, X_WS.y}, X_WS.theta + s.Bearing(j)) - s.range[j]) > tol_m;
  }
  return {checked, off};
}

// A noise-free URG-04LX scan of random room `seed`, swept during `motion`,
// and the base's pose at its stamp.
struct SweptScan {
  PolygonRoom room;
  Pose2 X_WB;
  LaserScan scan;
};
SweptScan SweepInRandomRoom(unsigned seed, const ScanMotion& motion) {
  std::mt19937 rng(seed);
  SweptScan s{testing::RandomRoom(rng), {0.1, -0.2, 0.4 * seed}, {}};
  LaserModel m = testing::UrgFront();
  m.sigma = 0;
  m.time_increment = 0.1 / 1024;
  s.scan = CastScan(s.room, s.X_WB, m, rng, motion);
  return s;
}

// A URG-04LX sweeps its 682 beams in 67 ms. On a base driving at 0.5 m/s and
// turning at 1 rad/s its last beam is taken 3.3 cm and 3.8 degrees on from the
// first; with the motion, PrepareScan puts every beam where the laser was at
// the stamp (the room's ranges from there, within the 5 mm of a resampling).
TEST(PrepareScan, ASweepingScanIsPutWhereTheLaserWasAtItsStamp) {
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const ScanMotion motion{Pose2::Identity(), 0.5, 1.0};
    const auto [room, X_WB, swept] = SweepInRandomRoom(seed, motion);
    const auto as_came = PrepareScan(swept);
    const auto put = PrepareScan(swept, {}, motion);
    ASSERT_TRUE(as_came.ok() && put.ok());
    const auto [n0, off0] = OffBins(*as_came, room, X_WB, 0.005);
    const auto [n1, off1] = OffBins(*put, room, X_WB, 0.005);
    EXPECT_GT(n1, n0 * 95 / 100) << "seed " << seed;
    EXPECT_GT(off0, n0 / 2) << "seed " << seed;   // the sweep is seen: most beams are off
    EXPECT_LT(off1, n1 / 40) << "seed " << seed;  // edges of occluders only
  }
}

// The resampling on the scan's own grid keeps every bin: a sweep of a base
// that hardly moves (1 um/s, not still) comes out as the scan as it came, its
// segments' end bins included. (They were lost where the bearing of a
// segment's end point, computed again, fell a hair inside its bin: 2.8 % of
// the bins of a simulated drive, and short segments whole, such as door
// frames, which the steps along a corridor are measured on; docs/slam.md,
// "A sweep's resampling kept every bin".)
TEST(PrepareScan, ASweepResampledOnItsOwnGridKeepsEveryBin) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    std::mt19937 rng(seed);
    const PolygonRoom room = testing::RandomRoom(rng);
    LaserModel m = testing::UrgFront();
    m.time_increment = 0.1 / 1024;
    const LaserScan scan = CastScan(room, {0.1, -0.2, 0.4 * seed}, m, rng);
    const auto as_came = PrepareScan(scan);
    const auto resampled = PrepareScan(scan, {}, {Pose2::Identity(), 1e-6, 0});
    ASSERT_TRUE(as_came.ok() && resampled.ok());
    EXPECT_EQ(resampled->valid, as_came->valid) << "seed " << seed;
    int differ = 0;
    for (int j = 0; j < as_came->size(); ++j) {
      differ += as_came->Valid(j) != resampled->Valid(j) ||
                std::abs(as_came->range[j] - resampled->range[j]) > 1e-4;
    }
    EXPECT_EQ(differ, 0) << "seed " << seed;
  }
}

// A base ramping its speeds during the sweep (0.2 -> 0.6 m/s, 0 -> 1.2
// rad/s): with the rates' change, each beam is put where the laser was; read
// at the mean rates over the sweep, the beams of its start and end are off.
TEST(PrepareScan, ASweepOfABaseRampingItsSpeedsIsPutWithTheRamp) {
  const double T = 681 * 0.1 / 1024;  // s, first to last beam
  const ScanMotion ramp{Pose2::Identity(), 0.2, 0, 0.4 / T, 1.2 / T};
  // The pose along the ramp against a fine integration of its rates (X_BBt's
  // 64 steps: 4e-8 m off).
  Pose2 fine;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double t = (k + 0.5) * T / n;
    const double heading = 1.2 / T * t * t / 2, ds = (0.2 + 0.4 / T * t) * T / n;
    fine.x += ds * std::cos(heading);
    fine.y += ds * std::sin(heading);
  }
  const Pose2 end = ramp.X_BBt(T);
  EXPECT_NEAR(end.x, fine.x, 1e-7);
  EXPECT_NEAR(end.y, fine.y, 1e-7);
  EXPECT_NEAR(end.theta, 0.6 * T, 1e-12);
  const ScanMotion mean{Pose2::Identity(), 0.4, 0.6};
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const auto [room, X_WB, swept] = SweepInRandomRoom(seed, ramp);
    const auto put = PrepareScan(swept, {}, ramp);
    const auto at_mean = PrepareScan(swept, {}, mean);
    ASSERT_TRUE(put.ok() && at_mean.ok());
    const auto [n0, off0] = OffBins(*at_mean, room, X_WB, 0.005);
    const auto [n1, off1] = OffBins(*put, room, X_WB, 0.005);
    // Measured: 1-2 % of the bins off with the ramp, 56-66 % at the mean rates.
    EXPECT_LT(off1, n1 / 40) << "seed " << seed;  // edges of occluders only
    EXPECT_GT(off0, n0 / 3) << "seed " << seed;
  }
}

// The frame the scan is wanted in: X_BB0 moves its origin exactly (no
// resampling), and two sweeping lasers combine where the base was at each
// one's stamp.
TEST(CombineScans, SweepingLasersCombineWhereTheBaseWasAtEachStamp) {
  std::mt19937 rng(5);
  const PolygonRoom room = testing::RandomRoom(rng);
  LaserModel f = testing::UrgFront(), r = testing::UrgRear();
  f.sigma = r.sigma = 0;
  f.time_increment = r.time_increment = 0.1 / 1024;
  const Pose2 X_WB{0.2, -0.1, 0.3};
  const ScanMotion front{Pose2::Identity(), 0.4, -0.8};
  // The rear laser 50 ms after the front: the base 2 cm on.
  const ScanMotion rear{front.X_BBt(0.05), 0.4, -0.8};
  const LaserScan sf = CastScan(room, X_WB, f, rng, front);
  const LaserScan sr = CastScan(room, X_WB * rear.X_BB0, r, rng, rear);
  const auto still = PrepareScan(sr, {}, {rear.X_BB0, 0, 0});
  ASSERT_TRUE(still.ok());
  EXPECT_EQ(still->X_BS, rear.X_BB0 * sr.X_BL);
  EXPECT_EQ(still->range, PrepareScan(sr)->range);
  auto c = CombineScans({&sf, &sr}, {}, 0, {front, rear});
  auto as_came = CombineScans({&sf, &sr});
  ASSERT_TRUE(c.ok() && as_came.ok()) << c.status().message();
  const auto [n, off] = OffBins(*c, room, X_WB, 0.005);
  const auto [n0, off0] = OffBins(*as_came, room, X_WB, 0.005);
  EXPECT_GT(n, 1100);
  EXPECT_GT(off0, n0 / 2);
  EXPECT_LT(off, n / 40);
  EXPECT_FALSE(CombineScans({&sf, &sr}, {}, 0, {front}).ok());  // one motion per scan
  ScanMotion bad = front;
  bad.turn_radps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(PrepareScan(sf, {}, bad).ok());
  LaserScan bad_dt = sf;
  bad_dt.time_increment = -1e-4f;
  EXPECT_FALSE(PrepareScan(bad_dt).ok());
  bad_dt.time_increment = 0.01f;  // 6.8 s a sweep
  const auto slow = PrepareScan(bad_dt);
  ASSERT_FALSE(slow.ok());
  EXPECT_NE(slow.status().message().find("sweeps for 6.81"), std::string::npos) << slow.status().message();
}

TEST(SeenThrough, FindsThePointsOfAThingThatMovedAndNothingStatic) {
  // A person (0.4 x 0.5 m box) 1.5 m ahead of a URG in a random room moves
  // 0.8 m to the side between two scans taken 0.3 m apart. Placed at the
  // true pose, the points of a that b saw through are a's person points (b
  // looks past where the person stood), never the room's.
  int found = 0, static_flagged = 0, person_bins = 0;
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    const PolygonRoom room = testing::RandomRoom(rng);
    const Pose2 X_WA{0, 0, 0}, X_WB{0.3, 0.05, 0.1};
    LaserModel m = testing::UrgFront();
    m.X_BL = {};  // the laser at the base: rays from the polar origin
    m.range_max = 8.0;
    PolygonRoom ra = room, rb = room;
    ra.AddBox(1.5, 0.4, 0.2, 0.25);
    rb.AddBox(1.5, -0.4, 0.2, 0.25);
    const PolarScan a = PrepareScan(CastScan(ra, X_WA, m, rng)).value();
    const PolarScan b = PrepareScan(CastScan(rb, X_WB, m, rng)).value();
    ASSERT_TRUE(a.single_viewpoint);
    const std::vector<uint8_t> drop = SeenThrough(a, b, X_WB.Between(X_WA), 0.3, 0.05);
    for (int k = 0; k < a.size(); ++k) {
      if (!a.Valid(k)) continue;
      // Whether a's point k is on the person: the room alone reads farther.
      const bool person = room.Cast({0, 0}, a.Bearing(k)) > a.range[k] + 0.1;
      person_bins += person;
      found += person && drop[k];
      static_flagged += !person && drop[k];
    }
  }
  EXPECT_EQ(static_flagged, 0);
  EXPECT_GT(found, 0.9 * person_bins);  // measured 543 of 551
}

TEST(SeenThrough, SaysNothingForCombinedScans) {
  // A combined scan's beams come from lasers off its polar origin: its free
  // space is not the rays from that origin, so it is never used as such.
  std::mt19937 rng(3);
  PolygonRoom ra = testing::RandomRoom(rng), rb = ra;
  ra.AddBox(1.0, 0.0, 0.2, 0.25);
  const PolarScan a = CastCombinedScan(ra, {0, 0, 0}, rng), b = CastCombinedScan(rb, {0, 0, 0}, rng);
  EXPECT_FALSE(b.single_viewpoint);
  const std::vector<uint8_t> drop = SeenThrough(a, b, Pose2::Identity(), 0.3, 0.05);
  EXPECT_EQ(std::count(drop.begin(), drop.end(), 1), 0);
}

struct PairStats {
  int n = 0, ok = 0, within = 0, within_3sigma = 0;
};

// Simulated pairs: true offset up to 0.5 m and 20 degrees, identity guess.
PairStats RunPairs(bool combined, int pairs, uint32_t seed, const PsmOptions& options = {}) {
  std::mt19937 rng(seed);
  const PolarScanMatcher psm(options);
  PairStats st;
  for (int k = 0; k < pairs; ++k) {
    const auto [ref, cur, X_RC] = testing::RandomScanPair(rng, combined);
    const PsmMatch m = psm.Match(ref, cur);
    ++st.n;
    if (!m.ok()) continue;
    ++st.ok;
    const Eigen::Vector3d e(m.X_RC.x - X_RC.x, m.X_RC.y - X_RC.y,
                            NormalizeAngle(m.X_RC.theta - X_RC.theta));
    if (std::hypot(e.x(), e.y()) < 0.02 && std::abs(e.z()) < 0.5 * kDeg) ++st.within;
    // Chi-square with 3 dof: 99 % quantile 11.34.
    if (e.dot(m.covariance.inverse() * e) < 11.34) ++st.within_3sigma;
  }
  return st;
}

TEST(Psm, SimulatedUrgPairsMatchWithin2cmAndHalfDegree) {
  const PairStats st = RunPairs(false, 40, 11);
  // The bench target is 99 %; 40 pairs leave room for one miss.
  EXPECT_GE(st.within, st.n - 1) << st.ok << " ok of " << st.n;
  // A consistent covariance covers the error (chi2 99 % bound) in most matches.
  EXPECT_GE(st.within_3sigma, st.ok * 9 / 10);
}

TEST(Psm, SimulatedCombinedPairsMatchWithin2cmAndHalfDegree) {
  const PairStats st = RunPairs(true, 30, 12);
  EXPECT_GE(st.within, st.n - 1) << st.ok << " ok of " << st.n;
  EXPECT_GE(st.within_3sigma, st.ok * 9 / 10);
}

TEST(Psm, OrientationHypothesesRecoverPairsAWrongFirstHeadingLoses) {
  // 500 pairs up to 0.5 m and 20 degrees apart from an identity guess (the
  // bench's set, seed 7): one heading misses 6 (98.8 %, below the 99 %
  // target), all with a wrong heading at 26-40 % overlap; the retries from
  // the first search's other headings recover 5 of them.
  const PairStats one = RunPairs(false, 500, 7, {.orientation_hypotheses = 1});
  const PairStats three = RunPairs(false, 500, 7);
  EXPECT_GE(three.within, 497) << "of " << three.n;  // 99.4 %: the target with 2 misses to spare
  EXPECT_GT(three.within, one.within + 2);
  EXPECT_GE(three.within_3sigma, three.ok * 9 / 10);
}

TEST(Psm, CorridorCovarianceIsLargeAlongAndSmallAcross) {
  // 40 m featureless corridor 2 m wide (ends beyond the 4 m range).
  const PolygonRoom room = testing::Corridor(40, 2.0);
  std::mt19937 rng(3);
  const double yaw = 0.4;  // corridor axis at 0.4 rad in the reference frame
  const Pose2 X_WR{0, 0.1, -yaw};
  const Pose2 X_RC_true = Pose2{0, 0, -yaw}.Inverse() * Pose2{0.3, 0.1, -yaw + 0.05};
  const Pose2 X_WC = X_WR * X_RC_true;
  const PolarScan ref = CastCombinedScan(room, X_WR, rng), cur = CastCombinedScan(room, X_WC, rng);
  const PsmMatch m = PolarScanMatcher().Match(ref, cur);
  ASSERT_TRUE(m.ok()) << m.why;
  EXPECT_TRUE(m.corridor);
  const Eigen::Vector2d along(std::cos(yaw), std::sin(yaw));  // corridor axis in R
  const Eigen::Vector2d across(-along.y(), along.x());
  EXPECT_GT(std::abs(m.corridor_axis.dot(along)), 0.99);
  const Eigen::Matrix2d c = m.covariance.topLeftCorner<2, 2>();
  const double sigma_along = std::sqrt(along.dot(c * along));
  const double sigma_across = std::sqrt(across.dot(c * across));
  EXPECT_GT(sigma_along, 0.5);
  EXPECT_LT(sigma_across, 0.03);
  // Across the corridor and in heading the match is still accurate, to 3 sigma.
  const Eigen::Vector2d e(m.X_RC.x - X_RC_true.x, m.X_RC.y - X_RC_true.y);
  EXPECT_LT(std::abs(e.dot(across)), 3 * sigma_across);
  EXPECT_LT(std::abs(NormalizeAngle(m.X_RC.theta - X_RC_true.theta)),
            3 * std::sqrt(m.covariance(2, 2)));
}

TEST(Psm, RoomIsNotACorridor) {
  std::mt19937 rng(5);
  const PolygonRoom room = testing::RandomRoom(rng);
  const LaserScan a = CastScan(room, {0, 0, 0}, testing::UrgFront(), rng);
  const LaserScan b = CastScan(room, {0.1, 0.05, 0.05}, testing::UrgFront(), rng);
  const PsmMatch m = PolarScanMatcher().Match(PrepareScan(a).value(), PrepareScan(b).value());
  ASSERT_TRUE(m.ok()) << m.why;
  EXPECT_FALSE(m.corridor);
  EXPECT_LT(std::sqrt(m.covariance(0, 0)), 0.03);
  EXPECT_LT(std::sqrt(m.covariance(1, 1)), 0.03);
}

TEST(Psm, FailureIsAnAnswerWithAReason) {
  std::mt19937 rng(9);
  const PolygonRoom room_a = testing::RandomRoom(rng);
  PolygonRoom room_b;  // a different place: a small triangle-ish room
  room_b.AddPolyline({{-1.2, -0.8}, {2.5, -1.5}, {0.3, 2.0}}, true);
  const LaserScan a = CastScan(room_a, {0, 0, 0}, testing::UrgFront(), rng);
  const LaserScan b = CastScan(room_b, {0, 0, 1.0}, testing::UrgFront(), rng);
  const PolarScanMatcher psm;
  const PsmMatch m = psm.Match(PrepareScan(a).value(), PrepareScan(b).value());
  EXPECT_FALSE(m.ok());
  EXPECT_FALSE(m.why.empty());

  LaserScan empty = a;
  std::fill(empty.ranges.begin(), empty.ranges.end(), LaserScan::kNoReturn);
  const PsmMatch e = psm.Match(PrepareScan(a).value(), PrepareScan(empty).value());
  EXPECT_EQ(e.outcome, PsmOutcome::kTooFewPoints);
  EXPECT_FALSE(e.why.empty());

  const PsmMatch g = psm.Match(PrepareScan(a).value(), PrepareScan(a).value(),
                               Pose2{std::nan(""), 0, 0});
  EXPECT_EQ(g.outcome, PsmOutcome::kBadInput);

  const PsmMatch o = PolarScanMatcher(PsmOptions{.max_iterations = 0})
                         .Match(PrepareScan(a).value(), PrepareScan(a).value());
  EXPECT_EQ(o.outcome, PsmOutcome::kBadInput);
  EXPECT_NE(o.why.find("max_iterations"), std::string::npos);
  PsmOptions bad_settle;
  bad_settle.settle_translation_m = std::nan("");
  EXPECT_FALSE(bad_settle.Validate().ok());
  PsmOptions settling;
  settling.settle_steps = 4;
  EXPECT_TRUE(settling.Validate().ok());
}

TEST(Psm, InitialGuessWidensTheBasin) {
  // 60 degrees off is outside the 20-degree window from identity, but a
  // 10-degree-resolution hint (as place recognition gives) brings it in.
  std::mt19937 rng(21);
  const PolygonRoom room = testing::RandomRoom(rng);
  const Pose2 X_RC{0.2, -0.1, 60 * kDeg};
  const LaserScan a = CastScan(room, {0, 0, 0}, testing::UrgFront(), rng);
  const LaserScan b = CastScan(room, X_RC, testing::UrgFront(), rng);
  const PolarScan ra = PrepareScan(a).value(), rb = PrepareScan(b).value();
  const PolarScanMatcher psm;
  const PsmMatch hinted = psm.Match(ra, rb, Pose2{0, 0, 60 * kDeg + 4 * kDeg});
  ASSERT_TRUE(hinted.ok()) << hinted.why;
  EXPECT_LT(TranslationDistance(hinted.X_RC, X_RC), 0.02);
  EXPECT_LT(RotationDistance(hinted.X_RC, X_RC), 0.5 * kDeg);
  const PsmMatch blind = psm.Match(ra, rb);
  EXPECT_FALSE(blind.ok() && TranslationDistance(blind.X_RC, X_RC) < 0.02 &&
               RotationDistance(blind.X_RC, X_RC) < 0.5 * kDeg);
}

}  // namespace
}  // namespace omnimerge::nav
