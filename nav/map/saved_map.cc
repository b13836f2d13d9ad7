#include "nav/map/saved_map.h"

#include <cmath>
#include <cstring>
#include <map>

#include "robot/byte_codec.h"
#include "robot/file_io.h"

namespace omnimerge::nav {
namespace {

constexpr char kMagic[8] = {'O', 'M', 'N', 'I', 'M', 'A', 'P', '\n'};

constexpr uint32_t Tag(const char (&s)[5]) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}
constexpr uint32_t kMeta = Tag("META"), kRefs = Tag("REFS"), kEkfs = Tag("EKFS"),
                   kTopo = Tag("TOPO"), kPlac = Tag("PLAC"), kGrid = Tag("GRID"),
                   kTrue = Tag("TRUE"), kShft = Tag("SHFT");

std::string TagName(uint32_t t) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((t >> (8 * i)) & 0xFF);
  return s;
}

void PutScan(ByteWriter& w, const LaserScan& s) {
  w.Put<int64_t>(s.stamp.nanoseconds());
  w.PutPose(s.X_BL);
  w.Put(s.angle_min);
  w.Put(s.angle_increment);
  w.Put(s.range_min);
  w.Put(s.range_max);
  w.Put<uint32_t>(static_cast<uint32_t>(s.ranges.size()));
  for (float r : s.ranges) w.Put(r);
}

bool GetScan(ByteReader& r, LaserScan* s) {
  int64_t ns;
  uint32_t n;
  if (!r.Get(&ns) || !r.GetPose(&s->X_BL) || !r.Get(&s->angle_min) || !r.Get(&s->angle_increment) ||
      !r.Get(&s->range_min) || !r.Get(&s->range_max) || !r.Get(&n) || r.remaining() < size_t{n} * 4) {
    return false;
  }
  s->stamp = Time::FromNanoseconds(ns);
  s->ranges.resize(n);
  for (float& v : s->ranges) {
    if (!r.Get(&v)) return false;
  }
  return ScanContentProblem(*s).empty();
}

std::vector<uint8_t> EncodeRefs(const SavedMap& m) {
  ByteWriter w;
  w.Put<uint32_t>(static_cast<uint32_t>(m.references.size()));
  for (const SavedReference& ref : m.references) {
    w.Put<int64_t>(ref.stamp.nanoseconds());
    w.PutPose(ref.X_MR);
    w.Put<uint32_t>(static_cast<uint32_t>(ref.scans.size()));
    for (size_t k = 0; k < ref.scans.size(); ++k) {
      w.PutString(k < ref.sensor_ids.size() ? ref.sensor_ids[k] : "");
      PutScan(w, ref.scans[k]);
    }
  }
  return w.Take();
}

Status DecodeRefs(ByteReader& r, SavedMap* m) {
  uint32_t n;
  // A reference takes 36 bytes at least (stamp, pose, scan count): a count
  // the section cannot hold is refused before anything is allocated for it.
  constexpr size_t kMinReferenceBytes = 8 + 3 * 8 + 4;
  if (!r.Get(&n) || n > r.remaining() / kMinReferenceBytes) {
    return DataLoss("reference count is missing or more than the section holds");
  }
  m->references.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    SavedReference& ref = m->references[i];
    int64_t ns;
    uint32_t k;
    if (!r.Get(&ns) || !r.GetPose(&ref.X_MR) || !r.Get(&k) || k > 64) {
      return DataLoss("reference " + std::to_string(i) + " is truncated");
    }
    if (!ref.X_MR.IsFinite()) return DataLoss("reference " + std::to_string(i) + " pose is not finite");
    ref.stamp = Time::FromNanoseconds(ns);
    ref.scans.resize(k);
    ref.sensor_ids.resize(k);
    for (uint32_t j = 0; j < k; ++j) {
      if (!r.GetString(&ref.sensor_ids[j]) || !GetScan(r, &ref.scans[j])) {
        return DataLoss("scan " + std::to_string(j) + " of reference " + std::to_string(i) +
                        " is truncated, or holds a NaN/negative range or a non-finite geometry");
      }
    }
  }
  return Status::Ok();
}

std::vector<uint8_t> EncodeEkf(const SavedMap& m) {
  ByteWriter w;
  w.Put<uint32_t>(static_cast<uint32_t>(m.state.size()));
  for (Eigen::Index i = 0; i < m.state.size(); ++i) w.Put(m.state(i));
  for (Eigen::Index i = 0; i < m.covariance.rows(); ++i)
    for (Eigen::Index j = 0; j < m.covariance.cols(); ++j) w.Put(m.covariance(i, j));
  return w.Take();
}

