#include "nav/merge/online_mapper.h"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "nav/map/occupancy_grid.h"
#include "nav/merge/state_augmentation.h"
#include "nav/place/haar_score.h"
#include "nav/place/haar_signature.h"
#include "nav/place/signature_database.h"
#include "nav/slam/ekf_slam.h"

namespace omnimerge::nav {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Pose2 from a PSM relative heading guess.
Pose2 HeadingGuess(int shift) { return {0, 0, PanoramaHeadingRad(shift)}; }

}  // namespace

double PanoramaHeadingRad(int shift) { return NormalizeAngle(-RelativeHeadingRad(shift)); }

Status OnlineMapperOptions::Validate() const {
  if (!(reference_spacing_m > 0.05)) return InvalidArgument("reference_spacing_m must exceed 0.05 m");
  if (!(accept_posterior > 0 && accept_posterior <= 1)) {
    return InvalidArgument("accept_posterior must be in (0, 1]");
  }
  if (!(max_image_age_s > 0)) return InvalidArgument("max_image_age_s must be positive");
  OM_RETURN_IF_ERROR(psm.Validate());
  OM_RETURN_IF_ERROR(validation_psm.Validate());
  if (merge_confirmations < 1) return InvalidArgument("merge_confirmations must be at least 1");
  if (!(max_merge_contradiction >= 0 && max_merge_contradiction <= 1)) {
    return InvalidArgument("max_merge_contradiction must be in [0, 1]");
  }
  OM_RETURN_IF_ERROR(filter.Validate());
  return panorama.Validate();
}

// One loaded map and what recognising it needs.
struct LoadedSource {
  SavedMap map;
  std::vector<PolarScan> polar;       // per reference
  LoadedMapState state;               // references and their covariance
  std::vector<int> node_of_reference; // -1 when the reference has no signature
  std::vector<std::optional<ShiftedSignatures>> shifted;  // per reference, when the map has them
  std::optional<OccupancyGrid> grid;  // of its reference scans, for the merge consistency check
  bool merged = false;
};

struct OnlineMapper::Impl {
  explicit Impl(EkfSlam e) : ekf(std::move(e)) {}

  OnlineMapperOptions o;
  EkfSlam ekf;
  PlaceGraph graph;
  std::unique_ptr<PlaceFilter> filter;
  SignatureDatabase db;   // entry i = global node i
  HaarWeights weights = HaarWeights::Table1();

  // Global place nodes.
  std::vector<int> node_map;       // -1 this run, else loaded map index
  std::vector<int> node_local;     // index in that map (this run: landmark)
  std::vector<int> node_landmark;  // landmark of the state, -1 until merged
  // Landmarks of the state.
  std::vector<ReferenceOrigin> origins;
  std::vector<std::vector<std::string>> raw_ids;
  std::vector<std::vector<LaserScan>> raw_scans;
  std::vector<int> landmark_node;  // -1 when it has no signature
  std::vector<std::optional<ShiftedSignatures>> landmark_shifted;  // query signatures, when known
  int own_references = 0;
  int last_own_node = -1;

  std::vector<LoadedSource> loaded;
  std::map<std::string, LaserScan, std::less<>> last_scan;
  std::optional<int> pending;      // landmark waiting for its image
  std::optional<PanoramaUnwarper> unwarper;
  MirrorCalibration unwarper_calibration;
  int unwarper_w = 0, unwarper_h = 0;

  // A loop closure handed to the EKF, resolved with the next scan.
  struct PendingLoop {
    MapperEvent event;
    size_t attempts_before;
  };
  std::optional<PendingLoop> pending_loop;
  // Merge candidates awaiting confirmation: (loaded map, X_M2M1) of the
  // previous reference's validated match, and how many agreed in a row.
  struct MergeCandidate {
    int map = -1;
    Pose2 X_M2M1;
    int agreeing = 0;
    int reference = -1;
  };
  std::optional<MergeCandidate> candidate;

