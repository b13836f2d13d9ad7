// libFuzzer target: the P2OS packet reader, SIP and command parsers on
// arbitrary bytes. Build and run with `make fuzz` (clang); corpus in
// hw/fuzz/corpus/p2os.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hw/p2os_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnimerge::hw::p2os;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  PacketReader reader;
  reader.Append(bytes.substr(0, size / 3));
  reader.Append(bytes.substr(size / 3));
  while (auto p = reader.Next()) {
    // Every packet handed out must carry a valid checksum.
    const std::string framed = Frame(*p);
    PacketReader again;
    again.Append(framed);
    auto q = again.Next();
    if (!q || *q != *p) __builtin_trap();
    if (IsSip(*p)) {
      auto sip = ParseSip(*p);
      if (sip.ok()) {
        auto back = ParseSip(EncodeSip(*sip));
        if (!back.ok() || back->x_raw != sip->x_raw || back->th_raw != sip->th_raw) __builtin_trap();
      }
    }
    (void)ParseCommand(*p);
  }
  return 0;
}
