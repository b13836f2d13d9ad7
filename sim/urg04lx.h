// The Hokuyo URG-04LX as the simulator models it.
//
// Geometry (URG-04LX SCIP 2.0 specification): 1024 steps per turn, steps
// 44..725 measured (682 beams, 360/1024 = 0.3515625 deg apart, about 240 deg),
// step 384 looks forward along the laser's x axis. 10 Hz. The device reports
// 20..5600 mm; the seeds' robot uses 4 m as its usable maximum (range_max_m).
//
// Reading of each beam, from the exact distance r to the first surface:
//   - no return (+inf) when r > range_max_m (nothing within the usable
//     maximum), when r < range_min_m (the device's error code for too close),
//     or when the return is too weak: reflectivity * cos(incidence) <
//     cos(max_incidence_deg) (grazing angles, black surfaces);
//   - otherwise r + e, e ~ N(0, sigma(r)^2) truncated at
//     +-noise_truncation_sigmas * sigma(r), with sigma(r) = sigma_near_m for
//     r < near_limit_m and sigma_far_fraction * r beyond (the datasheet's
//     "+-10 mm below 1 m, 1 % of the distance beyond", read as a standard
//     deviation, with the tails cut at 3 sigma by default so a reading is never
//     further off than that); then clamped to [range_min_m, range_max_m] and
//     rounded to whole millimetres as the device reports them.
// The no-return decision uses the true distance, so "no return" happens
// exactly where the surface is beyond range.
// The sweep: the mirror turns once per scan (1 / rate_hz), so consecutive
// steps are 1 / (rate_hz * steps_per_turn) apart (97.7 us) and the 682
// beams take 66.5 ms. With `sweep` each beam is cast from where the base is
// at its time and the scan is delivered when its last beam is taken, stamped
// with its first (LaserScan::time_increment); without, the whole scan is
// taken from one pose, as before (the default: the tests' drives).
#pragma once

#include <vector>

#include "robot/measurements.h"
#include "robot/status.h"
#include "sim/rng.h"

namespace omnimerge::sim {

struct UrgOptions {
  int steps_per_turn = 1024;      // steps per revolution
  int first_step = 44;            // first measured step
  int last_step = 725;            // last measured step
  int front_step = 384;           // step along the laser's x axis
  double rate_hz = 10;            // Hz, scans per second
  double range_min_m = 0.02;      // m, closer readings are errors (no return)
  double range_max_m = 4.0;       // m, usable maximum (the device reports up to 5.6 m)
  double device_max_m = 5.6;      // m, the device's own reporting limit
  double sigma_near_m = 0.010;    // m, standard deviation below near_limit_m
  double near_limit_m = 1.0;      // m
  double sigma_far_fraction = 0.01;  // fraction of the distance, beyond near_limit_m
  double noise_truncation_sigmas = 3.0;  // tails cut here; 0 = untruncated Gaussian
  double max_incidence_deg = 80;  // deg, weakest return seen (reflectivity 1)
  bool quantize_mm = true;        // round readings to whole millimetres
  bool noise = true;              // false: exact ranges (still quantised)
  bool sweep = false;             // beams one after another as the mirror turns (see above); false: one pose

  int beams() const { return last_step - first_step + 1; }
  double time_increment() const { return 1.0 / (rate_hz * steps_per_turn); }  // s, step to step
  double sweep_s() const { return (beams() - 1) * time_increment(); }         // s, first beam to last
  double angle_increment() const;  // rad
  double angle_min() const;        // rad, of beam 0 (= first_step)
  // Standard deviation of the reading at true distance r (m -> m).
  double Sigma(double r) const {
    return r < near_limit_m ? sigma_near_m : sigma_far_fraction * r;
  }
  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("steps_per_turn", steps_per_turn, "steps");
    v("first_step", first_step, "step");
    v("last_step", last_step, "step");
    v("front_step", front_step, "step");
    v("rate", rate_hz, "Hz");
    v("range_min", range_min_m, "m");
    v("range_max", range_max_m, "m");
    v("device_max", device_max_m, "m");
    v("sigma_near", sigma_near_m, "m");
    v("near_limit", near_limit_m, "m");
    v("sigma_far_fraction", sigma_far_fraction, "fraction of range");
    v("noise_truncation", noise_truncation_sigmas, "sigmas");
    v("max_incidence", max_incidence_deg, "deg");
    v("quantize_mm", quantize_mm, "bool");
    v("noise", noise, "bool");
    v("sweep", sweep, "bool");
  }
};

// One beam's geometry as the ray caster found it.
struct BeamTruth {
  double distance = 0;   // m, +inf when nothing within range
  double strength = 0;   // reflectivity * |cos(incidence)|, in [0, 1]
};

// Turns exact beam distances into the device's readings (see header comment);
// `scan` gets angle_min, angle_increment, range_min, range_max and ranges.
void FillUrgScan(const UrgOptions& options, const std::vector<BeamTruth>& truth, Rng* rng,
                 LaserScan* scan);

}  // namespace omnimerge::sim