  std::vector<MapperEvent> events;
  std::map<std::string, int64_t> troubles;
  double query_ms_total = 0;
  int64_t queries = 0;

  void Trouble(const std::string& what) { ++troubles[what]; }
  void SyncLandmarks();
  void Recognise(int landmark, const OmniImage& image);
  void RecogniseSignatures(int landmark, Time stamp, ShiftedSignatures sig, Clock::time_point t0);
  void TryLoopClosure(MapperEvent e, int landmark);
  // PSM of reference scan `cur` against `ref` from the place-recognition
  // heading; sets e's kind to rejected (with the reason) when it fails.
  std::optional<PsmMatch> Validate(const PolarScan& ref, const PolarScan& cur, MapperEvent* e);
  void TryMerge(MapperEvent e, int landmark);
  Result<PanoramaUnwarper*> Unwarper(const OmniImage& image);
};

void OnlineMapper::Impl::SyncLandmarks() {
  while (static_cast<int>(origins.size()) < ekf.landmarks()) {
    const int k = static_cast<int>(origins.size());
    origins.push_back({-1, own_references++, ekf.references()[k].stamp});
    std::vector<std::string> ids;
    std::vector<LaserScan> scans;
    for (const std::string& id : ekf.options().lasers) {
      auto it = last_scan.find(id);
      if (it != last_scan.end()) {
        ids.push_back(id);
        scans.push_back(it->second);
      }
    }
    raw_ids.push_back(std::move(ids));
    raw_scans.push_back(std::move(scans));
    landmark_node.push_back(-1);
    landmark_shifted.emplace_back();
    if (pending) Trouble("reference scan without an image (a newer one came first)");
    pending = k;
  }
}

Result<PanoramaUnwarper*> OnlineMapper::Impl::Unwarper(const OmniImage& image) {
  if (!unwarper || !(unwarper_calibration == image.calibration) || unwarper_w != image.width ||
      unwarper_h != image.height) {
    OM_ASSIGN_OR_RETURN(PanoramaUnwarper u, PanoramaUnwarper::Create(image.calibration, image.width,
                                                                     image.height, o.panorama));
    unwarper = std::move(u);
    unwarper_calibration = image.calibration;
    unwarper_w = image.width;
    unwarper_h = image.height;
  }
  return &*unwarper;
}

void OnlineMapper::Impl::Recognise(int k, const OmniImage& image) {
  const auto t0 = Clock::now();
  Result<PanoramaUnwarper*> u = Unwarper(image);
  if (!u.ok()) {
    Trouble("image not unwarped: " + u.status().message());
    return;
  }
  Result<Panorama> pano = (*u)->Unwarp(image);
  if (!pano.ok()) {
    Trouble("image not unwarped: " + pano.status().message());
    return;
  }
  PanoramaView view{pano->pixels, pano->width, pano->height, pano->channels, PixelOrder::kRgb};
  Result<ShiftedSignatures> sig = ComputeShiftedSignatures(view);
  if (!sig.ok()) {
    Trouble("no signature: " + sig.status().message());
    return;
  }
  RecogniseSignatures(k, image.stamp, std::move(*sig), t0);
}

