#include "robot/time.h"

#include <limits>

#include <gtest/gtest.h>

namespace omnimerge {
namespace {

TEST(Time, IntegerTicksAreExactAndOrdered) {
  const Time t = Time::FromSeconds(1.5);
  EXPECT_EQ(t.nanoseconds(), 1'500'000'000);
  EXPECT_EQ((t + Duration::FromMilliseconds(100)).nanoseconds(), 1'600'000'000);
  EXPECT_EQ((Time::FromSeconds(2.0) - t), Duration::FromMilliseconds(500));
  EXPECT_LT(t, t + Duration::FromNanoseconds(1));
  // 10 Hz for an hour accumulates no rounding error.
  Time acc;
  for (int i = 0; i < 36000; ++i) acc += Duration::FromMilliseconds(100);
  EXPECT_EQ(acc, Time::FromSeconds(3600.0));
  EXPECT_EQ(Duration::FromSeconds(-0.25).nanoseconds(), -250'000'000);
}

// Seconds past the ticks' reach overflowed int64 (undefined behaviour; found
// by robot/fuzz/carmen_fuzz.cc on a stamp of 1e18 s): they saturate, and NaN
// is 0, so a bad value can never wrap round to a time far on the other side.
TEST(Time, SecondsPastTheTicksReachSaturate) {
  EXPECT_EQ(Duration::FromSeconds(1e18).nanoseconds(), 9'200'000'000'000'000'000);
  EXPECT_EQ(Duration::FromSeconds(-1e300).nanoseconds(), -9'200'000'000'000'000'000);
  EXPECT_EQ(Duration::FromSeconds(std::numeric_limits<double>::infinity()).nanoseconds(),
            9'200'000'000'000'000'000);
  EXPECT_EQ(Duration::FromSeconds(std::numeric_limits<double>::quiet_NaN()).nanoseconds(), 0);
  EXPECT_EQ(Time::FromSeconds(9.1e9).nanoseconds(), 9'100'000'000'000'000'000);  // still exact inside
  EXPECT_LT(Time::FromSeconds(-1e19), Time::FromSeconds(1e19));
}

}  // namespace
}  // namespace omnimerge
