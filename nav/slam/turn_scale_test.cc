#include "nav/slam/turn_scale.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace omnimerge::nav {
namespace {

// Steps turning 0.02-0.12 rad either way in runs of one sign, measured with
// noise `sigma` rad per step; a fraction `wrong` of the measured turns is
// anything within +-0.5 rad (a wrong match).
void Feed(TurnScaleEstimator& e, double k, int steps, double sigma, double wrong, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> turn(0.02, 0.12), any(-0.5, 0.5), u(0, 1);
  std::normal_distribution<double> n(0, sigma);
  double sign = 1;
  for (int i = 0; i < steps; ++i) {
    if (i % 20 == 0) sign = -sign;
    const double o = sign * turn(rng);
    e.Add(o, u(rng) < wrong ? any(rng) : k * o + n(rng));
  }
}

// A chunk of 0.5 rad or more, its measured turn off by about
// sigma sqrt(7 steps) = 0.008 rad: its ratio by 1.6 %; the 64 chunks pooled
// by about 1.6 % / 8 = 0.2 %, a few times that where a wrong match within
// 0.1 of the median stays in (one chunk in ten is hit by one).
TEST(TurnScale, TheMedianOfChunksFindsTheScaleDespiteWrongMatches) {
  for (const double k : {0.8, 1.0, 1.25}) {
    TurnScaleEstimator e;
    Feed(e, k, 3000, 0.003, 0.02, 7);
    ASSERT_TRUE(e.calibrated()) << k;
    EXPECT_EQ(e.samples(), TurnScaleOptions{}.window);
    EXPECT_NEAR(e.scale(), k, 0.01) << k;
  }
}

TEST(TurnScale, NoEstimateBeforeEnoughChunksOrOutsideTheCredibleRange) {
  TurnScaleEstimator e;
  EXPECT_EQ(e.scale(), 1);
  Feed(e, 0.8, 20, 0.003, 0, 1);  // 20 steps of 0.07 rad: 2 chunks of 8
  EXPECT_FALSE(e.calibrated());
  EXPECT_EQ(e.scale(), 1);
  // A measurement that never turns (odometry turning a base that does not):
  // the median is 0, outside [0.5, 2].
  TurnScaleEstimator still;
  for (int i = 0; i < 500; ++i) still.Add(0.1, 0.0);
  EXPECT_GE(still.samples(), TurnScaleOptions{}.min_samples);
  EXPECT_FALSE(still.calibrated());
  EXPECT_EQ(still.scale(), 1);
}

TEST(TurnScale, BrokenChunksAndWigglesGiveNoRatio) {
  TurnScaleEstimator e;
  // Every chunk broken before it turns 0.5 rad.
  for (int i = 0; i < 400; ++i) {
    e.Add(0.1, 0.08);
    if (i % 4 == 3) e.Break();
  }
  // A wiggle about a straight line never turns 0.5 rad either way.
  for (int i = 0; i < 400; ++i) e.Add(i % 2 ? 0.1 : -0.1, i % 2 ? 0.08 : -0.08);
  // Non-finite steps break the chunk and are not counted.
  for (int i = 0; i < 400; ++i) e.Add(0.1, i % 3 == 2 ? std::nan("") : 0.08);
  EXPECT_EQ(e.samples(), 0);
  EXPECT_FALSE(e.calibrated());
}

TEST(TurnScale, TheWindowFollowsAScaleThatChanges) {
  TurnScaleEstimator e;
  Feed(e, 1.0, 2000, 0.003, 0, 3);
  EXPECT_NEAR(e.scale(), 1.0, 0.01);
  Feed(e, 0.9, 2000, 0.003, 0, 4);  // more than a window of chunks
  EXPECT_NEAR(e.scale(), 0.9, 0.01);
}

TEST(TurnScale, OptionsAreValidated) {
  EXPECT_TRUE(TurnScaleOptions{}.Validate().ok());
  EXPECT_FALSE(TurnScaleOptions{.chunk_rad = 0}.Validate().ok());
  EXPECT_FALSE(TurnScaleOptions{.chunk_rad = std::nan("")}.Validate().ok());
  EXPECT_FALSE(TurnScaleOptions{.max_chunk_steps = 0}.Validate().ok());
  EXPECT_FALSE((TurnScaleOptions{.window = 4, .min_samples = 8}.Validate().ok()));
  EXPECT_FALSE(TurnScaleOptions{.min_scale = 1.0}.Validate().ok());
  EXPECT_FALSE(TurnScaleOptions{.max_scale = 0.9}.Validate().ok());
}

}  // namespace
}  // namespace omnimerge::nav
