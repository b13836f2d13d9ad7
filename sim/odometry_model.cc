#include "sim/odometry_model.h"

#include <cmath>

namespace omnimerge::sim {

Status OdometryNoise::Validate() const {
  for (double s : {sigma_left, sigma_right, sigma_separation}) {
    if (!(s >= 0 && std::isfinite(s))) return InvalidArgument("odometry sigmas must be >= 0");
  }
  for (double b : {bias_left, bias_right, bias_separation}) {
    if (!(b > -0.5 && b < 0.5)) return InvalidArgument("odometry biases must be in (-0.5, 0.5)");
  }
  if (!(rate_hz > 0 && std::isfinite(rate_hz))) return InvalidArgument("odometry.rate must be > 0 Hz");
  return Status::Ok();
}

void AddWheelTravel(const OdometryNoise& n, double b, double dl, double dr, Rng* rng,
                    OdometryState* s) {
  double ml = (1 + n.bias_left) * dl;
  double mr = (1 + n.bias_right) * dr;
  if (n.noise) {
    ml += n.sigma_left * std::sqrt(std::abs(dl)) * rng->Normal();
    mr += n.sigma_right * std::sqrt(std::abs(dr)) * rng->Normal();
  }
  if (n.bias_separation != 0) {
    // The separation error as a reader of the wheel distances with the
    // nominal separation b sees it: their difference scaled.
    const double d = 0.5 * (ml + mr), half = 0.5 * (mr - ml) / (1 + n.bias_separation);
    ml = d - half;
    mr = d + half;
  }
  double dtheta = (mr - ml) / b;
  if (n.noise) dtheta += n.sigma_separation * std::sqrt(std::abs((dr - dl) / b)) * rng->Normal();
  const double d = 0.5 * (ml + mr);
  const double mid = s->X_OB.theta + 0.5 * dtheta;
  s->X_OB.x += d * std::cos(mid);
  s->X_OB.y += d * std::sin(mid);
  s->X_OB.theta = NormalizeAngle(s->X_OB.theta + dtheta);
  s->left_m += ml;
  s->right_m += mr;
}

Odometry TakeOdometry(Time stamp, OdometryState* s) {
  Odometry o;
  o.stamp = stamp;
  o.left_m = s->left_m;
  o.right_m = s->right_m;
  o.X_OB = s->X_OB;
  s->left_m = s->right_m = 0;
  return o;
}

}  // namespace omnimerge::sim
