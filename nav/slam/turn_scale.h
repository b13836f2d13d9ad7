// Online estimate of the wheel odometry's turn scale: how far the base really
// turns for each radian the odometry reports,
//   true turn = k * odometry turn,
// from steps whose turn was also measured by scan matching. Wheel odometry's
// turns are read with a nominal wheel separation; the effective one differs
// (tyre contact and skid move it by several percent on a differential
// drive; the MIT CSAIL log's odometry turns 2.4 % too far against its
// relations). The laser geometry that rests on the odometry over a fraction
// of a second (a sweep's beams moved to where the laser was at the stamp,
// two lasers' scans moved to one stamp) is only as good as that scale: with
// turns read 25 % too far, the simulated 3-lap drive's heading error doubles
// (docs/slam.md, "The odometry's turn scale").
//
// The estimate: consecutive steps are summed into a chunk until the
// odometry has turned `chunk_rad` either way, and each chunk gives the ratio
// measured / odometry turn over it. Of the newest `window` chunks, those
// whose ratio lies within `outlier_ratio` of the ratios' median (weighted
// by the odometry turn squared: a ratio's noise falls with the turn) count,
// and k is their measured turn over their odometry turn (both summed with
// the odometry turn's sign). The median, because a wrong match gives any
// ratio at all; then the sums, which pool the chunks it kept (a median of
// ratios is about 1.25 times as noisy as their weighted mean). Chunks, not
// steps: odometry that arrives late (the MIT log's is stale for a step,
// then jumps) gives one step too little turn and the next too much (per
// step, a median read 0.81 on MIT; the log's relations' rotations against
// its odometry say 0.976 +- 0.011, docs/slam.md). A chunk is dropped when
// a step was not measured (Break) or when it holds `max_chunk_steps` steps
// without turning that far (a base wiggling about a straight line). No
// estimate (k = 1) before `min_samples` chunks, or when k lies outside
// [min_scale, max_scale] (odometry that does not measure turns is no
// calibration problem).
#pragma once

#include <deque>

#include "robot/status.h"

namespace omnimerge::nav {

struct TurnScaleOptions {
  double chunk_rad = 0.5;      // rad, odometry turn of a chunk of steps
  int max_chunk_steps = 30;    // steps; a chunk not turned chunk_rad by then is dropped
  int window = 64;             // newest chunks kept
  int min_samples = 4;         // chunks needed for an estimate
  double outlier_ratio = 0.1;  // chunks whose ratio is further from the median are left out
  double min_scale = 0.5;      // bounds of a credible estimate
  double max_scale = 2.0;

  Status Validate() const;
  template <typename V>
  void Fields(V& v) {
    v("chunk", chunk_rad, "rad");
    v("max_chunk_steps", max_chunk_steps, "steps");
    v("window", window, "chunks");
    v("min_samples", min_samples, "chunks");
    v("outlier_ratio", outlier_ratio, "ratio");
    v("min_scale", min_scale, "ratio");
    v("max_scale", max_scale, "ratio");
  }
};

class TurnScaleEstimator {
 public:
  explicit TurnScaleEstimator(const TurnScaleOptions& options = {}) : options_(options) {}

  // One step: the odometry's turn and the measured one (rad). A non-finite
  // one breaks the chunk.
  void Add(double odometry_turn_rad, double measured_turn_rad);
  // A step whose turn was not measured: the chunk is dropped.
  void Break() { chunk_odometry_ = chunk_measured_ = 0, chunk_steps_ = 0; }
  // k (1 while there is no credible estimate).
  double scale() const { return scale_; }
  bool calibrated() const { return calibrated_; }
  int samples() const { return static_cast<int>(chunks_.size()); }  // chunks in the window

 private:
  TurnScaleOptions options_;
  struct Chunk {
    double odometry, measured;  // rad, the turns summed over it
  };
  std::deque<Chunk> chunks_;  // the newest chunks, oldest first
  double chunk_odometry_ = 0, chunk_measured_ = 0;  // rad, the open chunk's sums
  int chunk_steps_ = 0;
  double scale_ = 1;
  bool calibrated_ = false;
};

}  // namespace omnimerge::nav