void OnlineMapper::Impl::RecogniseSignatures(int k, Time stamp, ShiftedSignatures sig,
                                             Clock::time_point t0) {
  const int g = graph.AddNode();
  node_map.push_back(-1);
  node_local.push_back(k);
  node_landmark.push_back(k);
  landmark_node[k] = g;
  if (last_own_node >= 0) (void)graph.Connect(last_own_node, g);
  last_own_node = g;

  const std::vector<PlaceMatch> matches = db.Query(sig, weights);
  std::vector<double> scores(graph.size(), 0.0);
  for (const PlaceMatch& m : matches) scores[m.index] = m.score;
  Result<PlaceDecision> d = filter->Update(scores);
  db.Add(sig.shifted[0], g);
  landmark_shifted[k] = std::move(sig);
  const double ms = Ms(t0);
  query_ms_total += ms;
  ++queries;
  if (!d.ok()) {
    Trouble("place filter: " + d.status().message());
    return;
  }
  if (d->node < 0 || d->probability < o.accept_posterior || d->node >= static_cast<int>(matches.size())) {
    return;
  }
  MapperEvent e;
  e.stamp = stamp;
  e.reference = k;
  e.posterior = d->probability;
  e.shift = matches[d->node].shift;
  e.posterior_all = filter->posterior();
  e.query_ms = ms;
  const int j = d->node;
  if (node_landmark[j] >= 0) {
    e.map = -1;
    e.matched = node_landmark[j];
    e.kind = MapperEvent::Kind::kLoopClosure;
    TryLoopClosure(std::move(e), k);
  } else {
    e.map = node_map[j];
    e.matched = node_local[j];
    TryMerge(std::move(e), k);
  }
}

std::optional<PsmMatch> OnlineMapper::Impl::Validate(const PolarScan& ref, const PolarScan& cur,
                                                     MapperEvent* e) {
  const PolarScanMatcher psm(o.validation_psm);
  PsmMatch m = psm.Match(ref, cur, HeadingGuess(e->shift));
  if (m.ok() && m.corridor) {
    // Unconstrained along the corridor: a revisit cannot be told from a
    // place metres away (seed 000, section VII).
    m.outcome = PsmOutcome::kPoorResidual;
    m.why = "corridor-like scans do not fix the position along the corridor";
  } else if (m.ok() && std::hypot(m.X_RC.x, m.X_RC.y) > o.max_revisit_m) {
    m.outcome = PsmOutcome::kTooLargeCorrection;
    char buf[96];
    std::snprintf(buf, sizeof(buf), "not a revisit: the scans match %.2f m apart", std::hypot(m.X_RC.x, m.X_RC.y));
    m.why = buf;
  }
  if (!m.ok()) {
    e->kind = MapperEvent::Kind::kRejected;
    e->reason = std::string(PsmOutcomeName(m.outcome)) + ": " + m.why;
    events.push_back(*e);
    return std::nullopt;
  }
  e->X_match = m.X_RC;
  return m;
}

void OnlineMapper::Impl::TryLoopClosure(MapperEvent e, int k) {
  if (pending_loop) {
    Trouble("loop closure candidate dropped (another one pending)");
    return;
  }
  // A loop closure claims the two references are within max_revisit_m; the
  // map must allow it: predicted separation within max_revisit_m plus 3 sigma
  // of its uncertainty (so a drifted map can still close, an accurate one is
  // not bent by an alias metres away).
  {
    const Eigen::MatrixXd P = ekf.covariance();
    const int kj = 3 + 3 * e.matched, kk = 3 + 3 * k;
    const Eigen::Matrix2d C = P.block<2, 2>(kk, kk) + P.block<2, 2>(kj, kj) -
                              P.block<2, 2>(kk, kj) - P.block<2, 2>(kj, kk);
    const double sigma = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(C)
                                                     .eigenvalues().maxCoeff()));
    const double predicted = TranslationDistance(ekf.landmark_pose(e.matched), ekf.landmark_pose(k));
    if (predicted > o.max_revisit_m + 3 * sigma) {
      e.kind = MapperEvent::Kind::kRejected;
      char buf[128];
      std::snprintf(buf, sizeof(buf), "map says the references are %.2f m apart (3 sigma %.2f m)",
                    predicted, 3 * sigma);
      e.reason = buf;
      events.push_back(std::move(e));
      return;
    }
  }
  const std::optional<PsmMatch> m = Validate(ekf.references()[e.matched].scan, ekf.references()[k].scan, &e);
  if (!m) return;
  ekf.AddLoopClosureCandidate(e.matched, k, m->X_RC);
  pending_loop = PendingLoop{std::move(e), ekf.loop_closures().size()};
}

