// Wheel odometry with the error model of seed 000 (Tungadi et al. 2010,
// Sec. III-A: "additive white noise on the wheel separation as well as the
// left and right wheel distance measurements", after their ref. [15], Kleeman).
//
// Per physics step the encoders give the true wheel travel dL, dR (m; from
// the base dynamics, so a spinning wheel already reports travel the base did
// not make: slip on contact). The odometry sees
//   dL' = (1 + bias_left)  dL + nL,   nL ~ N(0, sigma_left^2  |dL|)
//   dR' = (1 + bias_right) dR + nR,   nR ~ N(0, sigma_right^2 |dR|)
//   dtheta' = (dR' - dL') / (b (1 + bias_separation)) + nb,
//             nb ~ N(0, sigma_separation^2 |(dR - dL) / b|)
// Variances grow with the distance (or, for nb, the angle) travelled, so they
// are the integrals of white noise on the wheel speeds and do not depend on
// the physics rate. nb is our reading of "white noise on the wheel
// separation": an error db of the separation changes the heading increment by
// -dtheta db / b; we model its effect directly as heading noise whose variance
// grows with the angle turned (sigma_separation in sqrt(rad)). bias_* are the
// optional systematic errors (wheel radius and separation calibration).
// The pose X_OB integrates (d = (dL' + dR') / 2) along the mid-step heading.
// The wheel distances the odometry messages carry are dL', dR' with the
// separation bias folded in (their difference divided by 1 + bias_separation,
// their mean kept), so a reader with the nominal b turns as X_OB does; the
// separation noise nb is in X_OB only.
//
// (Noise variances scale with the TRUE travel, so a straight run gets no
// separation noise and the statistics are exact.) Expected drift of a straight
// run of length D, no bias (derivation in docs/sim.md):
//   Var(along) = (sigma_l^2 + sigma_r^2) D / 4
//   Var(heading) = (sigma_l^2 + sigma_r^2) D / b^2
//   Var(lateral) ~= (sigma_l^2 + sigma_r^2) D^3 / (3 b^2)
// and of a turn on the spot by angle A: Var(heading) =
//   (sigma_l^2 + sigma_r^2) |A| / (2 b) + sigma_separation^2 |A|.
#pragma once

#include "robot/measurements.h"
#include "robot/status.h"
#include "sim/rng.h"

namespace omnimerge::sim {

struct OdometryNoise {
  double sigma_left = 0.005;        // m / sqrt(m): std of the left distance error after 1 m
  double sigma_right = 0.005;       // m / sqrt(m)
  double sigma_separation = 0.01;   // sqrt(rad): std of the heading error after turning 1 rad
  double bias_left = 0;             // fraction: systematic scale error of the left wheel
  double bias_right = 0;            // fraction
  double bias_separation = 0;       // fraction: separation used = b (1 + bias_separation)
  double rate_hz = 10;              // Hz, odometry messages per second
  bool noise = true;                // false: exact encoder distances (biases still apply)

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("sigma_left", sigma_left, "m/sqrt(m)");
    v("sigma_right", sigma_right, "m/sqrt(m)");
    v("sigma_separation", sigma_separation, "sqrt(rad)");
    v("bias_left", bias_left, "fraction");
    v("bias_right", bias_right, "fraction");
    v("bias_separation", bias_separation, "fraction");
    v("rate", rate_hz, "Hz");
    v("noise", noise, "bool");
  }
};

// The integrating part of the odometry (copyable state).
struct OdometryState {
  Pose2 X_OB;            // integrated pose of the base in the odometry frame
  double left_m = 0;     // m, measured left travel since the last message
  double right_m = 0;    // m, measured right travel since the last message
  bool operator==(const OdometryState&) const = default;
};

// Adds one physics step of true wheel travel (m) with the noise model above.
void AddWheelTravel(const OdometryNoise& noise, double wheel_base_m, double true_left_m,
                    double true_right_m, Rng* rng, OdometryState* state);

// The message for time `stamp`; resets the per-message travel.
Odometry TakeOdometry(Time stamp, OdometryState* state);

}  // namespace omnimerge::sim
