#include "sim/urg04lx.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omnimerge::sim {

double UrgOptions::angle_increment() const { return 2 * std::numbers::pi / steps_per_turn; }
double UrgOptions::angle_min() const { return (first_step - front_step) * angle_increment(); }

Status UrgOptions::Validate() const {
  if (steps_per_turn < 4) return InvalidArgument("laser.steps_per_turn must be at least 4");
  if (!(first_step >= 0 && first_step <= last_step && last_step < steps_per_turn)) {
    return InvalidArgument("laser: need 0 <= first_step <= last_step < steps_per_turn");
  }
  if (front_step < 0 || front_step >= steps_per_turn) {
    return InvalidArgument("laser.front_step must be in [0, steps_per_turn)");
  }
  if (!(rate_hz > 0 && std::isfinite(rate_hz))) return InvalidArgument("laser.rate must be > 0 Hz");
  if (!(range_min_m >= 0 && range_min_m < range_max_m && std::isfinite(range_max_m))) {
    return InvalidArgument("laser: need 0 <= range_min < range_max (finite)");
  }
  if (!(device_max_m >= range_max_m)) {
    return InvalidArgument("laser.range_max (" + std::to_string(range_max_m) +
                           " m) exceeds the device maximum (" + std::to_string(device_max_m) +
                           " m)");
  }
  if (!(sigma_near_m >= 0 && sigma_far_fraction >= 0 && near_limit_m >= 0 &&
        noise_truncation_sigmas >= 0)) {
    return InvalidArgument("laser noise parameters must be >= 0");
  }
  if (!(max_incidence_deg > 0 && max_incidence_deg <= 90)) {
    return InvalidArgument("laser.max_incidence must be in (0, 90] deg");
  }
  return Status::Ok();
}

void FillUrgScan(const UrgOptions& o, const std::vector<BeamTruth>& truth, Rng* rng,
                 LaserScan* scan) {
  scan->angle_min = static_cast<float>(o.angle_min());
  scan->angle_increment = static_cast<float>(o.angle_increment());
  scan->range_min = static_cast<float>(o.range_min_m);
  scan->range_max = static_cast<float>(o.range_max_m);
  scan->ranges.resize(truth.size());
  const double min_strength = std::cos(o.max_incidence_deg * std::numbers::pi / 180);
  for (size_t i = 0; i < truth.size(); ++i) {
    const double r = truth[i].distance;
    if (!(r <= o.range_max_m) || r < o.range_min_m || truth[i].strength < min_strength) {
      scan->ranges[i] = LaserScan::kNoReturn;
      continue;
    }
    double reading = r;
    if (o.noise) reading += o.Sigma(r) * rng->TruncatedNormal(o.noise_truncation_sigmas);
    reading = std::clamp(reading, o.range_min_m, o.range_max_m);
    if (o.quantize_mm) {
      reading = std::round(reading * 1000) / 1000;
      reading = std::clamp(reading, std::ceil(o.range_min_m * 1000) / 1000,
                           std::floor(o.range_max_m * 1000) / 1000);
    }
    scan->ranges[i] = static_cast<float>(reading);
  }
}

}  // namespace omnimerge::sim