void OnlineMapper::Impl::TryMerge(MapperEvent e, int k) {
  LoadedSource& src = loaded[e.map];
  const PolarScan& cur = ekf.references()[k].scan;
  if (o.measure_exhaustive) {
    const PolarScanMatcher psm(o.validation_psm);
    const auto t0 = Clock::now();
    for (const PolarScan& ref : src.polar) (void)psm.Match(ref, cur, Pose2{});
    e.exhaustive_ms = Ms(t0);
  }
  const std::optional<PsmMatch> validated = Validate(src.polar[e.matched], cur, &e);
  if (!validated) return;
  const PsmMatch& m = *validated;
  const Eigen::MatrixXd P = ekf.covariance();
  const int ka = 3 + 3 * k;
  const Pose2 L_a_estimate = ekf.landmark_pose(k);
  Result<MergePlan> plan = PlanMerge(src.state, e.matched, ekf.robot_pose(), ekf.landmark_pose(k),
                                     P.topLeftCorner<3, 3>(), P.block<3, 3>(ka, 0),
                                     P.block<3, 3>(ka, ka), m.X_RC, m.covariance);
  if (!plan.ok()) {
    e.kind = MapperEvent::Kind::kRejected;
    e.reason = plan.status().message();
    events.push_back(std::move(e));
    return;
  }
  // Confirmation: consecutive references must agree on the transform.
  const bool agrees = candidate && candidate->map == e.map && candidate->reference < k && k - candidate->reference <= 2 &&
                      TranslationDistance(candidate->X_M2M1, plan->X_M2M1) <= o.confirm_translation_m &&
                      RotationDistance(candidate->X_M2M1, plan->X_M2M1) <= o.confirm_rotation_rad;
  candidate = MergeCandidate{e.map, plan->X_M2M1, agrees ? candidate->agreeing + 1 : 1, k};
  if (candidate->agreeing < o.merge_confirmations) return;
  candidate.reset();
  // The two maps must agree where both know the space (seed 002: a merge is
  // accepted on the evidence of the whole overlap, not one place): the
  // current map's scans, put into the loaded map's frame by X_M2M1, against
  // the loaded map's own grid.
  {
    std::vector<Pose2> poses;
    std::vector<LaserScan> scans;
    for (size_t l = 0; l < origins.size(); ++l) {
      if (origins[l].map >= 0) continue;
      for (const LaserScan& sc : raw_scans[l]) {
        poses.push_back(plan->X_M2M1 * ekf.landmark_pose(static_cast<int>(l)));
        scans.push_back(sc);
      }
    }
    const MapConsistency c = CheckMapConsistency(*src.grid, poses, scans);
    e.contradiction = c.contradiction;
    e.evidence_beams = c.occupied_hits + c.free_hits;
    if (c.contradiction > o.max_merge_contradiction) {
      e.kind = MapperEvent::Kind::kRejected;
      char buf[160];
      std::snprintf(buf, sizeof(buf),
                    "maps disagree: %.0f %% of this map's beam ends fall on the loaded map's free space (at most %.0f %%)",
                    100 * c.contradiction, 100 * o.max_merge_contradiction);
      e.reason = buf;
      events.push_back(std::move(e));
      return;
    }
  }
  SyncLandmarks();  // nothing new expected; keeps origins aligned with the EKF
  for (size_t i = 0; i < plan->H.size(); ++i) {
    const Eigen::Vector3d& H = plan->H[i];
    nav::ReferenceScan ref;
    ref.stamp = src.map.references[i].stamp;
    ref.scan = src.polar[i];
    const int l = ekf.AppendLandmark(Pose2{H(0), H(1), H(2)}, plan->R[i], std::move(ref));
    origins.push_back({e.map, static_cast<int>(i), src.map.references[i].stamp});
    raw_ids.push_back(src.map.references[i].sensor_ids);
    raw_scans.push_back(src.map.references[i].scans);
    const int node = src.node_of_reference[i];
    landmark_node.push_back(node);
    landmark_shifted.push_back(src.shifted[i]);
    if (node >= 0) node_landmark[node] = l;
  }
  src.merged = true;
  const int j_node = src.node_of_reference[e.matched];
  if (j_node >= 0 && landmark_node[k] >= 0) (void)graph.Connect(landmark_node[k], j_node);
  e.kind = MapperEvent::Kind::kMerge;
  e.X_match = m.X_RC;
  e.X_M2M1 = plan->X_M2M1;
  e.X_M1R = L_a_estimate;
  events.push_back(std::move(e));
}

