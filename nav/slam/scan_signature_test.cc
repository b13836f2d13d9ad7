#include "nav/slam/scan_signature.h"

#include <gtest/gtest.h>

#include <random>

#include "nav/scan/testing/polygon_room.h"

namespace omnimerge::nav {
namespace {

using testing::CastCombinedScan;

TEST(ScanSignature, SamePlaceIsCloserThanOtherRoomsAndGivesTheHeading) {
  std::mt19937 rng(21);
  const testing::PolygonRoom room = testing::RandomRoom(rng);
  const PolarScan a = CastCombinedScan(room, {0, 0, 0}, rng);
  const double heading = 0.3;  // rad
  const PolarScan b = CastCombinedScan(room, {0.1, -0.05, heading}, rng);
  const SignatureMatch same = CompareSignatures(MakeScanSignature(a), MakeScanSignature(b));
  // Heading to within one 5-degree bin.
  EXPECT_NEAR(same.theta_rad, heading, 0.0873);
  int farther = 0;
  for (int k = 0; k < 10; ++k) {
    const testing::PolygonRoom other = testing::RandomRoom(rng);
    const PolarScan c = CastCombinedScan(other, {0, 0, 0}, rng);
    farther += CompareSignatures(MakeScanSignature(a), MakeScanSignature(c)).distance_m > same.distance_m;
  }
  EXPECT_EQ(farther, 10);
}

TEST(ScanSignature, DifferentGridsAreNotComparable) {
  std::mt19937 rng(2);
  const testing::PolygonRoom room = testing::RandomRoom(rng);
  const PolarScan a = CastCombinedScan(room, {0, 0, 0}, rng);
  const PolarScan f = PrepareScan(testing::CastScan(room, {0, 0, 0}, testing::UrgFront(), rng)).value();
  EXPECT_FALSE(std::isfinite(CompareSignatures(MakeScanSignature(a), MakeScanSignature(f)).distance_m));
  ScanSignatureOptions bad;
  bad.bin_rad = 0;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::nav