Status DecodeEkf(ByteReader& r, SavedMap* m) {
  uint32_t n;
  if (!r.Get(&n) || n > r.remaining() / 8 || r.remaining() != (size_t{n} + size_t{n} * n) * 8) {
    return DataLoss("EKF section size does not match its state dimension");
  }
  m->state.resize(n);
  m->covariance.resize(n, n);
  for (uint32_t i = 0; i < n; ++i) r.Get(&m->state(i));
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) r.Get(&m->covariance(i, j));
  return Status::Ok();
}

}  // namespace

Status SavedMap::Validate() const {
  const Eigen::Index n = static_cast<Eigen::Index>(references.size());
  if (state.size() != 3 + 3 * n) {
    return InvalidArgument("map '" + name + "': state has " + std::to_string(state.size()) +
                           " elements for " + std::to_string(n) + " references (need 3 + 3n)");
  }
  if (covariance.rows() != state.size() || covariance.cols() != state.size()) {
    return InvalidArgument("map '" + name + "': covariance is not " + std::to_string(state.size()) +
                           " x " + std::to_string(state.size()));
  }
  if (!state.allFinite() || !covariance.allFinite()) {
    return InvalidArgument("map '" + name + "': state or covariance is not finite");
  }
  if (n > 0 && (covariance - covariance.transpose()).cwiseAbs().maxCoeff() >
                   1e-9 * (1 + covariance.cwiseAbs().maxCoeff())) {
    return InvalidArgument("map '" + name + "': covariance is not symmetric");
  }
  for (const auto& [a, b] : edges) {
    if (a < 0 || b < 0 || a >= n || b >= n) {
      return InvalidArgument("map '" + name + "': graph edge (" + std::to_string(a) + ", " +
                             std::to_string(b) + ") names a reference that does not exist");
    }
  }
  if (picture.cells.size() != static_cast<size_t>(picture.width) * picture.height ||
      picture.width < 0 || picture.height < 0) {
    return InvalidArgument("map '" + name + "': picture size does not match its cells");
  }
  if (ground_truth_X_WR && ground_truth_X_WR->size() != references.size()) {
    return InvalidArgument("map '" + name + "': ground truth has " +
                           std::to_string(ground_truth_X_WR->size()) + " poses for " +
                           std::to_string(n) + " references");
  }
  return Status::Ok();
}

std::vector<uint8_t> EncodeMap(const SavedMap& m) {
  std::vector<std::pair<uint32_t, std::vector<uint8_t>>> sections;
  {
    ByteWriter w;
    w.PutString(m.name);
    sections.emplace_back(kMeta, w.Take());
  }
  sections.emplace_back(kRefs, EncodeRefs(m));
  sections.emplace_back(kEkfs, EncodeEkf(m));
  {
    ByteWriter w;
    w.Put<uint32_t>(static_cast<uint32_t>(m.edges.size()));
    for (const auto& [a, b] : m.edges) {
      w.Put<int32_t>(a);
      w.Put<int32_t>(b);
    }
    sections.emplace_back(kTopo, w.Take());
  }
  sections.emplace_back(kPlac, m.place_database);
  {
    ByteWriter w;
    w.Put<int32_t>(m.picture.width);
    w.Put<int32_t>(m.picture.height);
    w.Put(m.picture.resolution_m);
    w.Put(m.picture.min_x_m);
    w.Put(m.picture.min_y_m);
    w.PutBytes(m.picture.cells);
    sections.emplace_back(kGrid, w.Take());
  }
  if (!m.shifted_signatures.empty()) sections.emplace_back(kShft, m.shifted_signatures);
  if (m.ground_truth_X_WR) {
    ByteWriter w;
    w.Put<uint32_t>(static_cast<uint32_t>(m.ground_truth_X_WR->size()));
    for (const Pose2& p : *m.ground_truth_X_WR) w.PutPose(p);
    sections.emplace_back(kTrue, w.Take());
  }
  ByteWriter out;
  out.PutBytes(std::span(reinterpret_cast<const uint8_t*>(kMagic), sizeof(kMagic)));
  out.Put<uint32_t>(kMapFormatVersion);
  out.Put<uint32_t>(static_cast<uint32_t>(sections.size()));
  for (const auto& [tag, bytes] : sections) {
    out.Put<uint32_t>(tag);
    out.Put<uint64_t>(bytes.size());
    out.PutBytes(bytes);
    out.Put<uint32_t>(Crc32(bytes));
  }
  return out.Take();
}