Result<std::vector<std::optional<ShiftedSignatures>>> DecodeShiftedSignatures(const SavedMap& map) {
  const int n = static_cast<int>(map.references.size());
  std::vector<std::optional<ShiftedSignatures>> out(n);
  if (map.shifted_signatures.empty()) return out;
  OM_ASSIGN_OR_RETURN(SignatureDatabase db,
                      SignatureDatabase::Deserialize(map.shifted_signatures, "map '" + map.name + "' SHFT"));
  std::vector<int> count(n, 0);
  for (size_t e = 0; e < db.size(); ++e) {
    const int64_t label = db.label(static_cast<int>(e));
    if (label < 0 || label / kNumShifts >= n) {
      return DataLoss("map '" + map.name + "': shifted signature " + std::to_string(e) + " has label " +
                      std::to_string(label) + " beyond its " + std::to_string(n) + " references");
    }
    auto& sig = out[label / kNumShifts];
    if (!sig) sig = ShiftedSignatures{std::vector<HaarSignature>(kNumShifts)};
    sig->shifted[label % kNumShifts] = db.Get(static_cast<int>(e));
    ++count[label / kNumShifts];
  }
  for (int i = 0; i < n; ++i) {
    if (count[i] != 0 && count[i] != kNumShifts) {
      return DataLoss("map '" + map.name + "': reference " + std::to_string(i) + " has " +
                      std::to_string(count[i]) + " shifted signatures, not " + std::to_string(kNumShifts));
    }
  }
  return out;
}

// ------------------------------------------------------------- OnlineMapper

