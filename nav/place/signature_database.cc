#include "nav/place/signature_database.h"

#include <algorithm>
#include <cstring>

#include "robot/file_io.h"

namespace omnimerge::nav {
namespace {

constexpr char kMagic[8] = {'O', 'M', 'P', 'L', 'A', 'C', 'E', '\0'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 8 + 4 + 4 + 8;
constexpr size_t kEntryBytes = 8 + 12 + 4 + kSignatureWords * 8;

// Appends to a buffer sized up front (little-endian host: x86_64, aarch64).
struct Writer {
  std::vector<uint8_t>& out;
  size_t at = 0;
  template <class T>
  void Put(T v) {
    OM_CHECK(at + sizeof(T) <= out.size());
    std::memcpy(out.data() + at, &v, sizeof(T));
    at += sizeof(T);
  }
};

template <class T>
T ReadLe(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

int SignatureDatabase::Add(const HaarSignature& s, int64_t label) {
  bits_.insert(bits_.end(), s.bits.begin(), s.bits.end());
  dc_.insert(dc_.end(), s.dc.begin(), s.dc.end());
  colour_.push_back(s.colour ? 1 : 0);
  labels_.push_back(label);
  return static_cast<int>(labels_.size()) - 1;
}

void SignatureDatabase::Clear() {
  bits_.clear();
  dc_.clear();
  colour_.clear();
  labels_.clear();
}

HaarSignature SignatureDatabase::Get(int index) const {
  OM_CHECK(index >= 0 && static_cast<size_t>(index) < size());
  HaarSignature s;
  std::copy_n(bits_.begin() + static_cast<size_t>(index) * kSignatureWords, kSignatureWords,
              s.bits.begin());
  std::copy_n(dc_.begin() + static_cast<size_t>(index) * kChannels, kChannels, s.dc.begin());
  s.colour = colour_[index] != 0;
  return s;
}

std::vector<PlaceMatch> SignatureDatabase::Query(const ShiftedSignatures& query,
                                                 const HaarWeights& weights,
                                                 ScorerKind scorer) const {
  return Query(query, weights, scorer, 0, size());
}

std::vector<PlaceMatch> SignatureDatabase::Query(const ShiftedSignatures& query,
                                                 const HaarWeights& weights, ScorerKind scorer,
                                                 size_t first, size_t count) const {
  OM_CHECK(first + count <= size());
  std::vector<PlaceMatch> out(count);
  if (count == 0 || query.shifted.empty()) return out;
  std::vector<float> score(count);
  std::vector<int> shift(count);
  TargetBlock tb;
  tb.bits = bits_.data() + first * kSignatureWords;
  tb.dc = dc_.data() + first * kChannels;
  tb.colour = colour_.data() + first;
  tb.count = count;
  ScoreBestShift(query, tb, weights, scorer, score.data(), shift.data());
  for (size_t i = 0; i < count; ++i) {
    out[i] = {static_cast<int>(first + i), labels_[first + i], score[i], shift[i]};
  }
  return out;
}

std::vector<uint8_t> SignatureDatabase::Serialize() const {
  std::vector<uint8_t> out(kHeaderBytes + size() * kEntryBytes + 4, 0);
  Writer w{out};
  for (char c : kMagic) w.Put<char>(c);
  w.Put<uint32_t>(kVersion);
  w.Put<uint32_t>(kSignatureWords);
  w.Put<uint64_t>(size());
  for (size_t i = 0; i < size(); ++i) {
    w.Put<int64_t>(labels_[i]);
    for (int c = 0; c < kChannels; ++c) w.Put<float>(dc_[i * kChannels + c]);
    w.Put<uint8_t>(colour_[i]);
    for (int k = 0; k < 3; ++k) w.Put<uint8_t>(0);
    for (int k = 0; k < kSignatureWords; ++k) w.Put<uint64_t>(bits_[i * kSignatureWords + k]);
  }
  w.Put<uint32_t>(Crc32(std::span<const uint8_t>(out.data(), out.size() - 4)));
  return out;
}

Result<SignatureDatabase> SignatureDatabase::Deserialize(const std::vector<uint8_t>& b,
                                                         const std::string& what) {
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0) {
    return DataLoss(what + ": not an omnimerge place database (no OMPLACE magic)");
  }
  if (b.size() < kHeaderBytes + 4) {
    return DataLoss(what + ": truncated place database (" + std::to_string(b.size()) +
                    " bytes, header needs " + std::to_string(kHeaderBytes + 4) + ")");
  }
  const uint32_t version = ReadLe<uint32_t>(b.data() + 8);
  if (version != kVersion) {
    return DataLoss(what + ": place database version " + std::to_string(version) +
                    " is not supported (this build reads version 1)");
  }
  const uint32_t words = ReadLe<uint32_t>(b.data() + 12);
  if (words != kSignatureWords) {
    return DataLoss(what + ": place database has " + std::to_string(words) +
                    " words per signature, expected 48");
  }
  const uint64_t count = ReadLe<uint64_t>(b.data() + 16);
  if (count > (b.size() - kHeaderBytes) / kEntryBytes ||
      b.size() != kHeaderBytes + count * kEntryBytes + 4) {
    return DataLoss(what + ": truncated or padded place database: header says " +
                    std::to_string(count) + " signatures (" +
                    std::to_string(kHeaderBytes + count * kEntryBytes + 4) + " bytes), file has " +
                    std::to_string(b.size()) + " bytes");
  }
  const uint32_t stored = ReadLe<uint32_t>(b.data() + b.size() - 4);
  const uint32_t crc = Crc32(std::span<const uint8_t>(b.data(), b.size() - 4));
  if (stored != crc) return DataLoss(what + ": place database checksum mismatch (corrupted)");
  SignatureDatabase db;
  const uint8_t* p = b.data() + kHeaderBytes;
  for (uint64_t i = 0; i < count; ++i, p += kEntryBytes) {
    HaarSignature s;
    const int64_t label = ReadLe<int64_t>(p);
    for (int c = 0; c < kChannels; ++c) s.dc[c] = ReadLe<float>(p + 8 + 4 * c);
    s.colour = p[20] != 0;
    for (int w = 0; w < kSignatureWords; ++w) s.bits[w] = ReadLe<uint64_t>(p + 24 + 8 * w);
    db.Add(s, label);
  }
  return db;
}

Status SignatureDatabase::Save(const std::string& path) const {
  return WriteFileAtomically(path, Serialize());
}

Result<SignatureDatabase> SignatureDatabase::Load(const std::string& path) {
  OM_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, ReadFileBytes(path));
  return Deserialize(bytes, path);
}

}  // namespace omnimerge::nav