Result<SavedMap> DecodeMap(std::span<const uint8_t> bytes, const std::string& source) {
  ByteReader r(bytes);
  std::span<const uint8_t> magic;
  uint32_t version = 0, count = 0;
  if (!r.GetSpan(sizeof(kMagic), &magic) || std::memcmp(magic.data(), kMagic, sizeof(kMagic)) != 0) {
    return DataLoss(source + ": not an omnimerge map (bad magic)");
  }
  if (!r.Get(&version) || !r.Get(&count)) return DataLoss(source + ": truncated map header");
  if (version == 0 || version > kMapFormatVersion) {
    return DataLoss(source + ": map format version " + std::to_string(version) +
                    " is not supported (this build reads version " +
                    std::to_string(kMapFormatVersion) + ")");
  }
  std::map<uint32_t, std::span<const uint8_t>> found;
  for (uint32_t i = 0; i < count; ++i) {
    const size_t at = r.position();
    uint32_t tag = 0, crc = 0;
    uint64_t len = 0;
    std::span<const uint8_t> body;
    if (!r.Get(&tag) || !r.Get(&len) || len > r.remaining() || !r.GetSpan(len, &body) || !r.Get(&crc)) {
      return DataLoss(source + ": section " + std::to_string(i) + " at byte " + std::to_string(at) +
                      " is truncated");
    }
    if (Crc32(body) != crc) {
      return DataLoss(source + ": section " + TagName(tag) + " at byte " + std::to_string(at) +
                      " fails its checksum");
    }
    found[tag] = body;  // unknown tags are skipped (added by a later minor revision)
  }
  if (r.remaining() != 0) return DataLoss(source + ": trailing bytes after the last section");
  for (uint32_t t : {kMeta, kRefs, kEkfs, kTopo, kPlac, kGrid}) {
    if (!found.count(t)) return DataLoss(source + ": required section " + TagName(t) + " is missing");
  }
  SavedMap m;
  auto fail = [&](uint32_t tag, const std::string& why) {
    return DataLoss(source + ": section " + TagName(tag) + ": " + why);
  };
  {
    ByteReader s(found[kMeta]);
    if (!s.GetString(&m.name)) return fail(kMeta, "truncated name");
  }
  {
    ByteReader s(found[kRefs]);
    if (Status st = DecodeRefs(s, &m); !st.ok()) return fail(kRefs, st.message());
  }
  {
    ByteReader s(found[kEkfs]);
    if (Status st = DecodeEkf(s, &m); !st.ok()) return fail(kEkfs, st.message());
  }
  {
    ByteReader s(found[kTopo]);
    uint32_t n;
    if (!s.Get(&n) || s.remaining() != size_t{n} * 8) return fail(kTopo, "edge count does not match");
    m.edges.resize(n);
    for (auto& [a, b] : m.edges) {
      int32_t x = 0, y = 0;
      s.Get(&x);
      s.Get(&y);
      a = x;
      b = y;
    }
  }
  m.place_database.assign(found[kPlac].begin(), found[kPlac].end());
  {
    ByteReader s(found[kGrid]);
    MapPicture& p = m.picture;
    int32_t w, h;
    if (!s.Get(&w) || !s.Get(&h) || !s.Get(&p.resolution_m) || !s.Get(&p.min_x_m) ||
        !s.Get(&p.min_y_m) || w < 0 || h < 0 || s.remaining() != size_t(w) * size_t(h)) {
      return fail(kGrid, "picture size does not match its cells");
    }
    p.width = w;
    p.height = h;
    s.GetBytes(s.remaining(), &p.cells);
  }
  if (found.count(kShft)) m.shifted_signatures.assign(found[kShft].begin(), found[kShft].end());
  if (found.count(kTrue)) {
    ByteReader s(found[kTrue]);
    uint32_t n;
    if (!s.Get(&n) || s.remaining() != size_t{n} * 24) return fail(kTrue, "pose count does not match");
    std::vector<Pose2> gt(n);
    for (Pose2& p : gt) s.GetPose(&p);
    m.ground_truth_X_WR = std::move(gt);
  }
  if (Status st = m.Validate(); !st.ok()) return DataLoss(source + ": " + st.message());
  return m;
}

Status SaveMap(const SavedMap& map, const std::string& path) {
  OM_RETURN_IF_ERROR(map.Validate().WithContext("cannot save map to '" + path + "'"));
  return WriteFileAtomically(path, EncodeMap(map));
}

Result<SavedMap> LoadMap(const std::string& path) {
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, ReadFileBytes(path));
  return DecodeMap(bytes, path);
}

}  // namespace omnimerge::nav
