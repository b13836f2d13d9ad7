// libFuzzer target: the SCIP 2.0 parsers on arbitrary bytes from the line.
// Build and run with `make fuzz` (clang); corpus in hw/fuzz/corpus/scip.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hw/scip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnimerge::hw::scip;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  MessageSplitter splitter;
  // Feed in two pieces so splitting across reads is exercised too.
  splitter.Append(bytes.substr(0, size / 2));
  splitter.Append(bytes.substr(size / 2));
  while (auto text = splitter.Next()) {
    auto m = ParseMessage(*text);
    if (!m.ok()) continue;
    (void)ParseScanCommand(m->echo);
    auto scan = ParseScanData(*m);
    if (scan.ok() && scan->ranges_mm.size() > 100000) __builtin_trap();
    auto kv = ParseKeyValues(*m);
    if (kv.ok()) (void)ParseParams(*kv);
    for (const auto& line : m->lines) (void)DataLinePayload(line);
  }
  (void)Decode(bytes.substr(0, 4));
  return 0;
}
