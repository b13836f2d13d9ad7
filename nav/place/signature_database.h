// A database of Haar box signatures (one per image, unshifted) answering
// "best score and shift of every image" for a query's 36 shifted signatures.
//
// Storage is structure-of-arrays (sign bits, DC values, colour flags, caller
// labels) so the scoring kernel streams 384 bytes of bits per image; the query
// is shifted, not the database (36x less memory than storing 36 signatures
// per image as the seeds do). Scoring is exhaustive and exact: every image and
// every shift (see haar_score.h for the kernels; docs/place.md for why this
// beat a kd-tree or an inverted index by measurement).
//
// File format (version 1, little-endian), written atomically:
//   bytes 0-7   magic "OMPLACE\0"
//   u32 version (1), u32 words per signature (48), u64 count
//   count x { i64 label, f32 dc[3], u8 colour, u8 zero[3], u64 bits[48] }
//   u32 CRC-32 (robot/file_io.h Crc32) of every byte before it
// Loading checks magic, version, size and checksum: a foreign, truncated or
// corrupted file is a DataLoss error naming the path and what is wrong.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nav/place/haar_score.h"
#include "nav/place/haar_signature.h"
#include "robot/status.h"

namespace omnimerge::nav {

struct PlaceMatch {
  int index = -1;      // database entry (insertion order)
  int64_t label = 0;   // caller's label of the entry (e.g. node id)
  float score = 0;     // Eq. (1) with the query's best shift; smaller is better
  int shift = 0;       // best shift (0..35): see haar_signature.h for its meaning
};

class SignatureDatabase {
 public:
  // Appends one signature (use the unshifted one, shift 0); returns its index.
  int Add(const HaarSignature& signature, int64_t label = 0);
  size_t size() const { return labels_.size(); }
  void Clear();
  HaarSignature Get(int index) const;
  int64_t label(int index) const { return labels_.at(index); }

  // Every entry's best score over the query's shifts, in index order.
  // `first`/`count` restrict to entries [first, first + count).
  std::vector<PlaceMatch> Query(const ShiftedSignatures& query, const HaarWeights& weights,
                                ScorerKind scorer = ScorerKind::kAuto) const;
  std::vector<PlaceMatch> Query(const ShiftedSignatures& query, const HaarWeights& weights,
                                ScorerKind scorer, size_t first, size_t count) const;

  // Bytes held per image (bits, DC, flag, label).
  static constexpr size_t kBytesPerImage =
      kSignatureWords * 8 + kChannels * 4 + 1 + sizeof(int64_t);

  std::vector<uint8_t> Serialize() const;
  static Result<SignatureDatabase> Deserialize(const std::vector<uint8_t>& bytes,
                                               const std::string& what);
  Status Save(const std::string& path) const;
  static Result<SignatureDatabase> Load(const std::string& path);

 private:
  std::vector<uint64_t> bits_;
  std::vector<float> dc_;
  std::vector<uint8_t> colour_;
  std::vector<int64_t> labels_;
};

}  // namespace omnimerge::nav
