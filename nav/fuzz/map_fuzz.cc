// libFuzzer target: the saved-map decoder (nav/map/saved_map.h) and the
// place database inside it (nav/place/signature_database.h). Every section
// is checksummed, so raw bytes would almost never get past the framing: the
// harness starts from a small valid map, lets the input keep, replace,
// xor into or cut each section's payload (and add unknown ones), and writes
// the framing and checksums itself. What decodes must validate, encode and
// decode again to the same bytes. Build and run with `make fuzz`.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "nav/map/saved_map.h"
#include "nav/merge/online_mapper.h"
#include "nav/place/signature_database.h"
#include "robot/byte_codec.h"
#include "robot/file_io.h"

namespace {

namespace nav = omnimerge::nav;

struct Section {
  uint32_t tag;
  std::vector<uint8_t> body;
};

// A two-reference map with every section, split into its sections.
const std::vector<Section>& ValidSections() {
  static const std::vector<Section> sections = [] {
    nav::SavedMap m;
    m.name = "fuzz";
    for (int i = 0; i < 2; ++i) {
      omnimerge::LaserScan s;
      s.stamp = omnimerge::Time::FromSeconds(10 + i);
      s.angle_min = -1.5f;
      s.angle_increment = 0.3f;
      s.range_max = 5.6f;
      s.ranges = {1, 1.1f, 1.2f, 1.3f, 1.4f, 1.5f, 1.6f, 1.7f, 1.8f, 1.9f, 2.0f};
      m.references.push_back({s.stamp, {0.7 * i, 0, 0.1 * i}, {"laser_front"}, {s}});
    }
    m.state = Eigen::VectorXd::Zero(9);
    m.state(6) = 0.7;
    m.covariance = Eigen::MatrixXd::Identity(9, 9) * 1e-4;
    m.edges = {{0, 1}};
    nav::SignatureDatabase db;
    nav::HaarSignature sig;
    sig.bits[0] = 0x0123456789abcdefull;
    db.Add(sig, 0);
    db.Add(sig, 1);
    m.place_database = db.Serialize();
    nav::SignatureDatabase shifted;
    for (int k = 0; k < 72; ++k) shifted.Add(sig, k);
    m.shifted_signatures = shifted.Serialize();
    m.picture = {.width = 2, .height = 2, .resolution_m = 0.05, .cells = {0, 255, 200, 255}};
    m.ground_truth_X_WR = std::vector<omnimerge::Pose2>{{0, 0, 0}, {0.7, 0, 0.1}};
    const std::vector<uint8_t> bytes = nav::EncodeMap(m);
    omnimerge::ByteReader r(bytes);
    std::span<const uint8_t> header;
    OM_CHECK(r.GetSpan(16, &header));  // magic, version, section count
    std::vector<Section> out;
    uint32_t tag = 0, crc = 0;
    uint64_t len = 0;
    std::vector<uint8_t> body;
    while (r.Get(&tag) && r.Get(&len) && r.GetBytes(len, &body) && r.Get(&crc)) out.push_back({tag, body});
    return out;
  }();
  return sections;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  std::vector<Section> sections;
  for (const Section& valid : ValidSections()) {
    Section s = valid;
    switch (in.ConsumeIntegralInRange<int>(0, 4)) {
      case 0: break;  // kept
      case 1: s.body = in.ConsumeBytes<uint8_t>(in.ConsumeIntegralInRange<size_t>(0, 2048)); break;
      case 2: {  // bytes xored in at an offset
        const size_t from = in.ConsumeIntegralInRange<size_t>(0, s.body.size());
        for (size_t i = from; i < s.body.size() && in.remaining_bytes() > 0; ++i) {
          s.body[i] ^= in.ConsumeIntegral<uint8_t>();
          if (in.ConsumeIntegralInRange<int>(0, 7) == 0) break;
        }
        break;
      }
      case 3: s.body.resize(in.ConsumeIntegralInRange<size_t>(0, s.body.size())); break;
      case 4: continue;  // left out
    }
    sections.push_back(std::move(s));
  }
  if (in.ConsumeBool()) sections.push_back({in.ConsumeIntegral<uint32_t>(), in.ConsumeBytes<uint8_t>(16)});

  omnimerge::ByteWriter w;  // the framing of nav/map/saved_map.h
  for (char c : std::string_view("OMNIMAP\n")) w.Put(static_cast<uint8_t>(c));
  w.Put<uint32_t>(in.ConsumeIntegralInRange<int>(0, 7) == 0 ? in.ConsumeIntegral<uint32_t>()
                                                           : nav::kMapFormatVersion);
  w.Put<uint32_t>(static_cast<uint32_t>(sections.size()));
  for (const Section& s : sections) {
    w.Put<uint32_t>(s.tag);
    w.Put<uint64_t>(s.body.size());
    w.PutBytes(s.body);
    w.Put<uint32_t>(omnimerge::Crc32(s.body));
  }
  const std::vector<uint8_t> bytes = w.Take();

  auto map = nav::DecodeMap(bytes, "fuzz");
  if (!map.ok()) return 0;
  if (!map->Validate().ok()) __builtin_trap();  // decoded but not what the rest may assume
  const std::vector<uint8_t> once = nav::EncodeMap(*map);
  auto again = nav::DecodeMap(once, "fuzz");
  if (!again.ok() || nav::EncodeMap(*again) != once) __builtin_trap();
  (void)nav::DecodeShiftedSignatures(*map);
  (void)nav::SignatureDatabase::Deserialize(map->place_database, "fuzz");
  return 0;
}