OnlineMapper::OnlineMapper(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OnlineMapper::~OnlineMapper() = default;

Result<std::unique_ptr<OnlineMapper>> OnlineMapper::Create(const RobotDescription& robot,
                                                           const OnlineMapperOptions& options) {
  OM_RETURN_IF_ERROR(options.Validate());
  OM_RETURN_IF_ERROR(robot.Validate());
  EkfSlamOptions eo;
  eo.lasers.clear();
  for (const SensorSpec& s : robot.sensors) {
    if (s.kind == "laser") eo.lasers.push_back(s.id);
  }
  eo.odometry.wheel_base_m = robot.base.wheel_base_m;
  eo.reference_spacing_m = options.reference_spacing_m;
  eo.psm = options.psm;
  eo.loop_gate_chi2 = options.loop_gate_chi2;
  // A reference scan is paired with the raw scans and the image that come
  // with it (SyncLandmarks after each scan): processed as it arrives.
  eo.wait_for_odometry = false;
  OM_ASSIGN_OR_RETURN(EkfSlam ekf, EkfSlam::Create(eo));
  auto impl = std::make_unique<Impl>(std::move(ekf));
  impl->o = options;
  impl->filter = std::make_unique<PlaceFilter>(options.filter, &impl->graph);
  return std::unique_ptr<OnlineMapper>(new OnlineMapper(std::move(impl)));
}

Status OnlineMapper::AddLoadedMap(const SavedMap& map) {
  Impl& m = *impl_;
  OM_RETURN_IF_ERROR(map.Validate());
  LoadedSource src;
  src.map = map;
  const int n = static_cast<int>(map.references.size());
  for (int i = 0; i < n; ++i) {
    const SavedReference& r = map.references[i];
    std::vector<const LaserScan*> ptrs;
    for (const LaserScan& s : r.scans) ptrs.push_back(&s);
    Result<PolarScan> p = ptrs.size() == 1 ? PrepareScan(*ptrs[0], m.ekf.options().prep)
                                           : CombineScans(ptrs, m.ekf.options().prep);
    if (!p.ok()) {
      return p.status().WithContext("map '" + map.name + "' reference " + std::to_string(i));
    }
    src.polar.push_back(std::move(*p));
    src.state.references.push_back(r.X_MR);
  }
  src.state.covariance = map.covariance.bottomRightCorner(3 * n, 3 * n);
  {
    std::vector<Pose2> poses;
    std::vector<LaserScan> scans;
    for (const SavedReference& r : map.references) {
      for (const LaserScan& sc : r.scans) {
        poses.push_back(r.X_MR);
        scans.push_back(sc);
      }
    }
    src.grid = OccupancyGrid::FromScans(poses, scans, GridOptions{});
  }
  OM_ASSIGN_OR_RETURN(SignatureDatabase db,
                      SignatureDatabase::Deserialize(map.place_database, "map '" + map.name + "'"));
  src.node_of_reference.assign(n, -1);
  for (size_t e = 0; e < db.size(); ++e) {  // check everything before changing anything
    const int64_t ref = db.label(static_cast<int>(e));
    if (ref < 0 || ref >= n) {
      return DataLoss("map '" + map.name + "': place database entry " + std::to_string(e) +
                      " names reference " + std::to_string(ref) + " of " + std::to_string(n));
    }
  }
  OM_ASSIGN_OR_RETURN(src.shifted, DecodeShiftedSignatures(map));
  const int map_index = static_cast<int>(m.loaded.size());
  for (size_t e = 0; e < db.size(); ++e) {
    const int64_t ref = db.label(static_cast<int>(e));
    const int g = m.graph.AddNode();
    m.node_map.push_back(map_index);
    m.node_local.push_back(static_cast<int>(ref));
    m.node_landmark.push_back(-1);
    m.db.Add(db.Get(static_cast<int>(e)), g);
    src.node_of_reference[ref] = g;
  }
  for (const auto& [a, b] : map.edges) {
    const int na = src.node_of_reference[a], nb = src.node_of_reference[b];
    if (na >= 0 && nb >= 0 && na != nb) (void)m.graph.Connect(na, nb);
  }
  m.loaded.push_back(std::move(src));
  return Status::Ok();
}

void OnlineMapper::AddScan(std::string_view sensor_id, const LaserScan& scan) {
  Impl& m = *impl_;
  m.last_scan[std::string(sensor_id)] = scan;
  m.ekf.AddScan(sensor_id, scan);
  if (m.pending_loop && m.ekf.loop_closures().size() > m.pending_loop->attempts_before) {
    const LoopClosureAttempt& a = m.ekf.loop_closures()[m.pending_loop->attempts_before];
    MapperEvent e = std::move(m.pending_loop->event);
    if (!a.accepted) {
      e.kind = MapperEvent::Kind::kRejected;
      e.reason = a.why;
    }
    m.events.push_back(std::move(e));
    m.pending_loop.reset();
  }
  if (m.pending && (scan.stamp - m.origins[*m.pending].stamp).seconds() > m.o.max_image_age_s) {
    m.Trouble("reference scan without an image (none within max_image_age_s)");
    m.pending.reset();
  }
  m.SyncLandmarks();
}

void OnlineMapper::AddImage(std::string_view, const OmniImage& image) {
  Impl& m = *impl_;
  if (!m.pending || image.stamp < m.origins[*m.pending].stamp) return;
  const int k = *m.pending;
  m.pending.reset();
  m.Recognise(k, image);
}

void OnlineMapper::AddReferenceSignatures(Time stamp, const ShiftedSignatures& signatures) {
  Impl& m = *impl_;
  if (!m.pending || stamp < m.origins[*m.pending].stamp) return;
  if (signatures.shifted.size() != static_cast<size_t>(kNumShifts)) {
    m.Trouble("reference signatures without all " + std::to_string(kNumShifts) + " shifts");
    m.pending.reset();
    return;
  }
  const int k = *m.pending;
  m.pending.reset();
  m.RecogniseSignatures(k, stamp, signatures, Clock::now());
}

void OnlineMapper::AddOdometry(const Odometry& odometry) { impl_->ekf.AddOdometry(odometry); }

bool OnlineMapper::WantsImage() const { return impl_->pending.has_value(); }
const std::vector<MapperEvent>& OnlineMapper::events() const { return impl_->events; }
const std::vector<ReferenceOrigin>& OnlineMapper::origins() const { return impl_->origins; }
Pose2 OnlineMapper::RobotPose() const { return impl_->ekf.robot_pose(); }
int OnlineMapper::references() const { return impl_->ekf.landmarks(); }
double OnlineMapper::mean_query_ms() const {
  return impl_->queries ? impl_->query_ms_total / static_cast<double>(impl_->queries) : 0.0;
}

std::vector<std::string> OnlineMapper::problems() const {
  std::vector<std::string> out;
  for (const auto& [what, n] : impl_->troubles) out.push_back(std::to_string(n) + " x " + what);
  for (const auto& [what, n] : impl_->ekf.stats().match_failures) {
    out.push_back(std::to_string(n) + " x scan match failed: " + what);
  }
  return out;
}

Result<SavedMap> OnlineMapper::Snapshot(const std::string& name) const {
  const Impl& m = *impl_;
  SavedMap map;
  map.name = name;
  const int n = m.ekf.landmarks();
  std::vector<Pose2> poses;
  std::vector<LaserScan> scans;
  for (int l = 0; l < n; ++l) {
    SavedReference ref;
    ref.stamp = m.origins[l].stamp;
    ref.X_MR = m.ekf.landmark_pose(l);
    ref.sensor_ids = m.raw_ids[l];
    ref.scans = m.raw_scans[l];
    for (const LaserScan& s : ref.scans) {
      poses.push_back(ref.X_MR);
      scans.push_back(s);
    }
    map.references.push_back(std::move(ref));
  }
  map.state = m.ekf.state();
  map.covariance = m.ekf.covariance();
  // Place database and graph over the landmarks that have a signature.
  SignatureDatabase db;
  for (int l = 0; l < n; ++l) {
    if (m.landmark_node[l] >= 0) db.Add(m.db.Get(m.landmark_node[l]), l);
  }
  map.place_database = db.Serialize();
  SignatureDatabase shifted;
  for (int l = 0; l < n; ++l) {
    if (!m.landmark_shifted[l]) continue;
    for (int s = 0; s < kNumShifts; ++s) shifted.Add(m.landmark_shifted[l]->shifted[s], int64_t{kNumShifts} * l + s);
  }
  if (shifted.size() > 0) map.shifted_signatures = shifted.Serialize();
  for (int l = 0; l < n; ++l) {
    const int g = m.landmark_node[l];
    if (g < 0) continue;
    for (int nb : m.graph.neighbours(g)) {
      const int lb = m.node_landmark[nb];
      if (lb > l) map.edges.emplace_back(l, lb);
    }
  }
  const OccupancyGrid grid = OccupancyGrid::FromScans(poses, scans, GridOptions{});
  map.picture = {grid.width(), grid.height(), grid.resolution(), grid.min_x(), grid.min_y(),
                 grid.ToImage()};
  OM_RETURN_IF_ERROR(map.Validate());
  return map;
}

}  // namespace omnimerge::nav
