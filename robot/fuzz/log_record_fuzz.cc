// libFuzzer target: the run log's record decoder (robot/log_format.h) on
// arbitrary bytes, and the reader on whole files. Byte 0 picks the case:
//   0, 1: a record body of format version 1 or 2;
//   2:    a whole file, the magic and version written before the rest;
//   else: a whole file as given.
// A decoded record must encode and decode to the same bytes (the format is
// one-to-one on what it accepts). Build and run with `make fuzz` (clang).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "robot/fuzz/fuzz_file.h"
#include "robot/log_format.h"

namespace {

using omnimerge::DecodeRecordBody;
using omnimerge::EncodeRecordBody;

void CheckRoundTrip(const omnimerge::LogRecord& record) {
  const std::vector<uint8_t> once = EncodeRecordBody(record);
  auto again = DecodeRecordBody(once);
  if (!again.ok()) __builtin_trap();  // the writer wrote what the reader refuses
  if (EncodeRecordBody(*again) != once) __builtin_trap();
}

void ReadFile(const std::string& bytes) {
  const omnimerge::fuzz::ScratchFile file(bytes);
  if (!file.ok()) return;
  auto reader = omnimerge::LogReader::Open(file.path());
  if (!reader.ok()) return;
  const int64_t start = reader->Tell();
  for (int i = 0; i < 10000; ++i) {  // records: each reads at least its framing
    auto record = reader->Next();
    if (!record.ok() || !record->has_value()) break;
    CheckRoundTrip(**record);
  }
  if (!reader->Seek(start, 0).ok()) return;
  for (int i = 0; i < 10000; ++i) {
    auto skim = reader->SkimNext();
    if (!skim.ok() || !skim->has_value()) break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  ++data;
  --size;
  if (mode <= 1) {
    auto record = DecodeRecordBody({data, size}, mode + 1u);
    if (record.ok()) CheckRoundTrip(*record);
  } else if (mode == 2) {
    std::string file(omnimerge::kLogMagic, sizeof(omnimerge::kLogMagic));
    const uint32_t version = omnimerge::kLogVersion;
    file.append(reinterpret_cast<const char*>(&version), sizeof(version));
    file.append(reinterpret_cast<const char*>(data), size);
    ReadFile(file);
  } else {
    ReadFile(std::string(reinterpret_cast<const char*>(data), size));
  }
  return 0;
}
