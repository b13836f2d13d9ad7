#include "nav/slam/ekf_slam.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <random>

#include "nav/scan/testing/polygon_room.h"
#include "robot/differential_drive.h"

namespace omnimerge::nav {
namespace {

using testing::PolygonRoom;

PolygonRoom LoopRoom() {
  PolygonRoom room;
  room.AddPolyline({{-4, -3}, {4, -3}, {4, 3}, {1, 3}, {1, 3.6}, {-1, 3.6}, {-1, 3}, {-4, 3}},
                   true);
  room.AddBox(0, 0, 1.2, 0.8);  // the loop goes around this block
  room.AddBox(-3.2, -2.3, 0.3, 0.3, 0.4);
  room.AddBox(3.1, 2.2, 0.25, 0.4, 0.2);
  room.AddBox(2.9, -2.2, 0.2, 0.2);
  return room;
}

struct Drive {
  std::vector<Pose2> truth;   // X_WB at each scan
  Pose2 start;                // X_WB where the filter started (its map frame)
  double odom_only_final_error = 0;
};

// Which lasers RunLoop feeds, and when the rear one scans.
enum class Rear {
  kNone,              // the front laser only
  kWithFront,         // front and rear scan together
  kLeadsFront,        // the rear scans half a step (50 ms) before the front, and arrives then
  kLeadsFrontLate,    // ... but arrives with the front scan, after the odometry of the half step
  kLeadsFrontMisstamped,  // ... late and stamped like the front: no clock tells it apart
};

// Whether the lasers sweep (URG-04LX: 682 beams in 66.5 ms) and say so.
enum class Sweep {
  kNone,    // every beam at the stamp
  kTold,    // each scan taken over the first 66.5 ms of the step after it, time_increment set
  kUntold,  // ... the same beams, time_increment 0
};

// Drives a rectangle loop around the central block `laps` times; scans at
// every 5 cm / small turn step, odometry noise drawn from the filter's own
// wheel model (left/right distance and wheel separation). `after_step(k)`,
// when given, runs after step k's scans. With the rear laser leading, each
// step is driven as two halves with an odometry message each. A sweeping
// scan (front and rear together only) is fed before the odometry of the step
// it is taken in, as a laser sends it 67 ms into the step. The encoders
// report the difference of the two wheels' travel `turn_scale_error` times
// what it is (their mean as it is): a wheel separation that is not the one
// the filter reads them with.
Drive RunLoop(EkfSlam& slam, const PolygonRoom& room, int laps, uint32_t seed, Rear rear,
              const std::function<void(int)>& after_step = nullptr, Sweep sweep = Sweep::kNone,
              double turn_scale_error = 1) {
  std::mt19937 rng(seed);
  const WheelNoise& wn = slam.options().odometry;
  std::normal_distribution<double> N(0, 1);
  Drive d;
  Pose2 truth{-2.2, -1.7, 0};
  Pose2 odo = truth;
  d.start = truth;
  const double b = wn.wheel_base_m;
  int64_t t_ns = 0;
  const auto move = [&](double ds, double dth, int64_t dt_ns) {
    truth = truth * Pose2{ds * std::cos(dth / 2), ds * std::sin(dth / 2), dth};
    // Encoders see the wheel travel of the true (noisy) wheel separation,
    // plus noise on each wheel: the filter's error model.
    const double nb = b + N(rng) * std::sqrt(wn.base_var_per_m * std::abs(ds) + 1e-12);
    double dl = ds - dth * nb / 2, dr = ds + dth * nb / 2;
    dl += N(rng) * std::sqrt(wn.left_var_per_m * std::abs(dl));
    dr += N(rng) * std::sqrt(wn.right_var_per_m * std::abs(dr));
    if (turn_scale_error != 1) {
      const double mean = (dl + dr) / 2, half = turn_scale_error * (dr - dl) / 2;
      dl = mean - half;
      dr = mean + half;
    }
    const double mds = (dl + dr) / 2, mdth = (dr - dl) / b;
    odo = odo * Pose2{mds * std::cos(mdth / 2), mds * std::sin(mdth / 2), mdth};
    Odometry o;
    t_ns += dt_ns;
    o.stamp = Time::FromNanoseconds(t_ns);
    o.left_m = dl;
    o.right_m = dr;
    o.X_OB = odo;
    return o;
  };
  // The step after the current one (a sweeping scan is taken during it).
  std::pair<double, double> next{0, 0};
  const auto cast = [&](testing::LaserModel laser) {
    laser.time_increment = sweep == Sweep::kNone ? 0 : 0.1 / 1024;
    const ScanMotion motion{Pose2::Identity(), next.first / 0.1, next.second / 0.1};
    LaserScan s = testing::CastScan(room, truth, laser, rng, motion);
    s.stamp = Time::FromNanoseconds(t_ns);
    if (sweep == Sweep::kUntold) s.time_increment = 0;
    return s;
  };
  auto step = [&](double ds, double dth) {
    if (rear != Rear::kNone && rear != Rear::kWithFront) {
      slam.AddOdometry(move(ds / 2, dth / 2, 50'000'000));
      LaserScan r = cast(testing::UrgRear());
      if (rear == Rear::kLeadsFront) slam.AddScan("laser_rear", r);
      slam.AddOdometry(move(ds / 2, dth / 2, 50'000'000));
      if (rear == Rear::kLeadsFrontMisstamped) r.stamp = Time::FromNanoseconds(t_ns);
      if (rear != Rear::kLeadsFront) slam.AddScan("laser_rear", r);
      slam.AddScan("laser_front", cast(testing::UrgFront()));
    } else {
      slam.AddOdometry(move(ds, dth, 100'000'000));
      slam.AddScan("laser_front", cast(testing::UrgFront()));
      if (rear == Rear::kWithFront) slam.AddScan("laser_rear", cast(testing::UrgRear()));
    }
    d.truth.push_back(truth);
    if (after_step) after_step(static_cast<int>(d.truth.size()) - 1);
  };
  const double legs[2] = {4.4, 3.4};
  std::vector<std::pair<double, double>> steps;  // (ds m, dth rad) of each 100 ms step
  for (int lap = 0; lap < laps; ++lap) {
    for (int leg = 0; leg < 4; ++leg) {
      const double len = legs[leg % 2];
      for (double s = 0; s < len - 1e-9; s += 0.05) steps.push_back({0.05, 0});
      for (int k = 0; k < 18; ++k) steps.push_back({0, std::numbers::pi / 2 / 18});
    }
  }
  for (size_t k = 0; k < steps.size(); ++k) {
    next = sweep != Sweep::kNone && k + 1 < steps.size() ? steps[k + 1] : std::pair<double, double>{0, 0};
    step(steps[k].first, steps[k].second);
  }
  d.odom_only_final_error = TranslationDistance(odo, truth);
  return d;
}

EkfSlamOptions TestOptions(bool combined) {
  EkfSlamOptions o;
  if (!combined) o.lasers = {"laser_front"};
  o.prep.max_range_m = 4.0;
  return o;
}

// Configured for two lasers, fed one: the filter learns that from the first
// four scans, and the scans and odometry of that time are replayed in order
// once it knows, so none is lost and the first ones sit where they were taken.
TEST(EkfSlam, ScansWhileDecidingSingleOrCombinedAreNotLost) {
  EkfSlamOptions o = TestOptions(true);
  auto slam = EkfSlam::Create(o);
  ASSERT_TRUE(slam.ok());
  const Drive d = RunLoop(*slam, LoopRoom(), 1, 7, Rear::kNone);
  ASSERT_EQ(slam->nodes().size(), d.truth.size());
  for (size_t k = 0; k < 8; ++k) {
    // 5 cm steps, odometry noise of the filter's own wheel model: millimetres.
    EXPECT_LT(TranslationDistance(slam->nodes()[k].X_MB, d.start.Between(d.truth[k])), 0.02) << k;
  }
}

// A recording that ends before the filter could tell (three scans of one
// laser, two configured): the held scans are processed at the end of input.
TEST(EkfSlam, AnInputShorterThanTheLaserDecisionIsProcessedAtItsEnd) {
  auto slam = EkfSlam::Create(TestOptions(true));
  ASSERT_TRUE(slam.ok());
  std::mt19937 rng(3);
  for (int k = 0; k < 3; ++k) {
    Odometry o;
    o.stamp = Time::FromNanoseconds(100'000'000LL * (k + 1));
    o.left_m = o.right_m = k > 0 ? 0.05 : 0.0;
    o.X_OB = Pose2{0.05 * k, 0, 0};
    slam->AddOdometry(o);
    LaserScan f = testing::CastScan(LoopRoom(), Pose2{-2.2 + 0.05 * k, -1.7, 0}, testing::UrgFront(), rng);
    f.stamp = o.stamp;
    slam->AddScan("laser_front", f);
  }
  EXPECT_EQ(slam->nodes().size(), 0u);  // still deciding
  slam->EndOfInput();
  ASSERT_EQ(slam->nodes().size(), 3u);
  EXPECT_LT(TranslationDistance(slam->nodes()[2].X_MB, Pose2{0.1, 0, 0}), 0.02);
  slam->EndOfInput();  // nothing held: no change
  EXPECT_EQ(slam->nodes().size(), 3u);
}

void CheckLoop(bool combined) {
  auto slam = EkfSlam::Create(TestOptions(combined));
  ASSERT_TRUE(slam.ok());
  const Drive d = RunLoop(*slam, LoopRoom(), 2, 42, combined ? Rear::kWithFront : Rear::kNone);
  ASSERT_EQ(slam->nodes().size(), d.truth.size());
  // The map frame is where the filter started: compare in that frame.
  const Pose2 X_WM = d.start;
  double worst = 0;
  int nees_ok = 0;
  for (size_t k = 0; k < d.truth.size(); ++k) {
    const Pose2 truth_M = X_WM.Between(d.truth[k]);
    worst = std::max(worst, TranslationDistance(slam->nodes()[k].X_MB, truth_M));
  }
  // Final robot pose against its own covariance (state order theta, x, y).
  const Pose2 truth_M = X_WM.Between(d.truth.back());
  const Pose2 est = slam->robot_pose();
  const Eigen::Vector3d e(NormalizeAngle(est.theta - truth_M.theta), est.x - truth_M.x,
                          est.y - truth_M.y);
  const double nees = e.dot(slam->robot_covariance().inverse() * e);
  nees_ok = nees < 16.27;  // chi2(3) 99.9 %
  // About one reference per 0.7 m on the first lap (15.6 m lap plus turns),
  // then re-observation instead of new ones on the second.
  EXPECT_GE(slam->landmarks(), 12);
  EXPECT_LE(slam->landmarks(), 45);
  // Updates come every 0.25 m or 0.25 rad: 31 m and 12.6 rad of driving give
  // about 175 update steps, each matching up to two references.
  EXPECT_GT(slam->stats().matches_ok, 150);
  EXPECT_LT(worst, 0.08) << "odometry alone ends " << d.odom_only_final_error << " m off";
  EXPECT_LT(TranslationDistance(est, truth_M), d.odom_only_final_error);
  EXPECT_TRUE(nees_ok) << "NEES " << nees << " error " << e.transpose() << " sigma "
                       << slam->robot_covariance().diagonal().cwiseSqrt().transpose();
  // Numerical health: symmetric, finite, positive diagonal.
  const Eigen::MatrixXd P = slam->covariance();
  EXPECT_TRUE(P.allFinite());
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(P.diagonal().minCoeff(), 0);
}

// Sweeping lasers: each scan is taken over the first 66.5 ms of the step
// after its stamp (2.5 degrees of a turn step: 17 cm at 4 m on the last beam)
// and fed before that step's odometry, as a URG-04LX sends it. The filter
// waits for the odometry that covers the sweep and puts each beam where the
// laser was at the stamp. The control is the same beams with time_increment 0.
TEST(EkfSlam, ASweepingScanIsPutWhereTheLaserWasAtItsStamp) {
  std::map<Sweep, double> mean_error;  // m, mean over scans, summed over seeds
  for (const Sweep sweep : {Sweep::kNone, Sweep::kTold, Sweep::kUntold}) {
    for (const uint32_t seed : {42u, 43u, 44u, 45u}) {
      auto slam = EkfSlam::Create(TestOptions(true));
      ASSERT_TRUE(slam.ok());
      const Drive d = RunLoop(*slam, LoopRoom(), 2, seed, Rear::kWithFront, nullptr, sweep);
      slam->EndOfInput();
      ASSERT_EQ(slam->nodes().size(), d.truth.size());
      double sum = 0;
      for (size_t k = 0; k < d.truth.size(); ++k) {
        sum += TranslationDistance(slam->nodes()[k].X_MB, d.start.Between(d.truth[k]));
      }
      mean_error[sweep] += sum / d.truth.size();
    }
  }
  // Measured (four seeds, summed): no sweep 0.075 m, told 0.069 m, untold 0.285 m.
  EXPECT_LT(mean_error[Sweep::kTold], 1.3 * mean_error[Sweep::kNone]);
  EXPECT_GT(mean_error[Sweep::kUntold], 2 * mean_error[Sweep::kTold]);
}

// Odometry that reads every turn 25 % too far (a wheel separation 20 % under
// the one the filter reads the wheels with), three laps of the loop: a
// sweeping scan taken while the base turns on the spot at 0.87 rad/s is read
// over 66.5 ms as turning 0.014 rad more than it did, 2.5 cm at 1.8 m on its
// last beam. With the
// turn scale estimated from the scan-matched steps (turn_scale.h) the scans
// are put where they were taken about as well as with exact turns.
TEST(EkfSlam, ASweepWithOdometryThatOverReadsTurnsIsPutWhereTheLaserWas) {
  double heading[3] = {};  // rad, mean over scans and seeds: [exact turns, over-read, over-read and estimated]
  const double truth_scale = 1 / 1.25;
  for (const uint32_t seed : {42u, 43u, 44u}) {
    for (int c = 0; c < 3; ++c) {
      EkfSlamOptions o = TestOptions(true);
      o.scan_prediction = true;
      o.calibrate_turn_scale = c == 2;
      auto slam = EkfSlam::Create(o);
      ASSERT_TRUE(slam.ok());
      const Drive d = RunLoop(*slam, LoopRoom(), 3, seed, Rear::kWithFront, nullptr, Sweep::kTold, c == 0 ? 1 : 1.25);
      slam->EndOfInput();
      ASSERT_EQ(slam->nodes().size(), d.truth.size());
      double sum = 0;
      for (size_t k = 0; k < d.truth.size(); ++k) {
        sum += RotationDistance(slam->nodes()[k].X_MB, d.start.Between(d.truth[k]));
      }
      heading[c] += sum / d.truth.size() / 3;
      // The estimate (on in every run; applied only in the third): each
      // chunk's ratio is off by the wheel noise over its 0.5 rad (2.5 %).
      EXPECT_NEAR(slam->stats().turn_scale, c == 0 ? 1.0 : truth_scale, 0.03) << "seed " << seed << " run " << c;
      EXPECT_GE(slam->stats().turn_scale_chunks, 16);
    }
  }
  // Measured (mean of three seeds): exact turns 0.00217 rad, over-read
  // 0.00354, estimated 0.00257 (the scale estimated 0.795-0.806 and, with
  // exact turns, 0.986-1.007); the rest of the gap is the scans before the
  // first 4 chunks (2 rad of turning) and the references they left.
  std::printf("mean heading error: exact turns %.5f, over-read %.5f, over-read and estimated %.5f rad\n",
              heading[0], heading[1], heading[2]);
  EXPECT_LT(heading[2], 0.8 * heading[1]);
  EXPECT_LT(heading[2], 1.3 * heading[0]);
}

// A base whose turn rate ramps at 4 rad/s^2, up and down between -0.8 and
// 0.8 rad/s every 0.4 s, while it drives at 0.2 m/s: over a sweep the turn
// rate changes by 0.27 rad/s. Each scan (10 Hz) sweeps in the 0.1 s step after
// its stamp and is fed before that step's odometry. The odometry comes
// `odometry_steps` times a step, each message the wheel distances up to a
// time up to `jitter_s` either side of its stamp (uniform; a serial driver
// stamping on arrival), exact otherwise. Returns the scans' mean heading
// error (rad) against the truth.
double RampDriveHeadingError(Sweep sweep, uint32_t seed, int odometry_steps, double jitter_s) {
  auto slam = EkfSlam::Create(TestOptions(true));
  if (!slam.ok()) return std::numeric_limits<double>::infinity();
  std::mt19937 rng(seed);
  const PolygonRoom room = LoopRoom();
  const double b = slam->options().odometry.wheel_base_m, v = 0.2, alpha = 4.0;  // m/s, rad/s^2
  constexpr int kScans = 60;
  // The base over the steps -1 .. kScans - 1, step k from k * 0.1 s: the turn
  // rate ramps up for 4 steps, down for 4; step -1 (from -1.2 rad/s) gives the
  // first scan neighbouring rates.
  std::vector<ScanMotion> step;  // [k + 1]: step k
  double w = -1.2;                // rad/s
  for (int k = -1; k < kScans; ++k) {
    step.push_back({Pose2::Identity(), v, w, 0, k < 0 || (k / 4) % 2 == 0 ? alpha : -alpha});
    w += step.back().turn_accel_radps2 * 0.1;
  }
  const Pose2 start{-2.2, -1.7, 0};  // at the first scan
  std::vector<Pose2> step_start{start * step[0].X_BBt(0.1).Inverse()};  // [k + 1]: where step k starts
  for (const ScanMotion& m : step) step_start.push_back(step_start.back() * m.X_BBt(0.1));
  const auto truth_at = [&](double t) {  // the base at t s (-0.1 .. 6.0)
    const int k = std::clamp(static_cast<int>(std::floor(t / 0.1 + 1e-9)), -1, kScans - 1);
    return step_start[k + 1] * step[k + 1].X_BBt(t - 0.1 * k);
  };
  const auto stamp_of = [](double t) { return Time::FromNanoseconds(std::llround(t * 1e9)); };
  std::mt19937 jitter_rng(seed + 1);
  std::uniform_real_distribution<double> jitter(-jitter_s, jitter_s);
  Pose2 sampled = truth_at(-0.1), odo = sampled;
  const Pose2 X_WM = sampled;  // the filter's map: the base at the first message
  Odometry first;
  first.stamp = stamp_of(-0.1);
  first.X_OB = odo;
  slam->AddOdometry(first);
  const auto odometry_until = [&](int k) {  // the messages of the steps up to k's end
    for (int j = 1; j <= odometry_steps; ++j) {
      const double t = 0.1 * k + 0.1 * j / odometry_steps;
      const Pose2 now = truth_at(t + jitter(jitter_rng)), moved = sampled.Between(now);
      sampled = now;
      Odometry o;
      o.stamp = stamp_of(t);
      const double ds = std::hypot(moved.x, moved.y);
      o.left_m = ds - moved.theta * b / 2;
      o.right_m = ds + moved.theta * b / 2;
      odo = odo * MidHeadingStep(ds, moved.theta);
      o.X_OB = odo;
      slam->AddOdometry(o);
    }
  };
  odometry_until(-1);
  for (int k = 0; k < kScans; ++k) {
    for (testing::LaserModel laser : {testing::UrgFront(), testing::UrgRear()}) {
      laser.time_increment = sweep == Sweep::kNone ? 0 : 0.1 / 1024;
      LaserScan s = testing::CastScan(room, step_start[k + 1], laser, rng, step[k + 1]);
      s.stamp = stamp_of(0.1 * k);
      if (sweep == Sweep::kUntold) s.time_increment = 0;
      slam->AddScan(laser.X_BL.x > 0 ? "laser_front" : "laser_rear", s);
    }
    odometry_until(k);
  }
  slam->EndOfInput();
  if (slam->nodes().size() != kScans) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (int k = 0; k < kScans; ++k) {
    sum += RotationDistance(slam->nodes()[k].X_MB, X_WM.Between(step_start[k + 1]));
  }
  return sum / kScans;
}

// The ramp of RampDriveHeadingError with exact 10 Hz odometry. Read at the
// step's mean turn rate, a scan's beams are put 0.2 degrees off on average
// (below); the rates' line through two steps' means puts them where they were
// taken, except where the ramp turns.
TEST(EkfSlam, ASweepingScanOfABaseRampingItsTurnRateIsPutWhereTheLaserWas) {
  std::map<Sweep, double> mean_error;  // rad, mean heading error over scans, summed over seeds
  for (const Sweep sweep : {Sweep::kNone, Sweep::kTold, Sweep::kUntold}) {
    for (const uint32_t seed : {42u, 43u, 44u}) mean_error[sweep] += RampDriveHeadingError(sweep, seed, 1, 0);
  }
  // Read at the step's mean rate, beam tau into a sweep that starts with its
  // step (D = 0.1 s long) is off by alpha (D tau / 2 - tau^2 / 2): over the
  // sweep's T = 66.5 ms, alpha (D T / 4 - T^2 / 6) = 0.0037 rad a scan.
  // Measured (three seeds, summed): no sweep 0.0005 rad, told 0.0045 (the
  // step's mean rate: 0.0107), untold 0.073.
  const double T = 682 * 0.1 / 1024, D = 0.1, alpha = 4.0;
  const double mean_rate_error = alpha * (D * T / 4 - T * T / 6);
  EXPECT_LT(mean_error[Sweep::kTold] / 3, 0.5 * mean_rate_error);
  EXPECT_LT(mean_error[Sweep::kTold], 0.1 * mean_error[Sweep::kUntold]);
}

// The same ramp with odometry at 100 Hz, each message's wheel distances read
// up to 2 ms before or after its stamp: at 0.8 rad/s a message's heading is
// up to 1.6 mrad off, so a 10 ms step's mean turn rate is up to 0.32 rad/s
// off, and the slope of the line through two of them up to 64 rad/s^2. The
// rates fitted to the poses over the sweep and half a sweep either side, as
// far as the odometry has arrived (ekf_slam.h, "Two lasers"), average 11 steps.
TEST(EkfSlam, ASweepOverManyJitteryOdometryStepsIsPutWhereTheLaserWas) {
  std::map<Sweep, double> mean_error;  // rad, mean heading error over scans, summed over seeds
  for (const Sweep sweep : {Sweep::kNone, Sweep::kTold, Sweep::kUntold}) {
    for (const uint32_t seed : {42u, 43u, 44u}) mean_error[sweep] += RampDriveHeadingError(sweep, seed, 10, 0.002);
  }
  // Measured (three seeds, summed): no sweep 0.0025 rad, told 0.0022, untold
  // 0.074; told, with the rates' line through two 10 ms steps, 0.0165.
  EXPECT_LT(mean_error[Sweep::kTold], 1.5 * mean_error[Sweep::kNone]);
  EXPECT_LT(mean_error[Sweep::kTold], 0.1 * mean_error[Sweep::kUntold]);
  // At 500 Hz (0.4 ms of jitter) the sweep spans 34 steps and its window
  // 51: measured no sweep 0.0008 rad, told 0.0014 (0.047 when the filter kept
  // only the newest 32 messages, too few for the window).
  double fast[2] = {};  // rad, [no sweep, told]
  for (const uint32_t seed : {42u, 43u, 44u}) {
    fast[0] += RampDriveHeadingError(Sweep::kNone, seed, 50, 0.0004);
    fast[1] += RampDriveHeadingError(Sweep::kTold, seed, 50, 0.0004);
  }
  EXPECT_LT(fast[1], 2 * fast[0]);
}

// Two lasers on their own clocks: the rear scans 50 ms before the front, while
// the robot drives 2.5 cm or turns 2.5 degrees (4 m away: 17 cm). The filter
// moves the rear scan by the odometry between the two and files the pair at
// the front's stamp: the odometry integrated to each scan's arrival, or, for
// a rear scan that arrives after the next odometry message, that pose moved
// back to its stamp at the message's speed. The control is the late rear scan
// stamped like the front: it is combined as if taken where the front was.
TEST(EkfSlam, TwoLasersScanningApartAreCombinedWhereEachScanned) {
  struct Sum {
    double mean_error = 0;  // m, mean over scans, summed over seeds
    int64_t matches_ok = 0;
  };
  std::map<Rear, Sum> sums;
  for (const Rear rear : {Rear::kWithFront, Rear::kLeadsFront, Rear::kLeadsFrontLate,
                          Rear::kLeadsFrontMisstamped}) {
    for (const uint32_t seed : {42u, 43u, 44u, 45u, 46u, 47u}) {
      auto slam = EkfSlam::Create(TestOptions(true));
      ASSERT_TRUE(slam.ok());
      const Drive d = RunLoop(*slam, LoopRoom(), 2, seed, rear);
      slam->EndOfInput();
      // Every pair combined, on the front's stamp (the drive's 100 ms steps).
      ASSERT_EQ(slam->nodes().size(), d.truth.size());
      EXPECT_EQ(slam->stats().scans_alone, 0);
      EXPECT_EQ(slam->stats().scans_ignored, 0);
      double sum = 0;
      for (size_t k = 0; k < d.truth.size(); ++k) {
        ASSERT_EQ(slam->nodes()[k].stamp.nanoseconds(), 100'000'000LL * static_cast<int64_t>(k + 1));
        sum += TranslationDistance(slam->nodes()[k].X_MB, d.start.Between(d.truth[k]));
      }
      sums[rear].mean_error += sum / d.truth.size();
      sums[rear].matches_ok += slam->stats().matches_ok;
    }
  }
  const Sum& together = sums[Rear::kWithFront];
  const Sum& apart = sums[Rear::kLeadsFront];
  const Sum& late = sums[Rear::kLeadsFrontLate];
  const Sum& control = sums[Rear::kLeadsFrontMisstamped];
  // Measured (six seeds, mean error summed): together 0.158 m, 1773 matches;
  // apart 0.179 m, 1720; late the same; the control 0.481 m, 1208. The
  // drives' odometry noise differs (halves drawn apart), so the bounds leave
  // room for that.
  EXPECT_LT(apart.mean_error, 1.5 * together.mean_error);
  EXPECT_GT(apart.matches_ok, 0.9 * together.matches_ok);
  EXPECT_LT(late.mean_error, 1.2 * apart.mean_error);
  EXPECT_GT(late.matches_ok, 0.95 * apart.matches_ok);
  EXPECT_GT(control.mean_error, 2 * apart.mean_error);
  EXPECT_LT(control.matches_ok, 0.8 * apart.matches_ok);
}

// A primary (front) scan whose partner does not come within pair_max_dt is
// processed alone; a rear scan without a partner is dropped; none of this
// holds a scan back past the end of input.
TEST(EkfSlam, AFrontScanWithoutARearPartnerIsProcessedAlone) {
  auto slam = EkfSlam::Create(TestOptions(true));
  ASSERT_TRUE(slam.ok());
  std::mt19937 rng(5);
  const PolygonRoom room = LoopRoom();
  const Pose2 at{-2.2, -1.7, 0};
  int64_t t_ms = 0;
  const auto scan = [&](const char* id, const testing::LaserModel& laser, int64_t dt_ms) {
    t_ms += dt_ms;
    LaserScan s = testing::CastScan(room, at, laser, rng);
    s.stamp = Time::FromNanoseconds(t_ms * 1'000'000);
    slam->AddScan(id, s);
  };
  for (int k = 0; k < 3; ++k) {  // paired: 3 nodes
    scan("laser_front", testing::UrgFront(), 100);
    scan("laser_rear", testing::UrgRear(), 20);
  }
  scan("laser_front", testing::UrgFront(), 100);  // alone: the next rear is 80 ms later
  scan("laser_rear", testing::UrgRear(), 80);     // ... and 20 ms before the next front: its partner
  scan("laser_front", testing::UrgFront(), 20);
  scan("laser_rear", testing::UrgRear(), 200);    // no front within 60 ms: dropped
  scan("laser_front", testing::UrgFront(), 200);  // alone, held until the input ends
  EXPECT_EQ(slam->nodes().size(), 5u);
  slam->EndOfInput();
  EXPECT_EQ(slam->nodes().size(), 6u);
  EXPECT_EQ(slam->stats().scans_alone, 2);
  EXPECT_EQ(slam->stats().scans_ignored, 1);
  // A broken rear scan (no beams) costs its front partner nothing.
  scan("laser_front", testing::UrgFront(), 100);
  LaserScan broken;
  broken.stamp = Time::FromNanoseconds((t_ms + 10) * 1'000'000);
  slam->AddScan("laser_rear", broken);
  EXPECT_EQ(slam->nodes().size(), 7u);
  EXPECT_EQ(slam->stats().scans_alone, 3);
  EXPECT_EQ(slam->stats().scans_ignored, 2);
}

// A rear laser that starts half a second after the front (a logger opens
// one laser, then the other): the front scans before it are processed alone,
// every later one is paired. (Deciding "one laser" after four scans ignored
// the rear laser for the whole run.)
TEST(EkfSlam, ARearLaserThatStartsHalfASecondLateIsStillPaired) {
  auto slam = EkfSlam::Create(TestOptions(true));
  ASSERT_TRUE(slam.ok());
  std::mt19937 rng(6);
  const PolygonRoom room = LoopRoom();
  for (int k = 0; k < 15; ++k) {
    const Time t = Time::FromNanoseconds(100'000'000LL * (k + 1));
    LaserScan f = testing::CastScan(room, Pose2{-2.2, -1.7, 0}, testing::UrgFront(), rng);
    f.stamp = t;
    slam->AddScan("laser_front", f);
    if (k < 5) continue;
    LaserScan r = testing::CastScan(room, Pose2{-2.2, -1.7, 0}, testing::UrgRear(), rng);
    r.stamp = t;
    slam->AddScan("laser_rear", r);
  }
  slam->EndOfInput();
  EXPECT_EQ(slam->nodes().size(), 15u);
  EXPECT_EQ(slam->stats().scans_alone, 5);
  EXPECT_EQ(slam->stats().scans_ignored, 0);
}

TEST(EkfSlam, TwoLapsAroundABlockWithOneLaser) { CheckLoop(false); }
TEST(EkfSlam, TwoLapsAroundABlockWithFrontAndRearCombined) { CheckLoop(true); }

// Mean translational error of node-to-node relations (Kümmerle et al. 2009)
// over pairs 1, 20 and 100 scans apart and each first-lap scan with its
// second-lap twin, every 3rd scan.
template <typename PoseOf>
double RelationsError(const Drive& d, const PoseOf& pose_of) {
  const size_t n = d.truth.size();
  double sum = 0;
  int count = 0;
  for (size_t k = 0; k < n; k += 3) {
    for (size_t dk : {size_t{1}, size_t{20}, size_t{100}, n / 2}) {
      if (k + dk >= n) continue;
      sum += TranslationDistance(pose_of(k).Between(pose_of(k + dk)), d.truth[k].Between(d.truth[k + dk]));
      ++count;
    }
  }
  return sum / count;
}

// The filtered pose of a scan knows only what came before it; the references
// it was matched against are corrected by every later update (the second lap
// re-observes them). MapTrajectory() carries those corrections back. Wheel
// noise 10x the default model's variance (the filter is told so), so that the
// first lap drifts by decimetres; four seeds (measured 0.149 against 0.239 m
// summed, better on each).
TEST(EkfSlam, MapTrajectoryCarriesLaterCorrectionsBackToEarlierScans) {
  double filtered = 0, mapped = 0;
  for (uint32_t seed : {1u, 2u, 3u, 4u}) {
    EkfSlamOptions o = TestOptions(false);
    o.odometry.left_var_per_m *= 10;
    o.odometry.right_var_per_m *= 10;
    o.odometry.base_var_per_m *= 10;
    auto slam = EkfSlam::Create(o);
    ASSERT_TRUE(slam.ok());
    const Drive d = RunLoop(*slam, LoopRoom(), 2, seed, Rear::kNone);
    const std::vector<TimedPose> map = slam->MapTrajectory();
    ASSERT_EQ(map.size(), d.truth.size());
    filtered += RelationsError(d, [&](size_t k) { return slam->nodes()[k].X_MB; });
    mapped += RelationsError(d, [&](size_t k) { return map[k].pose; });
  }
  EXPECT_LT(mapped, 0.85 * filtered) << "filtered " << filtered << " m, map " << mapped << " m";
}

TEST(EkfSlam, PredictionFollowsTheWheelModel) {
  auto slam = EkfSlam::Create(TestOptions(false));
  ASSERT_TRUE(slam.ok());
  const double b = slam->options().odometry.wheel_base_m;
  // Quarter circle of radius 1 m in 100 steps.
  const double dth = std::numbers::pi / 2 / 100;
  for (int k = 0; k < 100; ++k) slam->Predict(dth * (1 - b / 2), dth * (1 + b / 2));
  const Pose2 p = slam->robot_pose();
  EXPECT_NEAR(p.x, 1.0, 1e-4);
  EXPECT_NEAR(p.y, 1.0, 1e-4);
  EXPECT_NEAR(p.theta, std::numbers::pi / 2, 1e-9);
  // Variance grows with distance and is symmetric positive definite.
  const Eigen::Matrix3d P = slam->robot_covariance();
  EXPECT_GT(P(0, 0), 0);
  EXPECT_TRUE(Eigen::LLT<Eigen::Matrix3d>(P).info() == Eigen::Success);
  // Heading variance of a straight run: (var_l + var_r) d / b^2 plus the
  // base-noise term (zero when going straight).
  auto s2 = EkfSlam::Create(TestOptions(false));
  for (int k = 0; k < 100; ++k) s2->Predict(0.01, 0.01);
  const WheelNoise& w = s2->options().odometry;
  const double expect = (w.left_var_per_m + w.right_var_per_m) * 1.0 / (b * b);
  EXPECT_NEAR(s2->robot_covariance()(0, 0), expect, 1e-3 * expect + 1e-8);
}

TEST(EkfSlam, UpdateAndAppendFollowEquations2And15To17) {
  auto slam = EkfSlam::Create(TestOptions(false));
  ASSERT_TRUE(slam.ok());
  for (int k = 0; k < 50; ++k) slam->Predict(0.02, 0.021);
  const Pose2 X_MB = slam->robot_pose();
  const Eigen::Matrix3d Pvv = slam->robot_covariance();
  const Pose2 z{1.0, 0.5, 0.3};
  const Eigen::Matrix3d R = Eigen::Vector3d(0.01, 0.02, 0.003).asDiagonal();
  const int i = slam->AppendLandmark(z, R, ReferenceScan{});
  EXPECT_EQ(i, 0);
  EXPECT_EQ(slam->state_size(), 6);
  const Pose2 L = slam->landmark_pose(0);
  const Pose2 expect = X_MB * z;
  EXPECT_NEAR(L.x, expect.x, 1e-12);
  EXPECT_NEAR(L.y, expect.y, 1e-12);
  EXPECT_NEAR(L.theta, expect.theta, 1e-12);
  // The new landmark's variance is at least R (rotated) plus the robot's.
  const Eigen::MatrixXd P = slam->covariance();
  EXPECT_GT(P(3, 3) + P(4, 4), Pvv(1, 1) + Pvv(2, 2));
  // Re-observing exactly the predicted z leaves the state unchanged and
  // shrinks the covariance.
  const double before = P.trace();
  ASSERT_TRUE(slam->Update(0, z, R, 16.27));
  EXPECT_NEAR(TranslationDistance(slam->robot_pose(), X_MB), 0, 1e-9);
  EXPECT_LT(slam->covariance().trace(), before);
  // A wildly wrong measurement fails the gate and changes nothing.
  const Eigen::MatrixXd P1 = slam->covariance();
  EXPECT_FALSE(slam->Update(0, Pose2{5, 5, 2}, R, 16.27));
  EXPECT_EQ((slam->covariance() - P1).cwiseAbs().maxCoeff(), 0);
  // Bad numbers are refused, never fused.
  EXPECT_FALSE(slam->Update(0, Pose2{std::nan(""), 0, 0}, R, 16.27));
  EXPECT_FALSE(slam->Update(0, z, Eigen::Matrix3d::Zero() * std::nan(""), 16.27));
  EXPECT_FALSE(slam->Update(7, z, R, 16.27));
  Odometry bad;
  bad.left_m = std::nan("");
  slam->AddOdometry(bad);
  EXPECT_TRUE(slam->state().allFinite());
}

// With scan-matched prediction, the scan after a new reference would match
// that reference: PSM of the same two scans the step was, fused a second
// time. skip_step_reference leaves exactly those out and no other.
TEST(EkfSlam, TheStepsOwnScanPairIsNotFusedTwice) {
  const auto run = [](bool skip) {
    EkfSlamOptions o = TestOptions(false);
    o.scan_prediction = true;
    o.update_min_travel_m = 0;  // every scan updates, as on logs with a metre between scans
    o.skip_step_reference = skip;
    auto slam = EkfSlam::Create(o);
    EXPECT_TRUE(slam.ok());
    RunLoop(*slam, LoopRoom(), 1, 5, Rear::kNone);
    return std::move(*slam);
  };
  // Observations of reference r by the node right after the one it was
  // taken at, while r was the newest.
  const auto duplicates = [](const EkfSlam& slam) {
    const auto& refs = slam.references();
    int n = 0;
    for (const ScanObservation& ob : slam.observations()) {
      const size_t r = static_cast<size_t>(ob.reference);
      n += refs[r].node == ob.node - 1 && (r + 1 == refs.size() || refs[r + 1].node >= ob.node);
    }
    return n;
  };
  const EkfSlam with = run(false), without = run(true);
  EXPECT_GT(duplicates(with), 10) << "the test needs the duplicates to happen";
  EXPECT_EQ(duplicates(without), 0);
  EXPECT_GT(without.observations().size(), 100u) << "the other references are still re-observed";
}

// A loop closure the covariance says is impossible: 20 m round a circle with
// a 2 % wheel bias and wheel noise 1000x too small, so the estimate ends
// metres from the start while its covariance claims centimetres. The trusted
// iterated update (place closures) must put the robot where the match says;
// the plain update stops part way (the prior outweighs the measurement
// nowhere near as much as it should, and its heading is linearised at the
// wrong angle).
TEST(EkfSlam, TrustedIteratedUpdateMeetsALoopClosureThePriorDenies) {
  EkfSlamOptions o = TestOptions(false);
  o.odometry.left_var_per_m = o.odometry.right_var_per_m = 1e-7;
  o.odometry.base_var_per_m = 4e-8;
  const auto make = [&] {
    auto slam = EkfSlam::Create(o);
    EXPECT_TRUE(slam.ok());
    slam->AppendLandmark(Pose2::Identity(), Eigen::Matrix3d::Identity() * 1e-6, ReferenceScan{});
    const double b = o.odometry.wheel_base_m, r = 20 / (2 * std::numbers::pi), n = 400;
    const double dth = 2 * std::numbers::pi / n, d = r * dth;
    for (int k = 0; k < n; ++k) slam->Predict(d - dth * b / 2, 1.02 * (d + dth * b / 2));
    return std::move(*slam);
  };
  // The truth: back at the start, 0.2 m to the side, turned 0.05 rad.
  const Pose2 X_RB_true{0.0, 0.2, 0.05};
  const Pose2 z = X_RB_true.Inverse();  // the reference in the robot frame
  const Eigen::Matrix3d R = Eigen::Vector3d(1e-4, 1e-4, 1e-5).asDiagonal();
  EkfSlam plain = make(), trusted = make();
  const double open = TranslationDistance(plain.landmark_pose(0).Between(plain.robot_pose()), X_RB_true);
  ASSERT_GT(open, 2.0) << "the premise: the loop ends metres off";
  ASSERT_LT(plain.robot_covariance().diagonal().head<1>().norm(), 0.01) << "... with a heading it is sure of";
  ASSERT_TRUE(plain.Update(0, z, R, 1e9));
  ASSERT_TRUE(trusted.Update(0, z, R, 1e9, 10, /*trust_measurement=*/true));
  const double plain_left = TranslationDistance(plain.landmark_pose(0).Between(plain.robot_pose()), X_RB_true);
  const Pose2 X_RB = trusted.landmark_pose(0).Between(trusted.robot_pose());
  // R shrinks by gate / d2 (d2 in the thousands): the posterior meets z to
  // well inside R's own 1 cm and 3 mrad.
  EXPECT_LT(TranslationDistance(X_RB, X_RB_true), 0.01) << "open " << open << " m";
  EXPECT_LT(RotationDistance(X_RB, X_RB_true), 0.003);
  EXPECT_GT(plain_left, 0.1) << "the plain update already met it: the test shows nothing";
  EXPECT_TRUE(trusted.state().allFinite());
  EXPECT_TRUE(Eigen::LLT<Eigen::MatrixXd>(trusted.covariance()).info() == Eigen::Success);
  // A measurement the prior agrees with (d2 under the gate): trust changes
  // nothing, and the iterated update is the plain one to second order.
  EkfSlam a = make(), b = make(), c = make();
  const Pose2 agreeing = a.landmark_pose(0).Between(a.robot_pose()).Inverse() * Pose2{0.002, -0.001, 0.0005};
  ASSERT_TRUE(a.Update(0, agreeing, R, 16.27));
  ASSERT_TRUE(b.Update(0, agreeing, R, 16.27, 1, /*trust_measurement=*/true));
  ASSERT_TRUE(c.Update(0, agreeing, R, 16.27, 10));
  EXPECT_EQ((a.state() - b.state()).cwiseAbs().maxCoeff(), 0);
  EXPECT_LT((a.state() - c.state()).cwiseAbs().maxCoeff(), 1e-6);
}

// The update's O(n^2) Joseph form (a triangular rank-9 product, mirrored in
// 64-wide tiles) against the textbook one with a dense H, on a state of 70
// references (n = 213: several tiles, a partial one at the edge).
TEST(EkfSlam, UpdateEqualsTheTextbookJosephFormOnALargeState) {
  auto slam = EkfSlam::Create(TestOptions(false));
  ASSERT_TRUE(slam.ok());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 70; ++i) {
    for (int k = 0; k < 5; ++k) slam->Predict(0.05 + 0.01 * U(rng), 0.05 + 0.01 * U(rng));
    const Eigen::Matrix3d R = Eigen::Vector3d(0.01, 0.02, 0.003).asDiagonal();
    slam->AppendLandmark(Pose2{2 * U(rng), 2 * U(rng), U(rng)}, R, ReferenceScan{});
  }
  const int r = 17, n = slam->state_size();
  ASSERT_EQ(n, 213);
  const Eigen::VectorXd x = slam->state();
  const Eigen::MatrixXd P = slam->covariance();
  const Pose2 z = slam->landmark_pose(r).Between(slam->robot_pose()).Inverse() * Pose2{0.05, -0.03, 0.02};
  const Eigen::Matrix3d R = Eigen::Vector3d(0.004, 0.003, 0.001).asDiagonal();
  // Eq. (2): h = pose of reference r in the robot frame; H its Jacobian.
  const int k = 3 + 3 * r;
  const double th = x(0), c = std::cos(th), s = std::sin(th), dx = x(k) - x(1), dy = x(k + 1) - x(2);
  const Eigen::Vector3d h(dx * c + dy * s, -dx * s + dy * c, x(k + 2) - th);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
  H.block<3, 3>(0, 0) << -dx * s + dy * c, -c, -s, -dx * c - dy * s, s, -c, -1, 0, 0;
  H.block<3, 3>(0, k) << c, s, 0, -s, c, 0, 0, 0, 1;
  const Eigen::Vector3d nu(z.x - h(0), z.y - h(1), NormalizeAngle(z.theta - h(2)));
  const Eigen::Matrix3d S = H * P * H.transpose() + R;
  const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
  const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(n, n) - K * H;
  const Eigen::MatrixXd P1 = IKH * P * IKH.transpose() + K * R * K.transpose();
  const Eigen::VectorXd x1 = x + K * nu;
  ASSERT_TRUE(slam->Update(r, z, R, 1e9));
  const Eigen::MatrixXd P2 = slam->covariance();
  EXPECT_LT((P2 - P1).cwiseAbs().maxCoeff(), 1e-12 * P.cwiseAbs().maxCoeff() * n);
  EXPECT_EQ((P2 - P2.transpose()).cwiseAbs().maxCoeff(), 0);
  Eigen::VectorXd dxs = slam->state() - x1;
  dxs(0) = NormalizeAngle(dxs(0));                                      // theta_v
  for (int j = 5; j < n; j += 3) dxs(j) = NormalizeAngle(dxs(j));       // phi_L
  EXPECT_LT(dxs.cwiseAbs().maxCoeff(), 1e-9);
}

// Compressed updates (header) regroup the full filter's algebra: over random
// predictions (wheel and step), new references and updates of active and
// passive ones, with at most 3 references active (so references join A and
// the pending terms are applied many times), the compressed filter's state
// and covariance equal the full one's to round-off, and so does everything
// read from it in between.
TEST(EkfSlam, CompressedUpdatesEqualTheFullFilter) {
  EkfSlamOptions o = TestOptions(false);
  auto full = EkfSlam::Create(o);
  o.active_max_references = 3;
  auto comp = EkfSlam::Create(o);
  ASSERT_TRUE(full.ok() && comp.ok());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  const auto expect_same = [&](const char* when) {
    const Eigen::MatrixXd Pf = full->covariance(), Pc = comp->covariance();
    ASSERT_EQ(Pf.rows(), Pc.rows());
    const double scale = Pf.cwiseAbs().maxCoeff();
    EXPECT_LT((Pf - Pc).cwiseAbs().maxCoeff(), 1e-9 * scale) << when;
    EXPECT_EQ((Pc - Pc.transpose()).cwiseAbs().maxCoeff(), 0) << when;
    Eigen::VectorXd dx = full->state() - comp->state();
    for (int j = 0; j < dx.size(); j += (j == 0 ? 5 : 3)) dx(j) = NormalizeAngle(dx(j));  // angles
    EXPECT_LT(dx.cwiseAbs().maxCoeff(), 1e-9) << when;
    EXPECT_LT((full->robot_covariance() - comp->robot_covariance()).cwiseAbs().maxCoeff(), 1e-9 * scale)
        << when;
    for (int i = 0; i < full->landmarks(); ++i) {
      EXPECT_LT(TranslationDistance(full->landmark_pose(i), comp->landmark_pose(i)), 1e-9) << when;
      EXPECT_LT(RotationDistance(full->landmark_pose(i), comp->landmark_pose(i)), 1e-9) << when;
      EXPECT_LT((full->landmark_covariance(i) - comp->landmark_covariance(i)).cwiseAbs().maxCoeff(),
                1e-9 * scale) << when;
      EXPECT_LT((full->robot_landmark_covariance(i) - comp->robot_landmark_covariance(i)).cwiseAbs().maxCoeff(),
                1e-9 * scale) << when;
    }
  };
  int updates = 0;
  for (int step = 0; step < 400; ++step) {
    const double dl = 0.05 + 0.02 * U(rng), dr = 0.05 + 0.02 * U(rng);
    full->Predict(dl, dr);
    comp->Predict(dl, dr);
    const Pose2 u{0.1 + 0.05 * U(rng), 0.02 * U(rng), 0.1 * U(rng)};
    const Eigen::Matrix3d C = Eigen::Vector3d(1e-4, 4e-4, 1e-4).asDiagonal();
    full->PredictStep(u, C);
    comp->PredictStep(u, C);
    const Eigen::Matrix3d R = Eigen::Vector3d(0.01, 0.02, 0.003).asDiagonal();
    if (step % 4 == 0) {
      const Pose2 z{U(rng), U(rng), 0.3 * U(rng)};
      EXPECT_EQ(full->AppendLandmark(z, R, ReferenceScan{}), comp->AppendLandmark(z, R, ReferenceScan{}));
    } else {
      // Any reference, the old (passive) ones too, measured near where it is.
      const int r = std::uniform_int_distribution<int>(0, full->landmarks() - 1)(rng);
      const Pose2 z = full->landmark_pose(r).Between(full->robot_pose()).Inverse() *
                      Pose2{0.05 * U(rng), 0.05 * U(rng), 0.02 * U(rng)};
      const bool a = full->Update(r, z, R * 0.5, 1e9), b = comp->Update(r, z, R * 0.5, 1e9);
      EXPECT_EQ(a, b);
      updates += a;
    }
    if (step % 50 == 49) expect_same("step");
  }
  EXPECT_GT(updates, 250);
  expect_same("end");
}

// The same through scans: the re-observation search reads passive references
// from the pending terms (and rules them out by a bound first); the filter
// must make the same decisions and the same map. Two laps, wheel noise 10x
// (so the search gate, not the radius, decides), at most 2 references active.
TEST(EkfSlam, CompressedUpdatesMakeTheFullFiltersMap) {
  std::vector<TimedPose> maps[2];
  EkfSlamStats stats[2];
  for (const int cap : {0, 2}) {
    EkfSlamOptions o = TestOptions(false);
    o.odometry.left_var_per_m *= 10;
    o.odometry.right_var_per_m *= 10;
    o.odometry.base_var_per_m *= 10;
    o.active_max_references = cap;
    auto slam = EkfSlam::Create(o);
    ASSERT_TRUE(slam.ok());
    RunLoop(*slam, LoopRoom(), 2, 3, Rear::kNone);
    maps[cap > 0] = slam->MapTrajectory();
    stats[cap > 0] = slam->stats();
  }
  EXPECT_EQ(stats[0].matches_tried, stats[1].matches_tried);
  EXPECT_EQ(stats[0].matches_ok, stats[1].matches_ok);
  EXPECT_EQ(stats[0].grid_searches, stats[1].grid_searches);
  ASSERT_EQ(maps[0].size(), maps[1].size());
  for (size_t k = 0; k < maps[0].size(); ++k) {
    ASSERT_LT(TranslationDistance(maps[0][k].pose, maps[1][k].pose), 1e-6) << "scan " << k;
  }
}

// A caller's loop closure (the online mapper's image match, validated by PSM
// between two reference scans) is tried where it puts the robot, not where
// the state does. The state is kidnapped on the last leg of a loop: a
// prediction 1.2 m / 0.45 rad wrong with a covariance that denies it, so
// nothing re-observed near the start is accepted. Started from the caller's
// pose of the newest reference in reference 0's frame (the truth, 5 cm and
// 2 degrees off, as a validating match is), PSM lands on the true pose;
// started from the state's relative pose (2.1 m off), it lands elsewhere and
// the filter, which gates caller-supplied closures only by PSM, takes
// it. (How far the update then moves the state is the covariances' matter;
// here the kidnap's covariance denies it, and the state moves little.)
TEST(EkfSlam, CallerSuppliedLoopClosureStartsFromTheCallersMatch) {
  const PolygonRoom room = LoopRoom();
  for (const bool from_caller : {true, false}) {
    SCOPED_TRACE(from_caller ? "caller's pose" : "state's relative pose");
    auto slam = EkfSlam::Create(TestOptions(true));
    ASSERT_TRUE(slam.ok());
    const Drive d = RunLoop(*slam, room, 1, 7, Rear::kWithFront, [&](int k) {
      if (k == 300) slam->PredictStep({1.0, 0.6, 0.45}, 1e-8 * Eigen::Matrix3d::Identity());
    });
    const int k = slam->landmarks() - 1;
    ASSERT_GT(slam->references()[k].node, 300) << "no reference after the kidnap";
    const Pose2 X_R0B = d.truth[slam->references()[0].node].Between(d.truth.back());
    ASSERT_GT(TranslationDistance(slam->landmark_pose(0).Between(slam->robot_pose()), X_R0B), 1.0);
    const Pose2 X_R0Rk = from_caller
                             ? d.truth[slam->references()[0].node].Between(d.truth[slam->references()[k].node]) *
                                   Pose2{0.04, -0.03, 0.035}
                             : slam->landmark_pose(0).Between(slam->landmark_pose(k));
    slam->AddLoopClosureCandidate(0, k, X_R0Rk);
    slam->AddLoopClosureCandidate(1000, k, X_R0Rk);  // no such reference: an answer, no crash
    slam->AddLoopClosureCandidate(0, k, Pose2{std::nan(""), 0, 0});  // nor a NaN pose
    std::mt19937 rng(3);
    LaserScan f = testing::CastScan(room, d.truth.back(), testing::UrgFront(), rng);
    LaserScan r = testing::CastScan(room, d.truth.back(), testing::UrgRear(), rng);
    f.stamp = r.stamp = Time::FromSeconds(1e4);
    slam->AddScan("laser_front", f);
    slam->AddScan("laser_rear", r);
    ASSERT_EQ(slam->loop_closures().size(), 3u);
    for (const int bad : {1, 2}) {
      EXPECT_FALSE(slam->loop_closures()[bad].accepted);
      EXPECT_FALSE(slam->loop_closures()[bad].why.empty());
    }
    const LoopClosureAttempt& a = slam->loop_closures()[0];
    bool landed = false;
    for (const ScanObservation& o : slam->observations()) {
      if (a.accepted && o.node == a.node && o.reference == 0) {
        landed = TranslationDistance(o.X_RB, X_R0B) < 0.03 && RotationDistance(o.X_RB, X_R0B) < 0.01;
        break;
      }
    }
    EXPECT_EQ(landed, from_caller) << (a.accepted ? "accepted" : a.why);
  }
}

// Drives the bottom leg of LoopRoom with exact steps (small covariance), then
// one step back to the start that the prediction gets 2.5 m wrong (sideways,
// into the left leg of the loop, where no reference was taken), with a
// covariance that says so (1.2 m per axis). Returns the error after the
// scan taken there.
double ReobserveAfterLargeError(const EkfSlamOptions& o, int* matched_start_reference) {
  const PolygonRoom room = LoopRoom();
  auto slam = EkfSlam::Create(o);
  EXPECT_TRUE(slam.ok());
  std::mt19937 rng(3);
  const Pose2 X_WM{-2.5, -1.8, 0};  // the map frame: the first scan's pose
  Pose2 truth = X_WM;
  int64_t t_ns = 0;
  auto scan_at = [&](const Pose2& X_WB) {  // front and rear: 360 degrees
    LaserScan f = testing::CastScan(room, X_WB, testing::UrgFront(), rng);
    LaserScan r = testing::CastScan(room, X_WB, testing::UrgRear(), rng);
    t_ns += 100'000'000;
    f.stamp = r.stamp = Time::FromNanoseconds(t_ns);
    slam->AddScan("laser_front", f);
    slam->AddScan("laser_rear", r);
  };
  scan_at(truth);
  const Eigen::Matrix3d small = Eigen::Vector3d(1e-6, 1e-6, 1e-7).asDiagonal();
  for (int k = 0; k < 17; ++k) {  // 5.1 m along the bottom leg
    const Pose2 u{0.3, 0, 0};
    slam->PredictStep(u, small);
    truth = truth * u;
    scan_at(truth);
  }
  // Back to near the start in one step; the prediction is 2.5 m short.
  const Pose2 back = truth.Between(Pose2{-2.3, -1.7, 0});
  Pose2 wrong = back;
  wrong.y += 2.5;  // robot frame = world axes (heading 0): into the left leg, where no reference is
  const Eigen::Matrix3d big = Eigen::Vector3d(1.2 * 1.2, 1.2 * 1.2, 1e-4).asDiagonal();
  slam->PredictStep(wrong, big);
  truth = truth * back;
  scan_at(truth);
  *matched_start_reference = 0;
  const int last = static_cast<int>(slam->nodes().size()) - 1;
  for (const ScanObservation& ob : slam->observations()) {
    if (ob.node == last && ob.reference == 0) *matched_start_reference = 1;
  }
  return TranslationDistance(slam->robot_pose(), X_WM.Between(truth));
}

TEST(EkfSlam, ReobservationIsGatedByTheCovarianceNotAFixedRadius) {
  EkfSlamOptions o = TestOptions(true);
  // Predicted 2.5 m from truth and from every reference, with 1.2 m standard
  // deviation: outside the 2 m radius, inside the 3-sigma gate.
  int matched = 0;
  const double gated = ReobserveAfterLargeError(o, &matched);
  EXPECT_EQ(matched, 1);
  // After the update the error is that of a PSM match (cm), not of the prediction.
  EXPECT_LT(gated, 0.05);
  // With the fixed radius only (the old behaviour) the references near the
  // robot are not searched and the error stays.
  o.search_gate_sigma = 0;
  const double fixed = ReobserveAfterLargeError(o, &matched);
  EXPECT_EQ(matched, 0);
  EXPECT_GT(fixed, 1.0);
}

// Drives 13 m along a corridor with a door recess every metre (exact wheel
// odometry), then 7 m back in one step that the odometry gets one door period
// short, with a covariance that says the position is that uncertain (0.8 m
// along the corridor). Returns the error along the corridor after the scan
// there and the filter's standard deviation of it.
struct AliasResult {
  double error_m = 0, sigma_m = 0;
  int64_t ambiguous = 0;
};
AliasResult ReobserveInADoorCorridor(const EkfSlamOptions& o) {
  const PolygonRoom room = testing::DoorCorridor(1.0);
  auto slam = EkfSlam::Create(o);
  EXPECT_TRUE(slam.ok());
  std::mt19937 rng(5);
  const Pose2 X_WM{-16, 0, 0};  // the map frame: the first scan's pose
  Pose2 truth = X_WM, odo;
  int64_t t_ns = 0;
  auto move = [&](double wheels_m, double true_m) {
    odo = odo * Pose2{wheels_m, 0, 0};
    truth = truth * Pose2{true_m, 0, 0};
    t_ns += 100'000'000;
    slam->AddOdometry({Time::FromNanoseconds(t_ns), wheels_m, wheels_m, odo});
  };
  auto scan = [&] {
    LaserScan f = testing::CastScan(room, truth, testing::UrgFront(), rng);
    LaserScan r = testing::CastScan(room, truth, testing::UrgRear(), rng);
    f.stamp = r.stamp = Time::FromNanoseconds(t_ns);
    slam->AddScan("laser_front", f);
    slam->AddScan("laser_rear", r);
  };
  scan();
  for (int k = 0; k < 26; ++k) {  // 13 m, to x = -3
    move(0.5, 0.5);
    scan();
  }
  move(-6, -7);  // to x = -10; the odometry says -9
  slam->PredictStep(Pose2::Identity(), Eigen::Vector3d(0.8 * 0.8, 0.1 * 0.1, 1e-4).asDiagonal());
  scan();
  AliasResult r;
  r.error_m = slam->robot_pose().x - X_WM.Between(truth).x;
  r.sigma_m = std::sqrt(slam->robot_covariance()(1, 1));
  r.ambiguous = slam->stats().matches_ambiguous;
  return r;
}

TEST(EkfSlam, AScanOnlyRunMeasuresItsPathFromTheScanMatchedSteps) {
  // A log without odometry: the path (for the place search's 10 m of
  // travel, and the correction a loop may imply) must come from the
  // scan-matched steps; from the odometry it stayed 0 and the place search
  // never ran (docs/slam.md: MIT CSAIL without its odometry, EKF 0.164 ->
  // 0.114 m).
  EkfSlamOptions o = LaserLogSlamOptions();
  o.prep.max_range_m = 4.0;
  auto slam = EkfSlam::Create(o);
  ASSERT_TRUE(slam.ok());
  const PolygonRoom room = LoopRoom();
  std::mt19937 rng(9);
  Pose2 truth{-2.2, -1.7, 0};
  for (int k = 0; k <= 40; ++k) {  // 4 m along the bottom leg, scans only
    LaserScan f = testing::CastScan(room, truth, testing::UrgFront(), rng);
    LaserScan r = testing::CastScan(room, truth, testing::UrgRear(), rng);
    f.stamp = r.stamp = Time::FromNanoseconds(int64_t{100'000'000} * (k + 1));
    slam->AddScan("laser_front", f);
    slam->AddScan("laser_rear", r);
    truth = truth * Pose2{0.1, 0, 0};
  }
  ASSERT_GE(slam->landmarks(), 3);
  const ReferenceScan& last = slam->references().back();
  // PSM steps are good to a few mm each: 2 cm over the 40 steps.
  EXPECT_NEAR(last.path_m, 0.1 * last.node, 0.02);
}

TEST(EkfSlam, ALoopReobservationTheGateCannotTellFromItsAliasIsRefused) {
  // The robot is truly one period behind where the filter thinks; every
  // reference within the gate fits at the predicted pose as well as at the
  // true one (the scans repeat every metre). Taking the match makes the
  // filter certain of the wrong pose; refusing it (a rival 1 m away fits as
  // well) leaves it uncertain, and the error within 3 sigma.
  EkfSlamOptions o = TestOptions(true);
  o.unique_loop_reobservations = true;
  const AliasResult refused = ReobserveInADoorCorridor(o);
  o.unique_loop_reobservations = false;
  const AliasResult taken = ReobserveInADoorCorridor(o);
  std::printf("refused: error %.3f m, sigma %.3f m (%lld ambiguous); taken: error %.3f m, sigma %.3f m\n",
              refused.error_m, refused.sigma_m, static_cast<long long>(refused.ambiguous), taken.error_m,
              taken.sigma_m);
  EXPECT_GT(refused.ambiguous, 0);
  EXPECT_LT(std::abs(refused.error_m), 3 * refused.sigma_m);
  EXPECT_EQ(taken.ambiguous, 0);
  EXPECT_GT(std::abs(taken.error_m), 3 * taken.sigma_m) << "the premise: the alias is taken without the check";
}

}  // namespace
}  // namespace omnimerge::nav
