#include "robot/time.h"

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

}  // namespace
}  // namespace omnimerge
